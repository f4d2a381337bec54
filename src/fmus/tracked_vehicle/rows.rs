//! The rows both vehicle FMUs' tables share: the body states and their derivatives, every
//! motion and track output, lift-off, the vehicle parameters and the options' rows.

use super::super::shell::{derivative, param_field, relative_tolerance, state, Shell};
use super::super::table::{boolean_parameter, flag, integer_parameter, output, tunable};
use super::lift_off::lift_flags;
use super::{VehicleSystem, HEADING, POSITION, VELOCITY, YAW_RATE};
use crate::fmi::model::Variable;
use crate::physics::idx;
use crate::physics::params::ranges;

/// Knowns that every track force depends on (besides mass, for the forces themselves).
macro_rules! force_deps {
    ($($extra:literal),*) => {
        &["omegaLeft", "omegaRight", "u", "v", "r", "trackGauge", "contactLength", "cgHeight",
          "mu", "sprocketRadius", "gravity", "nSections", "weightTransfer", "slipRegularization",
          "rollingResistance", "cgOffset", "longitudinalWeightTransfer", "muRightFactor",
          "slopeAngle", "trackModel", "shearModulus" $(, $extra)*]
    };
}
pub(super) use force_deps;

/// What the centre of pressure depends on: the forces per unit load (not the weight's size).
macro_rules! pressure_centre_deps {
    ($($extra:literal),*) => {
        &["omegaLeft", "omegaRight", "u", "v", "r", "trackGauge", "contactLength", "cgHeight",
          "mu", "sprocketRadius", "nSections", "weightTransfer", "slipRegularization",
          "rollingResistance", "cgOffset", "longitudinalWeightTransfer", "muRightFactor",
          "trackModel", "shearModulus" $(, $extra)*]
    };
}
pub(super) use pressure_centre_deps;

/// `X, Y, psi, u, v, r`: the first six states of every vehicle FMU.
pub fn body_states<S: VehicleSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    vec![
        state!(Shell<S, N>; "X", "m", None, POSITION, "Earth-fixed position of the centre of mass, X axis (within 1e9 m, where a float still resolves 1.2e-7 m)", idx::X),
        state!(Shell<S, N>; "Y", "m", None, POSITION, "Earth-fixed position of the centre of mass, Y axis (to the right of X; within 1e9 m, where a float still resolves 1.2e-7 m)", idx::Y),
        state!(Shell<S, N>; "psi", "rad", Some("deg"), HEADING, "Heading, from X toward Y (clockwise seen from above; within 1e7 rad, where a float still resolves 2e-9 rad)", idx::PSI),
        state!(Shell<S, N>; "u", "m/s", Some("km/h"), VELOCITY, "Forward velocity of the centre of mass (body x axis)", idx::U),
        state!(Shell<S, N>; "v", "m/s", None, VELOCITY, "Lateral velocity of the centre of mass (body y axis, to the right)", idx::V),
        state!(Shell<S, N>; "r", "rad/s", Some("deg/s"), YAW_RATE, "Yaw rate (positive clockwise seen from above: a right turn; from within 1000 rad/s: the heading turns at most 0.5 rad per integrator step, so a spin costs steps in proportion, 20 per 10 ms at 1000 rad/s)", idx::R),
    ]
}

/// `der(X) ... der(r)`: the derivatives of [`body_states`] (eqs. 11-13 and 21).
pub fn body_derivatives<S: VehicleSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    vec![
        derivative!(Shell<S, N>; "X", "m/s", idx::X, &["psi", "u", "v"]),
        derivative!(Shell<S, N>; "Y", "m/s", idx::Y, &["psi", "u", "v"]),
        derivative!(Shell<S, N>; "psi", "rad/s", idx::PSI, &["r"]),
        // The forces are proportional to the weight: their accelerations do not see the mass.
        // Gravity on a slope acts along the heading relative to the uphill direction.
        derivative!(Shell<S, N>; "u", "m/s2", idx::U, force_deps!("psi", "slopeHeading")),
        derivative!(Shell<S, N>; "v", "m/s2", idx::V, force_deps!("psi", "slopeHeading")),
        derivative!(Shell<S, N>; "r", "rad/s2", idx::R, force_deps!("mass", "yawInertia")),
    ]
}

