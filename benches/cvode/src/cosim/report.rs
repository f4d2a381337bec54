//! The co-simulation section's text and JSON, and its summary against the target.
use std::fmt::Write as _;

use tvfmu_cvode_peer::cvode::CsDriver;

use crate::{CaseResult, Driver, Instantiation, Plan, Point, REFERENCE_RTOL};

/// The accuracies the target is judged at.
const ACCURACIES: [f64; 6] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
/// The target: CVODE's time (the better driver behind its shell) at least this many times
/// the FMU's at every accuracy both reach; instantiation at most this many times CVODE's.
const GOAL: f64 = 2.0;
const INSTANTIATION_GOAL: f64 = 2.0;

fn ms(secs: f64) -> String {
    format!("{:.3}ms", secs * 1e3)
}

/// The CPU time to reach accuracy `e`: the cheapest of `drivers`' runs at least that accurate.
fn time_to_reach(points: &[Point], drivers: &[Driver], e: f64) -> Option<f64> {
    points
        .iter()
        .filter(|p| drivers.contains(&p.driver) && p.failed.is_none() && p.error <= e)
        .map(|p| p.secs)
        .min_by(f64::total_cmp)
}

/// Every CVODE driver, and the two the target names (stop time at every point, with
/// and without CVodeReInit after a jump): 'past points' is this harness's own addition.
const EVERY_DRIVER: [CsDriver; 3] = [CsDriver::StopTime, CsDriver::ReInit, CsDriver::PastPoints];
const STOPPING_DRIVERS: [CsDriver; 2] = [CsDriver::StopTime, CsDriver::ReInit];

/// Per accuracy: the best of `drivers`' CVODE time over the FMU's, or which one alone reaches it.
fn ratios(r: &CaseResult, drivers: &[CsDriver]) -> Vec<(f64, Result<f64, &'static str>)> {
    let cvode: Vec<Driver> = drivers.iter().map(|&d| Driver::Cvode(d)).collect();
    ACCURACIES
        .iter()
        .map(|&e| {
            let fmu = time_to_reach(&r.points, &[Driver::Fmu], e);
            let cv = time_to_reach(&r.points, &cvode, e);
            let v = match (fmu, cv) {
                (Some(f), Some(c)) => Ok(c / f),
                (Some(_), None) => Err("FMU only"),
                (None, Some(_)) => Err("CVODE only"),
                (None, None) => Err("neither"),
            };
            (e, v)
        })
        .collect()
}

/// Met where both reach some accuracy and the ratio is at least GOAL at each they both reach.
fn met(rs: &[(f64, Result<f64, &str>)]) -> bool {
    let both: Vec<f64> = rs.iter().filter_map(|(_, v)| v.ok()).collect();
    !both.is_empty() && both.iter().all(|&r| r >= GOAL)
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "MET"
    } else {
        "MISSED"
    }
}

