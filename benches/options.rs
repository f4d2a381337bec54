//! `cargo bench --bench options`: the right-hand side with the options beyond the paper
//! (docs/model.md section 10) against the paper's, over 64 turning states; medians of 7 runs of the same
//! process, so the ratios are what to read (the machines here are shared).
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::{sprocket_speeds, Inputs, Params, Vehicle};

/// Median over 7 runs of the nanoseconds per rhs over a spread of turning states.
fn ns_per_rhs(p: Params) -> f64 {
    let (ol, or) = sprocket_speeds(1.69, 5.6, p.sprocket_radius);
    let inputs = Inputs {
        omega_left: ol,
        omega_right: or,
    };
    let veh = Vehicle::new(p, inputs);
    let states: Vec<SVector<f64, 6>> = (0..64)
        .map(|i| {
            let t = i as f64 * 0.37;
            let (u, v, r) = (
                1.0 + 4.0 * t.sin().abs(),
                -2.0 * t.cos(),
                2.5 * (1.3 * t).sin(),
            );
            SVector::from([0.0, 0.0, t, u, v, r])
        })
        .collect();
    let mut dy = SVector::zeros();
    // About 20 ms a run whatever one rhs costs.
    let start = Instant::now();
    veh.rhs(0.0, &states[0], &mut dy);
    let reps = (2e7 / (start.elapsed().as_nanos() as f64 * 64.0)).clamp(2.0, 300.0) as usize;
    let mut runs: Vec<f64> = (0..7)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                for y in &states {
                    veh.rhs(0.0, black_box(y), &mut dy);
                    black_box(&dy);
                }
            }
            start.elapsed().as_nanos() as f64 / (reps * states.len()) as f64
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    runs[3]
}

/// Every option of docs/model.md section 10 on, Coulomb's law kept.
fn every_option(p: Params) -> Params {
    Params {
        slope_angle: 0.1,
        slope_heading: 0.7,
        rolling_resistance: 0.04,
        cg_offset: 0.25,
        longitudinal_weight_transfer: true,
        mu_right_factor: 0.8,
        ..p
    }
}

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!("cargo bench --bench options: the rhs with the options beyond the paper against the paper's (medians, ratios, the budgets' verdicts)");
        return;
    }
    // cargo nextest lists every target (--list): a bench has no tests to list.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    println!("one rhs over 64 turning states, median of 7 runs; ratio to the paper's rhs (defaults) in the same run");
    println!(
        "  {:<58} {:>10} {:>10} {:>8}",
        "", "nSections", "ns", "x paper"
    );
    let mut ratios = Vec::new();
    for n in [0, 10] {
        let paper = Params {
            n_sections: n,
            ..Params::default()
        };
        let shear = |p: Params| Params {
            track_model: 1,
            ..p
        };
        let cases = [
            ("the paper (defaults)", paper),
            ("every Coulomb option", every_option(paper)),
            ("every Coulomb option but longitudinal transfer", {
                Params {
                    longitudinal_weight_transfer: false,
                    ..every_option(paper)
                }
            }),
            ("shear displacement (trackModel 1) alone", shear(paper)),
            (
                "shear displacement with every option",
                shear(every_option(paper)),
            ),
        ];
        // The paper's rhs measured beside each case, its least taken: a slow first run (the
        // clock ramping up) would otherwise flatter every ratio.
        let mut base = f64::INFINITY;
        let times: Vec<f64> = cases
            .iter()
            .map(|&(_, p)| {
                base = base.min(ns_per_rhs(paper));
                ns_per_rhs(p)
            })
            .collect();
        base = base.min(times[0]);
        for (i, ((what, _), ns)) in cases.into_iter().zip(times).enumerate() {
            let ns = if i == 0 { base } else { ns };
            println!("  {what:<58} {n:>10} {ns:>10.0} {:>8.2}", ns / base);
            ratios.push((n, i, ns / base));
        }
    }
    // The budgets (docs/model.md section 10): 2x the paper's for Coulomb's law with the
    // options, 20x for the shear law alone in the continuous limit at the default tolerance.
    let verdict = |x: f64, bound: f64| if x <= bound { "MET" } else { "MISSED" };
    println!("budgets (x the paper's rhs, same run)");
    for (n, i, x) in ratios {
        let bound = match i {
            1 | 2 => 2.0,
            3 if n == 0 => 20.0,
            _ => continue,
        };
        let what = [
            "",
            "every Coulomb option",
            "every Coulomb option but longitudinal transfer",
            "shear displacement alone",
        ][i];
        println!(
            "  {what:<58} {n:>10} {x:>10.2} <= {bound:<4} {}",
            verdict(x, bound)
        );
    }
}