/// Every output computed from the vehicle's [`Outputs`](crate::physics::Outputs): motion, both
/// tracks, lift-off (its flags held between Model Exchange events: [`Shell::discrete`]).
pub fn vehicle_outputs<S: VehicleSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    macro_rules! track {
        ($side:literal, $f:ident, $u_t:literal, $deps_slip:expr) => {
            vec![
                output::<Shell<S, N>>(
                    concat!("Fx", $side),
                    "N",
                    None,
                    concat!($side, " track: longitudinal ground force"),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.fx,
                ),
                output::<Shell<S, N>>(
                    concat!("Fy", $side),
                    "N",
                    None,
                    concat!($side, " track: lateral ground force"),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.fy,
                ),
                output::<Shell<S, N>>(
                    concat!("Mz", $side),
                    "N.m",
                    None,
                    concat!(
                        $side,
                        " track: yaw moment of its ground forces about the point abreast of the centre of mass (the contact-patch centre when cgOffset = 0)"
                    ),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.mz,
                ),
                output::<Shell<S, N>>(
                    concat!("Fz", $side),
                    "N",
                    None,
                    concat!($side, " track: normal load (with lateral weight transfer)"),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.fz,
                ),
                output::<Shell<S, N>>(
                    concat!("slip", $side),
                    "m/s",
                    None,
                    concat!(
                        $side,
                        " track: longitudinal sliding velocity ",
                        $u_t,
                        " - Rs omega",
                        $side
                    ),
                    $deps_slip,
                    |_, o| o.forces.$f.slip,
                ),
                output::<Shell<S, N>>(
                    concat!("sprocketTorque", $side),
                    "N.m",
                    None,
                    concat!(
                        $side,
                        " track: load torque of the ground on the sprocket, Rs Fx",
                        $side,
                        " (what the drivetrain must deliver)"
                    ),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.sprocket_torque,
                ),
                output::<Shell<S, N>>(
                    concat!("sprocketPower", $side),
                    "W",
                    None,
                    concat!(
                        $side,
                        " track: power delivered through the sprocket, Rs Fx",
                        $side,
                        " omega",
                        $side
                    ),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.sprocket_power,
                ),
                output::<Shell<S, N>>(
                    concat!("slidingPower", $side),
                    "W",
                    None,
                    concat!($side, " track: power dissipated by sliding"),
                    force_deps!("mass"),
                    |_, o| o.forces.$f.sliding_power,
                ),
            ]
        };
    }
    let mut rows = vec![
        output::<Shell<S, N>>(
            "speed",
            "m/s",
            Some("km/h"),
            "Speed of the centre of mass, sqrt(u^2 + v^2)",
            &["u", "v"],
            |_, o| o.speed,
        ),
        output::<Shell<S, N>>(
            "sideslip",
            "rad",
            Some("deg"),
            "Sideslip angle atan2(v, u); 0 at rest",
            &["u", "v"],
            |_, o| o.sideslip,
        ),
        output::<Shell<S, N>>(
            "latac",
            "m/s2",
            Some("g"),
            "Lateral acceleration of the centre of mass, dv/dt + u r (displayUnit g: standard gravity, 9.80665 m/s2, not the gravity parameter)",
            force_deps!("psi", "slopeHeading"),
            |_, o| o.latac,
        ),
        output::<Shell<S, N>>(
            "longac",
            "m/s2",
            Some("g"),
            "Longitudinal acceleration of the centre of mass, du/dt - v r (displayUnit g: standard gravity, 9.80665 m/s2, not the gravity parameter)",
            force_deps!("psi", "slopeHeading"),
            |_, o| o.longac,
        ),
        output::<Shell<S, N>>(
            "VX",
            "m/s",
            None,
            "Earth-fixed velocity, X component",
            &["psi", "u", "v"],
            |_, o| o.vx,
        ),
        output::<Shell<S, N>>(
            "VY",
            "m/s",
            None,
            "Earth-fixed velocity, Y component",
            &["psi", "u", "v"],
            |_, o| o.vy,
        ),
        output::<Shell<S, N>>(
            "curvature",
            "1/m",
            None,
            "Path curvature r / speed, saturated at +-1e6 1/m (a pivot turn: speed 0, r not 0); 0 at rest",
            &["u", "v", "r"],
            |_, o| o.curvature,
        ),
        output::<Shell<S, N>>(
            "turnRadius",
            "m",
            None,
            "Turn radius speed / r, saturated at +-1e6 m (straight running; 1e6 at rest)",
            &["u", "v", "r"],
            |_, o| o.turn_radius,
        ),
    ];
    rows.extend(track!(
        "Left",
        left,
        "u + C r",
        &["omegaLeft", "u", "r", "trackGauge", "sprocketRadius"]
    ));
    rows.extend(track!(
        "Right",
        right,
        "u - C r",
        &["omegaRight", "u", "r", "trackGauge", "sprocketRadius"]
    ));
    rows.extend([
        output::<Shell<S, N>>(
            "slidingPower",
            "W",
            None,
            "Power dissipated by sliding, both tracks",
            force_deps!("mass"),
            |_, o| o.sliding_power,
        ),
        flag::<Shell<S, N>>(
            "liftOff",
            "A track has lifted off: its load would be negative and is held at zero",
            force_deps!(),
            |s, o| s.discrete(0b11, o.forces.lift_off),
        ),
        flag::<Shell<S, N>>(
            "liftOffLeft",
            "The left track has lifted off (carries no load)",
            force_deps!(),
            |s, o| s.discrete(1, lift_flags(&o.forces).0),
        ),
        flag::<Shell<S, N>>(
            "liftOffRight",
            "The right track has lifted off (carries no load)",
            force_deps!(),
            |s, o| s.discrete(0b10, lift_flags(&o.forces).1),
        ),
    ]);
    rows
}

