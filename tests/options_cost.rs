//! Cost of the right-hand side with the options of SPEC section 8 against the paper's (issue 15
//! item 7). A measurement: run it in release, alone on the machine,
//! `cargo test --release --test options_cost -- --ignored --nocapture`.
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::{sprocket_speeds, Inputs, Params, Vehicle};

/// Median over 7 runs of the nanoseconds per rhs over a spread of turning states.
fn ns_per_rhs(p: Params) -> f64 {
    let (ol, or) = sprocket_speeds(1.69, 5.6, p.sprocket_radius);
    let veh = Vehicle::new(
        p,
        Inputs {
            omega_left: ol,
            omega_right: or,
        },
    );
    let states: Vec<SVector<f64, 6>> = (0..64)
        .map(|i| {
            let t = i as f64 * 0.37;
            SVector::from([
                0.0,
                0.0,
                t,
                1.0 + 4.0 * t.sin().abs(),
                -2.0 * t.cos(),
                2.5 * (1.3 * t).sin(),
            ])
        })
        .collect();
    let mut dy = SVector::zeros();
    let mut runs: Vec<f64> = (0..7)
        .map(|_| {
            let start = Instant::now();
            let reps = 300;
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

#[test]
#[ignore = "a timing: run in release, alone"]
fn every_option_costs_at_most_what_is_stated() {
    for n in [0, 10] {
        let paper = Params {
            n_sections: n,
            ..Params::default()
        };
        let (a, b) = (ns_per_rhs(paper), ns_per_rhs(every_option(paper)));
        let lateral = ns_per_rhs(Params {
            longitudinal_weight_transfer: false,
            ..every_option(paper)
        });
        println!(
            "nSections {n}: paper {a:.0} ns, every option {b:.0} ns ({:.2}x), without longitudinal transfer {lateral:.0} ns ({:.2}x)",
            b / a,
            lateral / a
        );
        // Measured on a shared 2-core machine: 1.5x to 2.3x (continuous), 1.6x to 1.8x (10
        // sections); the bound leaves room for the machine's noise.
        assert!(b / a < 3.0, "every option costs {:.2}x the paper", b / a);
        // The shear-displacement law: quadrature along the track in the continuous limit (no
        // closed form), a closed-form integral per section. What it costs is reported, and
        // bounded by what was measured (docs/model.md section 10): continuous 211x (the
        // graded rule's up to 456 nodes a track), 10 sections 14x (an exp and an asinh a section),
        // with every option, on the shared machine.
        let shear = |p: Params| Params {
            track_model: 1,
            ..p
        };
        let (s, s_alone) = (
            ns_per_rhs(shear(every_option(paper))),
            ns_per_rhs(shear(paper)),
        );
        println!(
            "nSections {n}: shear displacement with every option {s:.0} ns ({:.1}x the paper), alone {s_alone:.0} ns ({:.1}x)",
            s / a,
            s_alone / a
        );
        let bound = if n == 0 { 500.0 } else { 40.0 };
        assert!(s / a < bound, "the shear law costs {:.1}x the paper", s / a);
    }
}
