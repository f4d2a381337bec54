//! The TrackedVehicle FMU steps the six states of the vehicle alone while its final drive is
//! rigid (`HeadSolver`): its Co-Simulation states are the six-state vehicle's to the bit, its
//! saved states continue bit for bit in both modes, and a run with the compliant drive after
//! a rigid one (and a rigid one after that) is the run of a fresh instance.
use nalgebra::SVector;
use tracked_vehicle::fmi::model::{Context, FmuModel};
use tracked_vehicle::fmus::tracked_vehicle::{rigid_solver, SPROCKET_SPEED};
use tracked_vehicle::fmus::TrackedVehicle;
use tracked_vehicle::physics::final_drive::{FinalDrive, N_SPEED_STATES};
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, State, Vehicle};

const H: f64 = 0.01;
type Y = SVector<f64, N_SPEED_STATES>;

/// Drive speeds along a ramp to 4 m/s in 1 s, then a turn at n = 1.69 from 2 s.
fn omegas(t: f64) -> Inputs {
    let n = if t >= 2.0 { 1.69 } else { 1.0 };
    let (omega_left, omega_right) = sprocket_speeds(n, 4.0 * t.min(1.0), 0.3);
    Inputs {
        omega_left,
        omega_right,
    }
}

fn compliant() -> FinalDrive {
    FinalDrive {
        stiffness: 2e5,
        damping: 300.0,
        sprocket_inertia: 1.0,
    }
}

/// `m` initialised with `drive`, from rest.
fn start(m: &mut TrackedVehicle, drive: FinalDrive) {
    m.system.drive = drive;
    m.state = Y::zeros();
    m.exit_initialization().unwrap();
}

/// Points `from..to` of [`omegas`] held over 10 ms steps; the states after each.
fn steps(m: &mut TrackedVehicle, from: usize, to: usize) -> Vec<Y> {
    (from..to)
        .map(|k| {
            let t = k as f64 * H;
            let w = omegas(t);
            m.set_input(
                "omegaLeft",
                SPROCKET_SPEED,
                w.omega_left,
                |s| s.vehicle.inputs.omega_left,
                |s, x| s.vehicle.inputs.omega_left = x,
            )
            .unwrap();
            m.set_input(
                "omegaRight",
                SPROCKET_SPEED,
                w.omega_right,
                |s| s.vehicle.inputs.omega_right,
                |s, x| s.vehicle.inputs.omega_right = x,
            )
            .unwrap();
            m.do_step(t, H).unwrap();
            m.state
        })
        .collect()
}

fn bits(y: &[Y]) -> Vec<u64> {
    y.iter()
        .flat_map(|y| y.iter().map(|x| x.to_bits()))
        .collect()
}

#[test]
fn the_rigid_fmu_steps_the_six_state_vehicle_to_the_bit() {
    let mut m = TrackedVehicle::instantiate(&Context::default());
    start(&mut m, FinalDrive::default());
    let ys = steps(&mut m, 0, 400);
    let rtol = m.tolerance.effective();
    let mut six = rigid_solver(rtol, 0);
    let mut y6 = State::zeros();
    let mut held = Inputs::default();
    for (k, y) in ys.iter().enumerate() {
        let t = k as f64 * H;
        // The shell drops the step in flight on a new input value.
        if omegas(t) != held {
            six.inputs_changed();
            held = omegas(t);
        }
        six.advance_dense(
            &Vehicle::new(Params::default(), omegas(t)),
            t,
            &mut y6,
            t + H,
        )
        .unwrap();
        for i in 0..6 {
            assert_eq!(y6[i].to_bits(), y[i].to_bits(), "state {i} at {t}");
        }
        assert!(
            y.iter().skip(6).all(|&x| x == 0.0),
            "held states moved at {t}"
        );
    }
    assert!(y6[idx::R] > 0.3);
}

#[test]
fn saved_states_continue_bit_for_bit_rigid_and_compliant() {
    for drive in [FinalDrive::default(), compliant()] {
        let mut m = TrackedVehicle::instantiate(&Context::default());
        start(&mut m, drive);
        steps(&mut m, 0, 150);
        // fmi2GetFMUstate clones the model; fmi2SerializeFMUstate writes it with postcard.
        let bytes = postcard::to_allocvec(&m).unwrap();
        let mut copy: TrackedVehicle = postcard::from_bytes(&bytes).unwrap();
        copy.check_restored().unwrap();
        let mut clone = m.clone();
        let a = steps(&mut m, 150, 300);
        assert_eq!(bits(&a), bits(&steps(&mut copy, 150, 300)), "{drive:?}");
        assert_eq!(bits(&a), bits(&steps(&mut clone, 150, 300)), "{drive:?}");
        // A state whose integrator does not fit its drive is refused.
        let mut other: TrackedVehicle = postcard::from_bytes(&bytes).unwrap();
        other.system.drive = if drive.is_compliant() {
            FinalDrive::default()
        } else {
            compliant()
        };
        assert!(other.check_restored().is_err(), "{drive:?}");
        // Compliant, the sprockets move; rigid, they stay.
        assert_eq!(a[149][6] != 0.0, drive.is_compliant());
    }
}

#[test]
fn switching_the_drive_between_runs_gives_each_runs_fresh_bits() {
    let fresh = |drive| {
        let mut m = TrackedVehicle::instantiate(&Context::default());
        start(&mut m, drive);
        bits(&steps(&mut m, 0, 300))
    };
    let (rigid, soft) = (fresh(FinalDrive::default()), fresh(compliant()));
    assert_ne!(rigid, soft);
    let mut m = TrackedVehicle::instantiate(&Context::default());
    for (drive, want) in [
        (FinalDrive::default(), &rigid),
        (compliant(), &soft),
        (FinalDrive::default(), &rigid),
    ] {
        start(&mut m, drive);
        assert_eq!(&bits(&steps(&mut m, 0, 300)), want, "{drive:?}");
    }
}