/// The vehicle parameters (defaults: the CVR(T), Table 1); `mu` is tunable between steps.
pub fn vehicle_parameters<S: VehicleSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    type Fmu<S, const N: usize> = Shell<S, N>;
    macro_rules! param {
        ($name:literal, $unit:literal, $range:expr, $desc:literal, $field:ident) => {
            param_field!(Fmu<S, N>; $name, $unit, $range, $desc, $field)
        };
    }
    use ranges::*;
    vec![
        param!("mass", "kg", MASS, "Vehicle mass m_v", mass),
        param!(
            "yawInertia",
            "kg.m2",
            YAW_INERTIA,
            "Yaw moment of inertia about the centre of mass I_z",
            yaw_inertia
        ),
        param!(
            "trackGauge",
            "m",
            TRACK_GAUGE,
            "Distance between the track centre lines 2C",
            track_gauge
        ),
        param!(
            "contactLength",
            "m",
            CONTACT_LENGTH,
            "Length of each track in contact with the ground 2L",
            contact_length
        ),
        param!(
            "cgHeight",
            "m",
            CG_HEIGHT,
            "Height of the centre of mass above the ground H",
            cg_height
        ),
        tunable(param!(
            "mu",
            "1",
            MU,
            "Coulomb friction coefficient between track and ground (tunable between steps)",
            mu
        )),
        param!(
            "sprocketRadius",
            "m",
            SPROCKET_RADIUS,
            "Sprocket pitch radius R_s (not given in the paper: an assumption)",
            sprocket_radius
        ),
        param!(
            "gravity",
            "m/s2",
            GRAVITY,
            "Acceleration due to gravity g (the displayUnit g of latac and longac is standard gravity, 9.80665 m/s2, whatever this is)",
            gravity
        ),
        integer_parameter::<Fmu<S, N>>(
            "nSections",
            N_SECTIONS,
            "Sections per track (0 = the continuous limit; at most 1000, within 2e-6 of that limit: the difference falls as 1/N^2, while each section costs time in every evaluation and a tight tolerance's step outgrows the work bound of one fmi2DoStep)",
            |m, _| m.system.params().n_sections as i32,
            |m, x| {
                N_SECTIONS.check(x as f64)?;
                m.set_with(|s| s.params_mut().n_sections = x as u32)
            },
        ),
        boolean_parameter::<Fmu<S, N>>(
            "weightTransfer",
            "Lateral weight transfer (eqs. 14-15) on or off",
            |m, _| m.system.params().weight_transfer,
            |m, x| m.set_with(|s| s.params_mut().weight_transfer = x),
        ),
        param!(
            "slipRegularization",
            "m/s",
            SLIP_REGULARIZATION,
            "Regularising sliding velocity eps in |V_s| = sqrt(u_s^2 + v_s^2 + eps^2)",
            slip_regularization
        ),
        relative_tolerance::<S, N>(),
    ]
}

