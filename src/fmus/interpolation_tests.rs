//! Co-Simulation input and output derivatives of every FMU (the shell's interpolation.rs,
//! through the instance): inputs that follow their polynomials inside the integrator, output
//! derivatives against differences of the outputs along steps, FMU state carrying the
//! derivatives, and the refusals of what FMI 2.0.4 section 4.2.1 does not allow.
use super::shell::{OdeFmu, Shell};
use super::{Drivetrain, DrivetrainTorque, TrackedVehicle, TrackedVehicleTorque};
use crate::fmi::core::instance::{FmuStates, Instance, Interpolation, Lifecycle, Values};
use crate::fmi::core::logging::Status;
use crate::fmi::model::{Access, Causality, FmuModel};
use crate::fmi::testing::{one_error, recorded, take, Log};

fn vr<M: FmuModel>(name: &str) -> u32 {
    M::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name}"))
        .vr
}

/// An instance in stepComplete at t = 0 with tolerance `tol`, after `set` in initialization.
fn started<M: FmuModel>(tol: f64, set: &[(&str, f64)]) -> Instance<M> {
    started_logged(tol, set).0
}

fn started_logged<M: FmuModel>(tol: f64, set: &[(&str, f64)]) -> (Instance<M>, Log) {
    let (mut fmu, log) = recorded::<M>(false);
    assert_eq!(fmu.setup_experiment(Some(tol), 0.0, None), Status::Ok);
    assert_eq!(fmu.enter_initialization_mode(), Status::Ok);
    for &(name, x) in set {
        assert_eq!(fmu.set_real(Some(&[vr::<M>(name)]), Some(&[x])), Status::Ok);
    }
    assert_eq!(fmu.exit_initialization_mode(), Status::Ok);
    take(&log);
    (fmu, log)
}

fn get<M: FmuModel>(fmu: &mut Instance<M>, name: &str) -> f64 {
    let mut x = [f64::NAN];
    assert_eq!(
        fmu.get_real(Some(&[vr::<M>(name)]), Some(&mut x)),
        Status::Ok
    );
    x[0]
}

fn set_rate<M: FmuModel>(fmu: &mut Instance<M>, name: &str, order: i32, x: f64) -> Status {
    fmu.set_real_input_derivatives(Some(&[vr::<M>(name)]), Some(&[order]), Some(&[x]))
}

#[test]
fn input_mut_is_the_kth_input_row_of_every_table() {
    fn check<S: OdeFmu<N>, const N: usize>() {
        let rows: Vec<_> = S::variables()
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .collect();
        for (k, v) in rows.iter().enumerate() {
            let mut m = Shell::<S, N>::instantiate(&Default::default());
            let x = 0.5 * v.max.unwrap().min(3.0) + 0.25;
            let Access::Real { set: Some(set), .. } = v.access else {
                panic!("{}", v.name)
            };
            set(&mut m, x).unwrap();
            assert_eq!(*m.system.input_mut(k), x, "{}", v.name);
        }
    }
    check::<crate::physics::final_drive::SpeedVehicle, 10>();
    check::<crate::physics::torque_vehicle::TorqueVehicle, 8>();
    check::<crate::physics::drive::SpeedDrive, 4>();
    check::<crate::physics::drive::TorqueDrive, 2>();
}

#[test]
fn a_ramp_and_a_parabola_of_sprocket_speed_integrate_exactly_into_the_controller() {
    // Unsaturated, with speedCommand 0: dI/dt = -omega(t), so over a step from I = 0
    // I(h) = -(w0 h + a h^2 / 2 + b h^3 / 6), whatever the integrator's steps.
    type M = DrivetrainTorque;
    let (w0, a, b, h) = (0.02, 0.3, -2.0, 0.05);
    for (order, expected) in [
        (0, -w0 * h),
        (1, -(w0 * h + a * h * h / 2.0)),
        (2, -(w0 * h + a * h * h / 2.0 + b * h * h * h / 6.0)),
    ] {
        let mut fmu = started::<M>(1e-10, &[("speedCommand", 0.0)]);
        assert_eq!(
            fmu.set_real(Some(&[vr::<M>("sprocketSpeedLeft")]), Some(&[w0])),
            Status::Ok
        );
        if order >= 1 {
            assert_eq!(set_rate(&mut fmu, "sprocketSpeedLeft", 1, a), Status::Ok);
        }
        if order >= 2 {
            assert_eq!(set_rate(&mut fmu, "sprocketSpeedLeft", 2, b), Status::Ok);
        }
        assert_eq!(fmu.do_step(0.0, h, true), Status::Ok);
        let i = get(&mut fmu, "controllerIntegralLeft");
        assert!(
            (i - expected).abs() < 1e-9 * expected.abs(),
            "order {order}: {i} vs {expected}"
        );
        // The step ends on the polynomial's value at its end.
        let w_end = w0
            + if order >= 1 { a * h } else { 0.0 }
            + if order >= 2 { b * h * h / 2.0 } else { 0.0 };
        assert!((get(&mut fmu, "sprocketSpeedLeft") - w_end).abs() < 1e-15);
    }
}

