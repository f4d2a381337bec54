//! `cargo run --release -p tvfmu-cvode-peer -- [--quick] [--fmu FILE] [--json FILE]`
//!
//! Work-precision of the FMU (through its C API) against SUNDIALS CVODE on the same right-hand
//! side: Fig. 11 turn and straight running from rest, 60 s, communication steps of 10 ms and
//! 1 ms, tolerances 1e-4 ... 1e-9 (CVODE 1e-3 ... 1e-11, so that every FMU point has a CVODE
//! time at equal accuracy), absolute tolerances `rtol * ATOL_SCALE` for both. Error: the final
//! state at 60 s against a reference (CVODE at rtol 1e-13), `max_i |y_i - ref_i| / (|ref_i| +
//! ATOL_SCALE_i)`. Times are medians over repeated runs, the FMU and CVODE measured alternately.
//! Part of `scripts/bench` (docs/benchmarks.md).
mod fmu;

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use tracked_vehicle::integrator::Stats;
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, State, Vehicle, N_STATES};
use tvfmu_cvode_peer::cvode::{self, Counters, Driver};
use tvfmu_cvode_peer::{cost_at, error};

const T_END: f64 = 60.0;
const FMU_RTOLS: [f64; 6] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
const CVODE_RTOLS: [f64; 9] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11];
const REFERENCE_RTOL: f64 = 1e-13;

#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub name: &'static str,
    pub u0: f64,
    pub omega: (f64, f64),
}

impl Case {
    fn fig11() -> Case {
        let p = Params::default();
        Case {
            name: "fig11",
            u0: 5.6,
            omega: sprocket_speeds(1.69, 5.6, p.sprocket_radius),
        }
    }

    /// From rest, both sprockets at 5 m/s track speed.
    fn straight() -> Case {
        let w = 5.0 / Params::default().sprocket_radius;
        Case {
            name: "straight",
            u0: 0.0,
            omega: (w, w),
        }
    }

    pub fn steps(&self, h: f64) -> usize {
        (T_END / h).round() as usize
    }

    pub fn vehicle(&self) -> Vehicle {
        Vehicle::new(
            Params::default(),
            Inputs {
                omega_left: self.omega.0,
                omega_right: self.omega.1,
            },
        )
    }

    pub fn y0(&self) -> State {
        let mut y = State::zeros();
        y[idx::U] = self.u0;
        y
    }
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    }
}

/// One work-precision point.
struct Point {
    solver: String,
    rtol: f64,
    secs: f64,
    error: f64,
    counts: String,
}

fn stats_counts(s: &Stats) -> String {
    format!(
        "{}/{}/{}/{}/{}",
        s.n_accepted, s.n_rejected, s.n_rhs, s.n_jac, s.n_lu
    )
}

fn cvode_counts(c: &Counters) -> String {
    format!("{}/{}/{}/{}/{}", c.steps, c.err_fails, c.rhs, c.jac, c.lu)
}

struct Args {
    fmu: PathBuf,
    json: Option<PathBuf>,
    reps: usize,
    profile: Option<String>,
    profile_h: f64,
}

