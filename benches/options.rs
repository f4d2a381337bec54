//! `cargo bench --bench options`: the right-hand side with the options beyond the paper
//! (docs/model.md section 10) against the paper's, over 64 turning states: each case's runs
//! alternate with the paper's and the ratio is the median of the rounds' (the machines here are
//! shared).
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::{sprocket_speeds, Inputs, Params, Vehicle};

#[allow(dead_code)] // the profile's text and the child's output: fmu_capi reads them, not this bench
#[path = "shared/callgrind.rs"]
mod shared_callgrind;
use shared_callgrind::count_child;

/// One rhs over a spread of turning states, timed a run at a time.
struct Runs {
    veh: Vehicle,
    states: Vec<SVector<f64, 6>>,
    reps: usize,
}

impl Runs {
    fn new(p: Params) -> Self {
        let (ol, or) = sprocket_speeds(1.69, 5.6, p.sprocket_radius);
        let inputs = Inputs {
            omega_left: ol,
            omega_right: or,
        };
        let veh = Vehicle::new(p, inputs);
        let states = (0..64)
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
        let mut runs = Self {
            veh,
            states,
            reps: 1,
        };
        // About 10 ms a run whatever one rhs costs.
        let once = runs.run();
        runs.reps = (1e7 / (once * 64.0)).clamp(2.0, 300.0) as usize;
        runs
    }

    /// Nanoseconds per rhs over one run.
    fn run(&self) -> f64 {
        let mut dy = SVector::zeros();
        let start = Instant::now();
        for _ in 0..self.reps {
            for y in &self.states {
                self.veh.rhs(0.0, black_box(y), &mut dy);
                black_box(&dy);
            }
        }
        start.elapsed().as_nanos() as f64 / (self.reps * self.states.len()) as f64
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Rounds of one run of the paper's rhs and one of the case's, back to back: the medians of
/// the case's times and of the ratios in each round. A slow stretch of the shared machine
/// then spoils a round's ratio, not the median.
fn against_paper(paper: &Runs, case: &Runs) -> (f64, f64) {
    const ROUNDS: usize = 15;
    let (mut times, mut ratios) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let base = paper.run();
        let t = case.run();
        times.push(t);
        ratios.push(t / base);
    }
    (median(times), median(ratios))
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

/// The cases of one section count `n`, the paper's first.
fn cases(n: u32) -> [(&'static str, Params); 5] {
    let paper = Params {
        n_sections: n,
        ..Params::default()
    };
    let shear = |p: Params| Params {
        track_model: 1,
        ..p
    };
    [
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
    ]
}

/// Repetitions of the 64 states that a counted run takes.
const COUNTED_REPS: usize = 8;

/// The run callgrind counts (`--toggle-collect`): nothing else is inside it.
#[inline(never)]
fn counted(runs: &Runs) -> f64 {
    runs.run()
}

/// Instructions per rhs of each case (`cases(n)[i]`), by re-running this binary under
/// callgrind, counting [`counted`] alone: `None` without valgrind or where a run fails.
fn instructions(n: u32, i: usize) -> Option<f64> {
    let args = ["--count".to_string(), n.to_string(), i.to_string()];
    let p = count_child(&args, "options::counted").ok()?;
    Some(p.total as f64 / (COUNTED_REPS * 64) as f64)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("cargo bench --bench options [-- --no-callgrind]: the rhs with the options beyond the paper against the paper's (medians, ratios, instructions where valgrind is installed, the budgets' verdicts)");
        return;
    }
    // cargo nextest lists every target (--list): a bench has no tests to list.
    if args.iter().any(|a| a == "--list") {
        return;
    }
    // Child mode (under callgrind): one counted run of one case.
    if let Some(k) = args.iter().position(|a| a == "--count") {
        let (n, i): (u32, usize) = match (args.get(k + 1), args.get(k + 2)) {
            (Some(n), Some(i)) => (n.parse().expect("n"), i.parse().expect("case")),
            _ => panic!("--count N CASE"),
        };
        let mut runs = Runs::new(cases(n)[i].1);
        runs.reps = COUNTED_REPS;
        black_box(counted(&runs));
        return;
    }
    let callgrind = !args.iter().any(|a| a == "--no-callgrind")
        && std::process::Command::new("valgrind")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success());
    println!("one rhs over 64 turning states, median of 15 runs; ratio: median over the rounds of a run of the case after one of the paper's rhs (defaults)");
    if callgrind {
        println!("instructions: callgrind, inside {COUNTED_REPS} x 64 rhs (load-independent)");
    } else {
        println!("instructions: not counted (valgrind not found, or --no-callgrind)");
    }
    println!(
        "  {:<58} {:>10} {:>10} {:>8} {:>10} {:>8}",
        "", "nSections", "ns", "x paper", "Ir", "x paper"
    );
    let mut ratios = Vec::new();
    for n in [0, 10] {
        let cases = cases(n);
        let base = Runs::new(cases[0].1);
        let mut base_ir = None;
        for (i, (what, p)) in cases.into_iter().enumerate() {
            let (ns, ratio) = against_paper(&base, &Runs::new(p));
            let ir = callgrind.then(|| instructions(n, i)).flatten();
            if i == 0 {
                base_ir = ir; // the paper's, first
            }
            let ir_ratio = ir.zip(base_ir).map(|(a, b)| a / b);
            let show =
                |x: Option<f64>, prec: usize| x.map_or("-".to_string(), |x| format!("{x:.prec$}"));
            println!(
                "  {what:<58} {n:>10} {ns:>10.0} {ratio:>8.2} {:>10} {:>8}",
                show(ir, 0),
                show(ir_ratio, 2)
            );
            ratios.push((n, i, ratio, ir_ratio));
        }
    }
    // The budgets (docs/model.md section 10): 2x the paper's for Coulomb's law with the
    // options, 20x for the shear law alone in the continuous limit at the default tolerance;
    // the verdict on the time, the instructions' ratio beside it.
    let verdict = |x: f64, bound: f64| if x <= bound { "MET" } else { "MISSED" };
    println!("budgets (x the paper's rhs, same run; verdict on the time, instructions beside)");
    for (n, i, x, ir_ratio) in ratios {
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
        let ir = ir_ratio.map_or(String::new(), |r| format!("   (instructions {r:.2})"));
        println!(
            "  {what:<58} {n:>10} {x:>10.2} <= {bound:<4} {}{ir}",
            verdict(x, bound)
        );
    }
}