#[test]
fn a_set_of_the_value_holds_the_input_again() {
    type M = DrivetrainTorque;
    let run = |rate_then_value: bool| {
        let mut fmu = started::<M>(1e-10, &[("speedCommand", 0.0)]);
        if rate_then_value {
            assert_eq!(set_rate(&mut fmu, "sprocketSpeedLeft", 1, 5.0), Status::Ok);
        }
        assert_eq!(
            fmu.set_real(Some(&[vr::<M>("sprocketSpeedLeft")]), Some(&[0.1])),
            Status::Ok
        );
        assert_eq!(fmu.do_step(0.0, 0.01, true), Status::Ok);
        get(&mut fmu, "controllerIntegralLeft")
    };
    assert_eq!(run(true).to_bits(), run(false).to_bits());
}

/// Output derivatives against a central difference of the outputs over steps of `d`, the
/// inputs moving along their first derivatives since 50 ms before (the fast slip layer has
/// settled: a difference across the start of the ramp would see it).
fn output_derivatives_match_differences<M: FmuModel>(set: &[(&str, f64)], rates: &[(&str, f64)]) {
    let mut fmu = started::<M>(1e-12, set);
    for i in 0..19 {
        assert_eq!(fmu.do_step(i as f64 * 0.05, 0.05, true), Status::Ok);
    }
    for &(name, x) in rates {
        assert_eq!(set_rate(&mut fmu, name, 1, x), Status::Ok);
    }
    let outputs: Vec<_> = M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.access, Access::Real { .. }))
        .collect();
    let vrs: Vec<u32> = outputs.iter().map(|v| v.vr).collect();
    let (t, d) = (1.0, 1e-3);
    let mut y = [vec![0.0; vrs.len()], vec![0.0; vrs.len()]];
    let mut dy = vec![0.0; vrs.len()];
    let ones = vec![1; vrs.len()];
    assert_eq!(fmu.do_step(0.95, t - d - 0.95, true), Status::Ok);
    assert_eq!(fmu.get_real(Some(&vrs), Some(&mut y[0])), Status::Ok);
    assert_eq!(fmu.do_step(t - d, d, true), Status::Ok);
    assert_eq!(
        fmu.get_real_output_derivatives(Some(&vrs), Some(&ones), Some(&mut dy)),
        Status::Ok
    );
    assert_eq!(fmu.do_step(t, d, true), Status::Ok);
    assert_eq!(fmu.get_real(Some(&vrs), Some(&mut y[1])), Status::Ok);
    let mut moving = 0;
    for (i, v) in outputs.iter().enumerate() {
        let fd = (y[1][i] - y[0][i]) / (2.0 * d);
        // An exact rate carries the fast slip mode's eigenvalue times what the integrator
        // leaves along that mode (up to 1e-5 in TrackedVehicleTorque's yawAcceleration, where
        // the difference averages it out): rates are compared to 1e-4 absolutely at least.
        let scale = y[0][i].abs().max(dy[i].abs()).max(1.0);
        assert!(dy[i].is_finite());
        assert!(
            (dy[i] - fd).abs() < 1e-4 * scale,
            "{}: {} vs difference {fd}",
            v.name,
            dy[i]
        );
        moving += (dy[i].abs() > 1e-3 * scale) as u32;
    }
    assert!(moving > 3, "{moving} outputs move");
}