/// The rows of the options beyond the paper (docs/model.md section 10): their outputs and
/// parameters, at the end of each vehicle table (the paper's rows keep their value references).
pub fn option_rows<S: VehicleSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    type Fmu<S, const N: usize> = Shell<S, N>;
    macro_rules! param {
        ($name:literal, $unit:literal, $range:expr, $desc:literal, $field:ident) => {
            param_field!(Fmu<S, N>; $name, $unit, $range, $desc, $field)
        };
    }
    use ranges::*;
    vec![
        output::<Fmu<S, N>>(
            "rollingPower",
            "W",
            None,
            "Power dissipated by running resistance, both tracks",
            force_deps!("mass"),
            |_, o| o.forces.left.rolling_power + o.forces.right.rolling_power,
        ),
        output::<Fmu<S, N>>(
            "rollingPowerLeft",
            "W",
            None,
            "Left track: power dissipated by running resistance, f_r Fz u_t^2 / sqrt(u_t^2 + eps^2)",
            force_deps!("mass"),
            |_, o| o.forces.left.rolling_power,
        ),
        output::<Fmu<S, N>>(
            "rollingPowerRight",
            "W",
            None,
            "Right track: power dissipated by running resistance, f_r Fz u_t^2 / sqrt(u_t^2 + eps^2)",
            force_deps!("mass"),
            |_, o| o.forces.right.rolling_power,
        ),
        output::<Fmu<S, N>>(
            "yawAcceleration",
            "rad/s2",
            Some("deg/s2"),
            "Yaw acceleration dr/dt",
            force_deps!("mass", "yawInertia"),
            |_, o| o.derivatives[idx::R],
        ),
        output::<Fmu<S, N>>(
            "pressureCentreLeft",
            "m",
            None,
            "Left track: centre of pressure of its normal load, along x from the patch centre (0 when lifted off)",
            pressure_centre_deps!(),
            |_, o| o.forces.left.pressure_centre,
        ),
        output::<Fmu<S, N>>(
            "pressureCentreRight",
            "m",
            None,
            "Right track: centre of pressure of its normal load, along x from the patch centre (0 when lifted off)",
            pressure_centre_deps!(),
            |_, o| o.forces.right.pressure_centre,
        ),
        tunable(param!(
            "slopeAngle",
            "rad",
            SLOPE_ANGLE,
            "Inclination theta of the ground plane (tunable between steps)",
            slope_angle
        )),
        tunable(param!(
            "slopeHeading",
            "rad",
            SLOPE_HEADING,
            "Heading chi of the uphill direction, from X toward Y like psi (tunable between steps)",
            slope_heading
        )),
        tunable(param!(
            "rollingResistance",
            "1",
            ROLLING_RESISTANCE,
            "Running resistance f_r per unit normal load of each track (tunable between steps)",
            rolling_resistance
        )),
        param!(
            "cgOffset",
            "m",
            CG_OFFSET,
            "Centre of mass ahead of the plan centre of the contact patches a (beyond the patch, the centre of pressure is held at its end)",
            cg_offset
        ),
        boolean_parameter::<Fmu<S, N>>(
            "longitudinalWeightTransfer",
            "Pitch balance shifts the load along the tracks (linear load, triangular where a track end lifts)",
            |m, _| m.system.params().longitudinal_weight_transfer,
            |m, x| m.set_with(|s| s.params_mut().longitudinal_weight_transfer = x),
        ),
        tunable(param!(
            "muRightFactor",
            "1",
            MU_RIGHT_FACTOR,
            "The right track's friction is mu * muRightFactor (split mu; tunable between steps)",
            mu_right_factor
        )),
        integer_parameter::<Fmu<S, N>>(
            "trackModel",
            TRACK_MODEL,
            "Track model: 0 Coulomb friction (the paper), 1 shear displacement (Wong and Chiang 2001)",
            |m, _| m.system.params().track_model as i32,
            |m, x| {
                TRACK_MODEL.check(x as f64)?;
                m.set_with(|s| s.params_mut().track_model = x as u32)
            },
        ),
        tunable(param!(
            "shearModulus",
            "m",
            SHEAR_MODULUS,
            "Shear modulus K of the shear-displacement law, force mu dFz (1 - exp(-j/K)) (trackModel 1; tunable between steps)",
            shear_modulus
        )),
    ]
}