pub fn text(results: &[CaseResult], inst: &Instantiation, plan: &Plan) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "One C host loop (benches/cvode/c/harness.c) drives the FMU's library and the CVODE peer (SUNDIALS CVODE behind");
    let _ = writeln!(w, "a minimal FMI 2.0 CS shell in C, benches/cvode/c/cvode_fmu.c, on the same rhs) alike: fmi2SetReal of both");
    let _ = writeln!(w, "sprocket speeds, fmi2DoStep, fmi2GetReal of the 6 states at every point. CVODE drivers (none lets an input act");
    let _ = writeln!(w, "before it is set): 'stop time' stops at every point (CVodeSetStopTime) and keeps its history across an input's");
    let _ = writeln!(w, "jump; 'ReInit' stops at every point and calls CVodeReInit after a jump (cases without one: the same as 'stop");
    let _ = writeln!(w, "time'); 'past points' steps past the points and interpolates (CV_NORMAL) and restarts at the point (CVodeReInit)");
    let _ = writeln!(w, "after a jump, as the FMU drops its step in flight. bare: the same calls without the shell (CVODE) or without the");
    let _ = writeln!(
        w,
        "FMI layer (the FMU's integrator with its exact calls): the bound."
    );
    let _ = writeln!(w, "error = max_i |y_i - ref_i| / (|ref_i| + ATOL_SCALE_i) at the end, as in section 8; ref = CVODE rtol {REFERENCE_RTOL:e}");
    let _ = writeln!(w, "stopping at every point, CVodeReInit after every jump. CPU time of the thread, fmi2SetupExperiment to the last");
    let _ = writeln!(w, "fmi2GetReal, median of {} to {} runs (as many as fit in a budget per point; every point in each repetition);", plan.reps.0, plan.reps.1);
    let _ = writeln!(w, "counts: steps/rejected/rhs/Jacobians/LU of the bare run, shown where it ends in the harness run's state to the bit");
    if plan.quick {
        let _ = writeln!(w, "(--quick: every other tolerance, so the summary's accuracies fall between coarser steps)");
    }
    for r in results {
        let c = r.case;
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "{} h = {} ms: {} ({} s, {} points, u0 = {} m/s; reference check: FMU at rtol 1e-12 differs by {:.1e})",
            c.name,
            c.h * 1e3,
            c.what,
            c.t_end(),
            c.inputs.len(),
            c.u0,
            r.reference_gap
        );
        let y: Vec<String> = r.reference.iter().map(|x| format!("{x:e}")).collect();
        let _ = writeln!(
            w,
            "  reference final state [X, Y, psi, u, v, r]: [{}]",
            y.join(", ")
        );
        let _ = writeln!(
            w,
            "  {:<16} {:>6} {:>11} {:>11} {:>9}  counts",
            "solver", "rtol", "CPU time", "bare", "error"
        );
        for p in &r.points {
            if let Some(why) = &p.failed {
                let _ = writeln!(
                    w,
                    "  {:<16} {:>6.0e}   failed: {why}",
                    p.driver.name(),
                    p.rtol
                );
                continue;
            }
            let _ = writeln!(
                w,
                "  {:<16} {:>6.0e} {:>11} {:>11} {:>9.1e}  {}",
                p.driver.name(),
                p.rtol,
                ms(p.secs),
                ms(p.bare_secs),
                p.error,
                p.counts.as_deref().unwrap_or("unverified")
            );
        }
        let n = c.inputs.len() as f64;
        let loosest: Vec<String> = r
            .points
            .iter()
            .filter(|p| p.rtol == 1e-3 && p.failed.is_none())
            .map(|p| {
                format!(
                    "{} {:.3} (bare {:.3})",
                    p.driver.name(),
                    p.secs / n * 1e6,
                    p.bare_secs / n * 1e6
                )
            })
            .collect();
        let _ = writeln!(w, "  one point at rtol 1e-3 [us]: {}", loosest.join(", "));
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "  summary: CVODE's CPU time / the FMU's to reach each accuracy (the best CVODE driver, behind its shell;");
    let _ = writeln!(w, "  each the cheapest of its runs at least that accurate); target: >= {GOAL} at every accuracy 1e-3 ... 1e-8 both reach");
    summary(w, results, &EVERY_DRIVER, "every case");
    let _ = writeln!(w, "  the same against 'stop time' and 'ReInit' alone (the drivers the target was set against; without");
    let _ = writeln!(
        w,
        "  'past points', which steps past the points as the FMU does):"
    );
    summary(
        w,
        results,
        &STOPPING_DRIVERS,
        "every case, stopping drivers",
    );
    let ratio = inst.fmu / inst.peer;
    let _ = writeln!(
        w,
        "  instantiate, set up, one 10 ms step, free (Fig. 11, rtol 1e-6; median of {} x {} cycles): FMU {:.1} us,",
        inst.reps,
        inst.cycles,
        inst.fmu * 1e6
    );
    let _ = writeln!(
        w,
        "    CVODE behind its shell {:.1} us, bare CVODE (create, one step, free) {:.1} us; FMU / CVODE {:.2}, target <= {INSTANTIATION_GOAL}   {}",
        inst.peer * 1e6,
        inst.bare * 1e6,
        ratio,
        verdict(ratio <= INSTANTIATION_GOAL)
    );
    s
}

/// One summary line per case against `drivers`, then the count of cases met.
fn summary(w: &mut String, results: &[CaseResult], drivers: &[CsDriver], label: &str) {
    let mut cases_met = 0;
    for r in results {
        let rs = ratios(r, drivers);
        cases_met += met(&rs) as usize;
        let shown: Vec<String> = rs
            .iter()
            .map(|(e, v)| match v {
                Ok(x) => format!("{e:.0e}: {x:.2}"),
                Err(why) => format!("{e:.0e}: ({why})"),
            })
            .collect();
        let _ = writeln!(
            w,
            "  {:<10} {:2.0} ms  {}   {}",
            r.case.name,
            r.case.h * 1e3,
            shown.join("  "),
            verdict(met(&rs))
        );
    }
    let _ = writeln!(
        w,
        "  {label}: {cases_met} of {} met   {}",
        results.len(),
        verdict(cases_met == results.len())
    );
}

pub fn json(results: &[CaseResult], inst: &Instantiation) -> String {
    let mut s = String::from("{\"cases\": [");
    for (i, r) in results.iter().enumerate() {
        let c = r.case;
        let _ = write!(
            s,
            "{}{{\"case\": \"{}\", \"h\": {}, \"t_end\": {}, \"what\": \"{}\", \"reference_gap\": {:e}, \"met\": {}, \"met_stopping_drivers\": {}, \"points\": [",
            if i > 0 { ", " } else { "" },
            c.name,
            c.h,
            c.t_end(),
            c.what,
            r.reference_gap,
            met(&ratios(r, &EVERY_DRIVER)),
            met(&ratios(r, &STOPPING_DRIVERS))
        );
        for (j, p) in r.points.iter().enumerate() {
            // JSON has no NaN: a failed run's figures are null.
            let num = |x: f64| {
                if x.is_finite() {
                    format!("{x:e}")
                } else {
                    "null".into()
                }
            };
            let _ = write!(
                s,
                "{}{{\"solver\": \"{}\", \"rtol\": {:e}, \"secs\": {}, \"bare_secs\": {}, \"error\": {}, \"counts\": \"{}\", \"failed\": {}}}",
                if j > 0 { ", " } else { "" },
                p.driver.name(),
                p.rtol,
                num(p.secs),
                num(p.bare_secs),
                num(p.error),
                p.counts.as_deref().unwrap_or("unverified"),
                p.failed.as_ref().map_or("null".into(), |w| format!("\"{w}\""))
            );
        }
        s.push_str("]}");
    }
    let _ = writeln!(
        s,
        "], \"instantiate\": {{\"fmu\": {:e}, \"peer\": {:e}, \"bare\": {:e}, \"cycles\": {}}}}}",
        inst.fmu, inst.peer, inst.bare, inst.cycles
    );
    s
}