#[test]
fn output_derivatives_are_the_outputs_rates_along_a_step_with_moving_inputs() {
    output_derivatives_match_differences::<TrackedVehicle>(
        &[("omegaLeft", 14.0), ("omegaRight", 9.0)],
        &[("omegaLeft", 2.0), ("omegaRight", -1.0)],
    );
    // With the compliant final drive (damped so that its modes have settled by then), whose
    // sprocket speeds start at the drive's.
    output_derivatives_match_differences::<TrackedVehicle>(
        &[
            ("omegaLeft", 14.0),
            ("omegaRight", 9.0),
            ("shaftStiffness", 2e5),
            ("shaftDamping", 3000.0),
            ("sprocketInertia", 1.0),
            ("sprocketSpeedLeft", 14.0),
            ("sprocketSpeedRight", 9.0),
        ],
        &[("omegaLeft", 2.0), ("omegaRight", -1.0)],
    );
    output_derivatives_match_differences::<TrackedVehicleTorque>(
        &[("driveTorqueLeft", 3000.0), ("driveTorqueRight", 1000.0)],
        &[("driveTorqueLeft", 500.0), ("driveTorqueRight", -200.0)],
    );
    output_derivatives_match_differences::<Drivetrain>(
        &[
            ("speedCommand", 3.0),
            ("loadTorqueLeft", 1000.0),
            ("loadTorqueRight", 800.0),
        ],
        &[("loadTorqueLeft", 300.0), ("steerRatio", 0.2)],
    );
    output_derivatives_match_differences::<DrivetrainTorque>(
        &[
            ("speedCommand", 3.0),
            ("sprocketSpeedLeft", 9.0),
            ("sprocketSpeedRight", 9.5),
        ],
        &[("sprocketSpeedLeft", 1.5), ("speedCommand", 0.3)],
    );
}

#[test]
fn fmu_state_carries_the_input_derivatives() {
    type M = TrackedVehicleTorque;
    let mut fmu = started::<M>(
        1e-6,
        &[("driveTorqueLeft", 3000.0), ("driveTorqueRight", 2000.0)],
    );
    assert_eq!(set_rate(&mut fmu, "driveTorqueLeft", 1, 4000.0), Status::Ok);
    let saved = fmu.get_fmu_state(Ok(None)).unwrap().unwrap();
    let bytes = fmu
        .serialize_fmu_state(
            crate::fmi::core::calling_sequence::Func::SerializeFMUstate,
            Ok(&saved),
        )
        .unwrap();
    let run = |fmu: &mut Instance<M>| {
        for i in 0..5 {
            assert_eq!(fmu.do_step(i as f64 * 0.01, 0.01, false), Status::Ok);
        }
        get(fmu, "u")
    };
    let first = run(&mut fmu);
    assert_eq!(fmu.set_fmu_state(Ok(&saved)), Status::Ok);
    assert_eq!(run(&mut fmu).to_bits(), first.to_bits());
    let restored = fmu
        .deserialize_fmu_state(Some(&bytes), Ok(None))
        .unwrap()
        .unwrap();
    assert_eq!(fmu.set_fmu_state(Ok(&restored)), Status::Ok);
    assert_eq!(run(&mut fmu).to_bits(), first.to_bits());
    // Without the derivative the run differs: the state held it.
    let mut held = started::<M>(
        1e-6,
        &[("driveTorqueLeft", 3000.0), ("driveTorqueRight", 2000.0)],
    );
    assert_ne!(run(&mut held), first);
}

