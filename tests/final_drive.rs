//! TrackedVehicle's compliant final drive (src/physics/final_drive.rs) along whole
//! manoeuvres: the energy the drives deliver, `int T_shaft omega_in dt`, equals the hull's
//! and the sprockets' kinetic energy, the shafts' strain energy and what sliding and the
//! shafts' damping dissipate; and a stiff shaft approaches the rigid vehicle (tests/rigid_head.rs:
//! the rigid default steps the 6-state vehicle bit for bit).
use nalgebra::SVector;
use tracked_vehicle::integrator::{OdeSystem, Options, Solver};
use tracked_vehicle::physics::final_drive::{
    FinalDrive, SpeedVehicle, N_SPEED_STATES, SPROCKET_L, SPROCKET_R,
};
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, Vehicle};

const N: usize = N_SPEED_STATES + 1;
/// The delivered energy's index.
const E: usize = N_SPEED_STATES;

/// The vehicle through its drive, plus the energy the drives deliver less what sliding and
/// the shafts' damping dissipate.
struct Energy(SpeedVehicle);

impl OdeSystem<N> for Energy {
    fn rhs(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        let x = SVector::<f64, N_SPEED_STATES>::from_iterator(y.iter().copied().take(E));
        let mut dx = SVector::zeros();
        self.0.rhs(t, &x, &mut dx);
        dy.fixed_rows_mut::<N_SPEED_STATES>(0).copy_from(&dx);
        let o = self.0.outputs(&x);
        let f = &o.forces;
        dy[E] = f.left.sprocket_power + f.right.sprocket_power
            - o.sliding_power
            - self.0.damping_power(&x);
    }
}

fn drive() -> FinalDrive {
    FinalDrive {
        stiffness: 2e5,
        damping: 800.0,
        sprocket_inertia: 1.0,
    }
}

/// Hull, sprockets and shafts: the energy stored at `y`.
fn stored(sv: &SpeedVehicle, y: &SVector<f64, N>) -> f64 {
    let p = &sv.vehicle.params;
    let x = SVector::<f64, N_SPEED_STATES>::from_iterator(y.iter().copied().take(E));
    0.5 * p.mass * (y[idx::U].powi(2) + y[idx::V].powi(2))
        + 0.5 * p.yaw_inertia * y[idx::R].powi(2)
        + 0.5 * sv.drive.sprocket_inertia * (y[SPROCKET_L].powi(2) + y[SPROCKET_R].powi(2))
        + sv.shaft_energy(&x)
}

/// Drive speeds along a ramp to 4 m/s in 1 s, then a turn at n = 1.69 from 2 s.
fn omegas(t: f64) -> Inputs {
    let n = if t >= 2.0 { 1.69 } else { 1.0 };
    let (omega_left, omega_right) = sprocket_speeds(n, 4.0 * t.min(1.0), 0.3);
    Inputs {
        omega_left,
        omega_right,
    }
}

/// Runs from rest with the drive speeds of [`omegas`] held over 10 ms steps; the worst
/// `|delivered - stored|` relative to the stored energy's largest value, and the final state,
/// at relative tolerance `rtol`.
fn run(drive: FinalDrive, t_end: f64, rtol: f64) -> (f64, SVector<f64, N>) {
    let mut atol = SVector::<f64, N>::from_element(rtol * 1e-2);
    atol[E] = rtol;
    let mut integ = Solver::new(Options::new(rtol, atol).with_max_steps(10_000_000));
    let (h, mut y, mut worst, mut scale) = (0.01, SVector::<f64, N>::zeros(), 0.0f64, 0.0f64);
    for k in 0..(t_end / h).round() as usize {
        let t = k as f64 * h;
        let sv = SpeedVehicle {
            vehicle: Vehicle::new(Params::default(), omegas(t)),
            drive,
        };
        integ.reset();
        integ.advance(&Energy(sv), t, &mut y, t + h).unwrap();
        let e = stored(&sv, &y);
        scale = scale.max(e);
        worst = worst.max((y[E] - e).abs());
    }
    (worst / scale, y)
}

#[test]
fn the_drives_energy_fills_hull_sprockets_and_shafts_and_pays_sliding_and_damping() {
    let (err, y) = run(drive(), 2.5, 1e-9);
    assert!(err < 1e-6, "energy balance off by {err:e}");
    // The manoeuvre did load the shafts and turn the vehicle.
    assert!(y[idx::U] > 2.0 && y[idx::R] > 0.1, "{y}");
}

#[test]
fn a_stiffer_shaft_approaches_the_rigid_vehicle() {
    let rigid = run(FinalDrive::default(), 2.5, 1e-7).1;
    let error = |k: f64| {
        // Critically damped against J_s: c = 2 sqrt(k J_s).
        let d = FinalDrive {
            stiffness: k,
            damping: 2.0 * (k * 0.1).sqrt(),
            sprocket_inertia: 0.1,
        };
        let y = run(d, 2.5, 1e-7).1;
        [idx::U, idx::V, idx::R]
            .iter()
            .map(|&i| (y[i] - rigid[i]).abs())
            .fold(0.0, f64::max)
    };
    let (soft, stiff) = (error(1e5), error(1e6));
    assert!(stiff < 0.2 * soft, "{soft:e} -> {stiff:e}");
    assert!(stiff < 1e-2, "{stiff:e}");
}
