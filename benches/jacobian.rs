//! `cargo bench --bench jacobian`: the exact Jacobian (forward-mode duals) against the central
//! differences it replaced and against one rhs, per system. Medians over repeated runs; the
//! machines here are shared, so read the figures beside each other, not as absolutes.
use nalgebra::{SMatrix, SVector};
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::integrator::jacobian::central_difference;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::drive::{Command, DriveParams, SpeedDrive};
use tracked_vehicle::physics::monolithic::Monolithic;
use tracked_vehicle::physics::torque_vehicle::TorqueVehicle;
use tracked_vehicle::physics::{sprocket_speeds, Inputs, Params, Vehicle};

/// Median over 15 runs of `n` calls of `f`, in ns per call.
fn ns_per_call(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut t: Vec<f64> = (0..15)
        .map(|_| {
            let start = Instant::now();
            for i in 0..n {
                f(i);
            }
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[7] / n as f64 * 1e9
}

/// `(rhs, exact Jacobian, central differences)` in ns for `sys` at `y`, the central
/// differences in the columns `cols` with the floors the models used (a tenth of the slip
/// regularisation for velocities).
fn measure<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    y: SVector<f64, N>,
    cols: &[usize],
    floor: [f64; N],
    n: usize,
) -> (f64, f64, f64) {
    let wiggle = |i: usize| {
        let mut y = y;
        y[cols[0]] += (i & 7) as f64 * 1e-9; // defeat hoisting
        y
    };
    let mut dy = SVector::zeros();
    let rhs = ns_per_call(n, |i| {
        sys.rhs(0.0, black_box(&wiggle(i)), &mut dy);
        black_box(&dy);
    });
    let mut jac = SMatrix::zeros();
    let exact = ns_per_call(n, |i| {
        sys.jacobian(0.0, black_box(&wiggle(i)), &dy, &mut jac);
        black_box(&jac);
    });
    let f = |y: &SVector<f64, N>| {
        let mut d = SVector::zeros();
        sys.rhs(0.0, y, &mut d);
        d
    };
    let cd = ns_per_call(n, |i| {
        jac.fill(0.0);
        central_difference(f, black_box(&wiggle(i)), cols, cols, &floor, &mut jac);
        black_box(&jac);
    });
    (rhs, exact, cd)
}

fn main() {
    let eps = Params::default().slip_regularization;
    let v = 0.1 * eps;
    let (ol, or) = sprocket_speeds(1.69, 5.6, 0.3);
    println!("Jacobian cost (ns per call; median of 15 runs), Fig. 11 state");
    println!(
        "{:<34} {:>9} {:>11} {:>11} {:>9} {:>9}",
        "system", "rhs", "exact J", "central J", "exact/rhs", "cd/exact"
    );
    let row = |name: &str, (rhs, exact, cd): (f64, f64, f64)| {
        println!(
            "{name:<34} {rhs:>9.0} {exact:>11.0} {cd:>11.0} {:>9.2} {:>9.2}",
            exact / rhs,
            cd / exact
        );
    };
    for n in [0, 10, 100] {
        let p = Params {
            n_sections: n,
            ..Params::default()
        };
        let veh = Vehicle::new(
            p,
            Inputs {
                omega_left: ol,
                omega_right: or,
            },
        );
        let y = SVector::from([1.0, 2.0, 0.3, 1.4, -2.5, 2.8]);
        let calls = if n == 100 { 2_000 } else { 20_000 };
        let name = format!("Vehicle (6), N = {n}");
        row(&name, measure(&veh, y, &[3, 4, 5], [v; 6], calls));
    }
    let tv = TorqueVehicle {
        drive_torque: (9000.0, -3000.0),
        ..TorqueVehicle::default()
    };
    let y = SVector::from([1.0, 2.0, 0.3, 1.4, -2.5, 2.8, ol, or]);
    let mut floor = [v; 8];
    floor[6] = v / 0.3;
    floor[7] = v / 0.3;
    row(
        "TorqueVehicle (8)",
        measure(&tv, y, &[3, 4, 5, 6, 7], floor, 20_000),
    );
    let m = Monolithic {
        vehicle: Params::default(),
        drive: DriveParams::default(),
        speed_command: 5.6,
        steer_ratio: 1.69,
    };
    let y = SVector::from([1.0, 2.0, 0.3, 1.4, -2.5, 2.8, ol, or, 0.1, -0.2]);
    let floor = [1.0, 1.0, 1e-3, v, v, v, v / 0.3, v / 0.3, 1e-4, 1e-4];
    let all: Vec<usize> = (0..10).collect();
    row("Monolithic (10)", measure(&m, y, &all, floor, 20_000));
    let sd = SpeedDrive {
        params: DriveParams::default(),
        command: Command {
            speed: 5.0,
            steer_ratio: 1.69,
        },
        load_torque: [3000.0, -1200.0],
    };
    let y = SVector::from([20.5, 12.2, 0.05, 0.02]);
    row(
        "SpeedDrive (4)",
        measure(&sd, y, &[0, 1, 2, 3], [1e-4; 4], 200_000),
    );
}