#[test]
fn what_section_4_2_1_does_not_allow_is_refused_with_one_line() {
    type M = TrackedVehicle;
    let (mut fmu, log) = recorded::<M>(false);
    let u = vr::<M>("omegaLeft");
    // Not an input, not a Real, order 0, not finite: fmi2Error naming variable and value.
    for (vr, order, x, parts) in [
        (
            vr::<M>("speed"),
            1,
            1.0,
            &["speed", "not a continuous input"][..],
        ),
        (
            vr::<M>("mass"),
            1,
            1.0,
            &["mass", "not a continuous input"][..],
        ),
        (vr::<M>("liftOff"), 1, 1.0, &["liftOff", "Boolean"][..]),
        (u, 0, 1.0, &["omegaLeft", "order 0", "1.0"][..]),
        (u, -3, 1.0, &["omegaLeft", "order -3"][..]),
        (
            u,
            1,
            f64::NAN,
            &["omegaLeft", "NaN", "not a finite number"][..],
        ),
    ] {
        let (mut fmu, log) = recorded::<M>(false);
        let s = fmu.set_real_input_derivatives(Some(&[vr]), Some(&[order]), Some(&[x]));
        assert_eq!(s, Status::Error);
        one_error(
            &log,
            &[&["fmi2SetRealInputDerivatives"][..], parts].concat(),
        );
    }
    // Order 3: beyond what the FMU follows, a warning, and the rest applied.
    let s = fmu.set_real_input_derivatives(Some(&[u, u]), Some(&[3, 1]), Some(&[7.0, 2.0]));
    assert_eq!(s, Status::Warning);
    let records = take(&log);
    assert_eq!(records.len(), 1);
    assert!(
        records[0]
            .message
            .contains("order 3 of omegaLeft = 7.0 ignored"),
        "{:?}",
        records[0]
    );
    // Output derivatives: orders 1 only; outputs only.
    let mut out = [0.0];
    for (vr, order, parts) in [
        (vr::<M>("speed"), 2, &["order 2 of speed", "1..=1"][..]),
        (vr::<M>("speed"), 0, &["order 0 of speed"][..]),
        (u, 1, &["omegaLeft", "not an output"][..]),
    ] {
        let (mut fmu, log) = started_logged::<M>(1e-6, &[]);
        let s = fmu.get_real_output_derivatives(Some(&[vr]), Some(&[order]), Some(&mut out));
        assert_eq!(s, Status::Error);
        one_error(
            &log,
            &[&["fmi2GetRealOutputDerivatives"][..], parts].concat(),
        );
    }
}

#[test]
fn inputs_moving_along_their_derivatives_lift_a_track_and_the_event_is_logged() {
    // cgHeight 2 m (mu H / C = 2.1), straight at 5.6 m/s; fmi2SetRealInputDerivatives alone
    // (no fmi2SetReal) brings the sprocket speeds to a steer ratio of 1.69 in 0.1 s, and zero
    // derivatives hold them there.
    type M = TrackedVehicle;
    let w = 5.6 / 0.3;
    let (wl, wr) = crate::physics::sprocket_speeds(1.69, 5.6, 0.3);
    let run = |moving: bool| {
        let (mut fmu, log) = recorded::<M>(true);
        let set = [
            ("cgHeight", 2.0),
            ("u", 5.6),
            ("omegaLeft", w),
            ("omegaRight", w),
        ];
        for (name, x) in set {
            assert_eq!(fmu.set_real(Some(&[vr::<M>(name)]), Some(&[x])), Status::Ok);
        }
        assert_eq!(fmu.setup_experiment(Some(1e-6), 0.0, None), Status::Ok);
        assert_eq!(fmu.enter_initialization_mode(), Status::Ok);
        assert_eq!(fmu.exit_initialization_mode(), Status::Ok);
        if moving {
            assert_eq!(
                set_rate(&mut fmu, "omegaLeft", 1, (wl - w) / 0.1),
                Status::Ok
            );
            assert_eq!(
                set_rate(&mut fmu, "omegaRight", 1, (wr - w) / 0.1),
                Status::Ok
            );
        }
        let mut at_end = 0.0;
        for i in 0..300 {
            if i == 10 {
                at_end = get(&mut fmu, "omegaLeft");
                // Zero derivatives: held where the lines arrived.
                let vrs = [vr::<M>("omegaLeft"), vr::<M>("omegaRight")];
                let s = fmu.set_real_input_derivatives(Some(&vrs), Some(&[1, 1]), Some(&[0.0; 2]));
                assert_eq!(s, Status::Ok);
            }
            assert_eq!(fmu.do_step(i as f64 * 0.01, 0.01, true), Status::Ok);
        }
        let lifted = take(&log)
            .iter()
            .any(|r| r.category == "logEvents" && r.message.contains("track lifts off"));
        (lifted, at_end)
    };
    assert_eq!(run(false), (false, w));
    let (lifted, at_end) = run(true);
    assert!((at_end - wl).abs() < 1e-9, "{at_end} vs {wl}");
    assert!(
        lifted,
        "the inner track lifts in the turn the inputs moved into"
    );
}