fn args() -> Args {
    let mut a = Args {
        fmu: PathBuf::from("target/fmu/TrackedVehicle.fmu"),
        json: None,
        reps: 7,
        profile: None,
        profile_h: 0.01,
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--quick" => a.reps = 3,
            "--fmu" => a.fmu = it.next().expect("--fmu FILE").into(),
            "--profile" => a.profile = it.next(),
            "--profile-h" => {
                a.profile_h = it
                    .next()
                    .and_then(|h| h.parse().ok())
                    .expect("--profile-h SECONDS")
            }
            "--json" => a.json = Some(it.next().expect("--json FILE").into()),
            "-h" | "--help" => {
                println!("usage: cvode-peer [--quick] [--fmu FILE] [--json FILE]");
                std::process::exit(0);
            }
            other => {
                eprintln!("cvode-peer: unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    a
}

fn main() {
    let args = args();
    let fmu = fmu::Fmu::load(&args.fmu);
    let mut sink = [0.0; N_STATES];
    if let Some(case) = args.profile {
        // One FMU run, for callgrind (see scripts/bench).
        let case = if case == "straight" {
            Case::straight()
        } else {
            Case::fig11()
        };
        fmu.run(&case, 1e-6, args.profile_h, &mut sink);
        return;
    }
    let mut json = String::from("{\"cases\": [");
    println!("Work-precision, 60 s: the FMU through its C API (DoStep + GetReal of the 6 states per point) against");
    println!("SUNDIALS CVODE (BDF, dense LU, DQ Jacobian; built Release -O3 from sundials-sys) on the same rhs.");
    println!("error = max_i |y_i - ref_i| / (|ref_i| + ATOL_SCALE_i) at 60 s; ref = CVODE rtol {REFERENCE_RTOL:e}.");
    println!(
        "counts: steps/rejected(err-test fails)/rhs/Jacobians/LU;  time: median of {} runs",
        args.reps
    );
    let mut first = true;
    for case in [Case::fig11(), Case::straight()] {
        let veh = case.vehicle();
        let (reference, _) = cvode::run(
            &veh,
            &case.y0(),
            REFERENCE_RTOL,
            T_END,
            1,
            Driver::Normal,
            &mut sink,
        );
        let (check, _) = fmu::direct(&case, 1e-12, 0.01);
        let ref_gap = error(&check, &reference);
        for h in [0.01, 0.001] {
            eprintln!("cvode-peer: {} h = {} ms", case.name, h * 1e3);
            let n = case.steps(h);
            let mut points = Vec::new();
            for &rtol in &FMU_RTOLS {
                let (y_direct, stats) = fmu::direct(&case, rtol, h);
                let mut times = Vec::new();
                let mut y = State::zeros();
                for _ in 0..args.reps {
                    let (s, yf) = fmu.run(&case, rtol, h, &mut sink);
                    times.push(s);
                    y = yf;
                }
                let verified = y_direct == y;
                points.push(Point {
                    solver: "FMU".into(),
                    rtol,
                    secs: median(times),
                    error: error(&y, &reference),
                    counts: if verified {
                        stats_counts(&stats)
                    } else {
                        "unverified".into()
                    },
                });
            }
            for driver in [Driver::OneStep, Driver::Normal] {
                for &rtol in &CVODE_RTOLS {
                    let mut times = Vec::new();
                    let mut out = (State::zeros(), Counters::default());
                    for _ in 0..args.reps {
                        let start = Instant::now();
                        out = cvode::run(&veh, &case.y0(), rtol, h, n, driver, &mut sink);
                        times.push(start.elapsed().as_secs_f64());
                        black_box(&sink);
                    }
                    points.push(Point {
                        solver: driver.name().into(),
                        rtol,
                        secs: median(times),
                        error: error(&out.0, &reference),
                        counts: cvode_counts(&out.1),
                    });
                }
            }
            print_case(
                &case, h, &reference, ref_gap, &points, &mut json, &mut first,
            );
        }
    }
    json.push_str("]}\n");
    if let Some(path) = args.json {
        std::fs::write(&path, json).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

fn print_case(
    case: &Case,
    h: f64,
    reference: &State,
    ref_gap: f64,
    points: &[Point],
    json: &mut String,
    first: &mut bool,
) {
    println!();
    println!(
        "{} h = {} ms   (u0 = {} m/s; reference check: FMU at rtol 1e-12 differs by {ref_gap:.1e})",
        case.name,
        h * 1e3,
        case.u0
    );
    let r: Vec<String> = reference.iter().map(|x| format!("{x:e}")).collect();
    println!(
        "  reference final state [X, Y, psi, u, v, r]: [{}]",
        r.join(", ")
    );
    println!(
        "  {:<20} {:>7} {:>10} {:>9}  {:<26} {:>22}",
        "solver", "rtol", "time", "error", "counts", "CVODE/FMU at equal error"
    );
    let curve = |name: &str| -> Vec<(f64, f64)> {
        let mut c: Vec<_> = points
            .iter()
            .filter(|p| p.solver == name)
            .map(|p| (p.error, p.secs))
            .collect();
        c.sort_by(|a, b| a.0.total_cmp(&b.0));
        c
    };
    let (one, normal) = (curve(Driver::OneStep.name()), curve(Driver::Normal.name()));
    for p in points {
        let ratio = if p.solver == "FMU" {
            let r = |c: &[(f64, f64)]| match cost_at(c, p.error) {
                Some(t) => format!("{:.2}", t / p.secs),
                // More accurate than CVODE's most accurate run: a lower bound.
                None if c.first().is_some_and(|&(e, _)| p.error < e) => {
                    format!(">{:.2}", c[0].1 / p.secs)
                }
                None => "-".into(),
            };
            format!("{} / {}", r(&one), r(&normal))
        } else {
            String::new()
        };
        println!(
            "  {:<20} {:>7.0e} {:>8.3}ms {:>9.1e}  {:<26} {:>22}",
            p.solver,
            p.rtol,
            p.secs * 1e3,
            p.error,
            p.counts,
            ratio
        );
    }
    println!("  (ratio: CVODE time interpolated at the FMU's error, ONE_STEP / NORMAL; '>': the FMU is more accurate");
    println!("   than CVODE's most accurate run, whose time it is; '-': less accurate than CVODE's loosest)");
    if !*first {
        json.push(',');
    }
    *first = false;
    let _ = write!(
        json,
        "{{\"case\": \"{}\", \"h\": {h}, \"reference_gap\": {ref_gap:e}, \"points\": [",
        case.name
    );
    for (i, p) in points.iter().enumerate() {
        let _ = write!(
            json,
            "{}{{\"solver\": \"{}\", \"rtol\": {:e}, \"secs\": {:e}, \"error\": {:e}, \"counts\": \"{}\"}}",
            if i > 0 { ", " } else { "" },
            p.solver,
            p.rtol,
            p.secs,
            p.error,
            p.counts
        );
    }
    json.push_str("]}");
}
