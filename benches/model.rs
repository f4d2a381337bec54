//! `cargo bench --bench model`: the model core's cost. Prints medians over repeated
//! runs; machines here are shared, so read the figures beside each other, not as absolutes.
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::integrator::lu::Lu;
use tracked_vehicle::integrator::{Auto, OdeSystem, Options, Solver};
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, State, Vehicle};

/// Median of `reps` timings of `f`, in seconds.
fn median_secs(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn rhs_ns(n_sections: u32) -> f64 {
    let p = Params {
        n_sections,
        ..Params::default()
    };
    let vehicle = Vehicle::new(
        p,
        Inputs {
            omega_left: 20.0,
            omega_right: 11.0,
        },
    );
    let y = State::new(1.0, 2.0, 0.3, 4.0, -0.3, 0.7);
    let mut dy = State::zeros();
    let n = 200_000;
    median_secs(15, || {
        let mut yy = y;
        for i in 0..n {
            yy[idx::U] = 4.0 + (i & 7) as f64 * 1e-3; // defeat hoisting
            vehicle.rhs(0.0, black_box(&yy), &mut dy);
            black_box(&dy);
        }
    }) / n as f64
        * 1e9
}

/// 60 s in 10 ms communication steps, as an FMU importer would run it: landing on each point
/// (`advance`), or stepping over them and interpolating (`advance_dense`, what the FMU does).
fn run_60s(vehicle: &Vehicle, vn: f64, dense: bool) -> (f64, Solver<6, Auto<6>>) {
    let rtol = 1e-6;
    let atol = State::new(1.0, 1.0, 1e-2, 1e-2, 1e-2, 1e-3) * rtol;
    let options = Options::new(rtol, atol).with_max_step(1.0);
    let mut last = Solver::with_method(options, Auto::default());
    let secs = median_secs(21, || {
        let mut solver = Solver::with_method(options, Auto::default());
        let mut y = State::zeros();
        y[idx::U] = vn;
        for i in 0..6000 {
            let t0 = i as f64 * 0.01;
            if dense {
                solver
                    .advance_dense(vehicle, t0, &mut y, t0 + 0.01)
                    .unwrap();
            } else {
                solver.advance(vehicle, t0, &mut y, t0 + 0.01).unwrap();
            }
        }
        black_box(&y);
        last = solver;
    });
    (secs, last)
}

/// The iteration matrix `I/(h gamma) - J` of a Fig. 11 state: factorise, then 4 solves (one
/// Rosenbrock step's use), by the crate's explicit inverse (Gauss-Jordan: solves are mat-vecs)
/// and by nalgebra's fixed-size `LU` (triangular solves). Returns ns per (factorise
/// + 4 solves) and per solve, and the largest difference between the two solutions.
fn lu_compare(vehicle: &Vehicle) -> ([(f64, f64); 2], f64) {
    let y = State::new(1.0, 2.0, 0.3, 4.0, -0.3, 0.7);
    let mut f0 = State::zeros();
    vehicle.rhs(0.0, &y, &mut f0);
    let mut jac = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    vehicle.jacobian(0.0, &y, &f0, &mut jac);
    let m = nalgebra::SMatrix::<f64, 6, 6>::identity() / (0.05 * 0.435_866_521_508_459) - jac;
    let n = 100_000;
    let b = f0;
    let ns = |secs: f64| secs / n as f64 * 1e9;
    let hand = ns(median_secs(15, || {
        for _ in 0..n {
            let lu = Lu::new(black_box(m)).unwrap();
            let mut x = b;
            for _ in 0..4 {
                lu.solve_mut(&mut x);
            }
            black_box(&x);
        }
    }));
    let nalg = ns(median_secs(15, || {
        for _ in 0..n {
            let lu = black_box(m).lu();
            let mut x = b;
            for _ in 0..4 {
                lu.solve_mut(&mut x);
            }
            black_box(&x);
        }
    }));
    let (lu_h, lu_n) = (Lu::new(m).unwrap(), m.lu());
    let hand_solve = ns(median_secs(15, || {
        let mut x = b;
        for _ in 0..n {
            lu_h.solve_mut(black_box(&mut x));
        }
        black_box(&x);
    }));
    let nalg_solve = ns(median_secs(15, || {
        let mut x = b;
        for _ in 0..n {
            lu_n.solve_mut(black_box(&mut x));
        }
        black_box(&x);
    }));
    let (mut xh, mut xn) = (b, b);
    lu_h.solve_mut(&mut xh);
    lu_n.solve_mut(&mut xn);
    let diff = (xh - xn).amax() / xn.amax();
    ([(hand, hand_solve), (nalg, nalg_solve)], diff)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    println!("model core (medians)");
    println!("  rhs evaluation, continuous limit : {:7.1} ns", rhs_ns(0));
    println!("  rhs evaluation, N = 10 sections  : {:7.1} ns", rhs_ns(10));
    let p = Params::default();
    let (l, r) = sprocket_speeds(1.69, 5.6, p.sprocket_radius);
    let fig11 = Vehicle::new(
        p,
        Inputs {
            omega_left: l,
            omega_right: r,
        },
    );
    let w = 5.0 / p.sprocket_radius;
    let straight = Vehicle::new(
        p,
        Inputs {
            omega_left: w,
            omega_right: w,
        },
    );
    for (name, vehicle, vn) in [
        ("Fig. 11, 5.6 m/s, n = 1.69", &fig11, 5.6),
        ("straight, 5 m/s", &straight, 5.0),
    ] {
        for (mode, dense) in [("landing", false), ("dense", true)] {
            let (secs, solver) = run_60s(vehicle, vn, dense);
            let s = solver.stats();
            println!(
                "  60 s, 10 ms steps, {name:27} {mode:7}: {:7.3} ms  ({} steps, {} rejected, {} rhs, {} jac, {} lu)",
                secs * 1e3,
                s.n_accepted,
                s.n_rejected,
                s.n_rhs,
                s.n_jac,
                s.n_lu
            );
        }
    }
    let ([(hf, hs), (nf, ns)], diff) = lu_compare(&fig11);
    println!("  6x6 iteration matrix, factorise + 4 solves (one step's use) / one solve:");
    println!("    crate's inverse (Gauss-Jordan) : {hf:7.1} ns / {hs:5.1} ns");
    println!("    nalgebra's fixed-size LU       : {nf:7.1} ns / {ns:5.1} ns");
    println!("    solutions differ by {diff:.1e} (relative): not bit-identical; neither allocates");
}
