//! The TrackedVehicleTorque FMU: the vehicle of [`crate::physics`] in torque causality.
//!
//! Inputs are the drive torques at the two sprockets; the model integrates the sprocket (and
//! track, and drive-shaft) inertia of each side itself, `J domega/dt = T_drive - Rs Fx`, so it
//! has 8 states `[X, Y, psi, u, v, r, omegaLeft, omegaRight]` and outputs the sprocket speeds.
//! The stiff part of the coupled problem (the Coulomb regularisation, whose load torque changes
//! by `Rs^2 mu Fz / eps` per rad/s of sprocket speed) then lies wholly inside this FMU, where the
//! implicit integrator handles it; what crosses the FMU boundary is a torque, to which the
//! sprocket speed answers only through the inertia `J` (docs/cosim.md).
//!
//! The forces are exactly those of [`crate::physics::Vehicle`] (the TrackedVehicle FMU) with the
//! sprocket speeds taken from the state.

use super::{input, output, vehicle_parameter as parameter};
use crate::fmi::model::{
    Access, Causality, Context, DefaultExperiment, FmuModel, Initial, ModelError, StepFailure,
    Unit, Variability, Variable,
};
use crate::fmus::tracked_vehicle::max_steps;
use crate::integrator::Rosenbrock;
use crate::physics::torque_vehicle::{
    TorqueState, TorqueVehicle, DEFAULT_SPROCKET_INERTIA, N_TORQUE_STATES, OMEGA_L, OMEGA_R,
};
use crate::physics::vehicle::ATOL_SCALE;
use crate::physics::{idx, Outputs, Params};
use serde::{Deserialize, Serialize};

/// Absolute-tolerance scales: the vehicle's, and 1e-2 rad/s for the sprocket speeds.
fn atol(rtol: f64) -> TorqueState {
    let mut a = TorqueState::zeros();
    for (i, s) in ATOL_SCALE.iter().enumerate() {
        a[i] = s * rtol;
    }
    a[OMEGA_L] = 1e-2 * rtol;
    a[OMEGA_R] = 1e-2 * rtol;
    a
}

/// The model behind the FMU.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrackedVehicleTorque {
    pub system: TorqueVehicle,
    pub state: TorqueState,
    integrator: Rosenbrock<N_TORQUE_STATES>,
    experiment_tolerance: Option<f64>,
    tolerance_set: bool,
}

impl TrackedVehicleTorque {
    pub fn effective_tolerance(&self) -> f64 {
        match (self.tolerance_set, self.experiment_tolerance) {
            (false, Some(tol)) => tol.clamp(1e-12, 1e-2),
            _ => self.system.params.relative_tolerance,
        }
    }

    fn set_param(
        &mut self,
        name: &str,
        change: impl FnOnce(&mut Params),
    ) -> Result<(), ModelError> {
        let mut p = self.system.params;
        change(&mut p);
        match p.validate() {
            Err(e) if e.name == name => return Err(format!("must be {}", e.allowed).into()),
            _ => {}
        }
        self.system.params = p;
        self.integrator.invalidate_jacobian();
        self.integrator.set_max_steps(max_steps(p.n_sections));
        Ok(())
    }

    fn set_state(&mut self, i: usize, x: f64) -> Result<(), ModelError> {
        self.state[i] = x;
        self.integrator.reset();
        Ok(())
    }

    fn set_torque(&mut self, left: bool, x: f64) -> Result<(), ModelError> {
        if !x.is_finite() {
            return Err("must be finite".into());
        }
        let t = if left {
            &mut self.system.drive_torque.0
        } else {
            &mut self.system.drive_torque.1
        };
        // Hosts set every input before every step; only a new value stales the Jacobian.
        if *t != x {
            *t = x;
            self.integrator.invalidate_jacobian();
        }
        Ok(())
    }
}

impl FmuModel for TrackedVehicleTorque {
    type Outputs = Outputs;

    const MODEL_IDENTIFIER: &'static str = "TrackedVehicleTorque";
    const DESCRIPTION: &'static str = "Skid-steered tracked vehicle (Purdy and Wormell 2003) in torque causality: drive torques in, sprocket speeds out; integrates the sprocket and track inertias itself";
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        tolerance: 1e-6,
        step_size: 0.01,
    };

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn units() -> &'static [Unit] {
        &super::units::SI
    }

    fn instantiate(_ctx: &Context) -> Self {
        let params = Params::default();
        let rtol = params.relative_tolerance;
        let mut integrator = Rosenbrock::new(rtol, atol(rtol));
        integrator.set_max_steps(max_steps(params.n_sections));
        TrackedVehicleTorque {
            system: TorqueVehicle {
                params,
                sprocket_inertia: DEFAULT_SPROCKET_INERTIA,
                drive_torque: (0.0, 0.0),
            },
            state: TorqueState::zeros(),
            integrator,
            experiment_tolerance: None,
            tolerance_set: false,
        }
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>) {
        self.experiment_tolerance = tolerance;
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.system.params.validate().map_err(|e| e.to_string())?;
        let rtol = self.effective_tolerance();
        self.integrator.set_tolerances(rtol, atol(rtol));
        self.integrator
            .set_max_steps(max_steps(self.system.params.n_sections));
        self.integrator.reset();
        Ok(())
    }

    fn calculate(&self) -> Outputs {
        self.system
            .vehicle(&self.state)
            .outputs(&TorqueVehicle::body(&self.state))
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        let s = &self.system;
        s.params.validate().map_err(|e| e.to_string())?;
        if !(s.drive_torque.0.is_finite() && s.drive_torque.1.is_finite()) {
            return Err("a drive torque is not finite".into());
        }
        if !(1e-6..=1e6).contains(&s.sprocket_inertia) {
            return Err("sprocketInertia is out of range".into());
        }
        if !self.state.iter().all(|x| x.is_finite()) {
            return Err("a state is not finite".into());
        }
        if self
            .experiment_tolerance
            .is_some_and(|t| !(t.is_finite() && t > 0.0))
        {
            return Err("the experiment tolerance is not finite and > 0".into());
        }
        Ok(self
            .integrator
            .check_restored(max_steps(s.params.n_sections))?)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let mut y = self.state;
        self.integrator
            .advance(&self.system, t, &mut y, t + h)
            .map_err(|e| StepFailure {
                message: e.to_string(),
            })?;
        self.state = y;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The variable table

type Tvt = TrackedVehicleTorque;

/// Knowns every force depends on: the body velocities, the sprocket speeds and the parameters.
macro_rules! force_deps {
    () => {
        &[
            "omegaLeft",
            "omegaRight",
            "u",
            "v",
            "r",
            "mass",
            "trackGauge",
            "contactLength",
            "cgHeight",
            "mu",
            "sprocketRadius",
            "gravity",
            "nSections",
            "weightTransfer",
            "slipRegularization",
        ]
    };
}

const fn state(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
) -> Variable<Tvt> {
    // Accessors are filled in by `state_var!` (a const fn cannot capture the index).
    Variable {
        name,
        vr,
        description,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Exact),
        unit: Some(unit),
        display_unit,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Real {
            get: |_, _| 0.0,
            set: None,
        },
    }
}

macro_rules! state_var {
    ($name:literal, $vr:literal, $unit:literal, $disp:expr, $desc:literal, $i:expr) => {
        Variable {
            access: Access::Real {
                get: |m, _| m.state[$i],
                set: Some(|m, x| m.set_state($i, x)),
            },
            ..state($name, $vr, $unit, $disp, $desc)
        }
    };
}

static VARIABLES: [Variable<Tvt>; 43] = [
    // Inputs
    input::<Tvt>(
        "driveTorqueLeft",
        0,
        "N.m",
        "Torque the left drive applies to the left sprocket (positive drives forward)",
        |m, _| m.system.drive_torque.0,
        |m, x| m.set_torque(true, x),
    ),
    input::<Tvt>(
        "driveTorqueRight",
        1,
        "N.m",
        "Torque the right drive applies to the right sprocket (positive drives forward)",
        |m, _| m.system.drive_torque.1,
        |m, x| m.set_torque(false, x),
    ),
    // States
    state_var!("X", 2, "m", None, "Earth-fixed position of the centre of mass, X axis", idx::X),
    state_var!("Y", 3, "m", None, "Earth-fixed position of the centre of mass, Y axis (to the right of X)", idx::Y),
    state_var!("psi", 4, "rad", Some("deg"), "Heading, from X toward Y (clockwise seen from above)", idx::PSI),
    state_var!("u", 5, "m/s", Some("km/h"), "Forward velocity of the centre of mass (body x axis)", idx::U),
    state_var!("v", 6, "m/s", None, "Lateral velocity of the centre of mass (body y axis, to the right)", idx::V),
    state_var!("r", 7, "rad/s", Some("deg/s"), "Yaw rate (positive clockwise seen from above: a right turn)", idx::R),
    state_var!("omegaLeft", 8, "rad/s", Some("rpm"), "Left sprocket angular speed (a state: J domega/dt = driveTorque - sprocketTorque)", OMEGA_L),
    state_var!("omegaRight", 9, "rad/s", Some("rpm"), "Right sprocket angular speed (a state: J domega/dt = driveTorque - sprocketTorque)", OMEGA_R),
    // Motion
    output::<Tvt>("speed", 10, "m/s", Some("km/h"), "Speed of the centre of mass, sqrt(u^2 + v^2)", &["u", "v"], |_, o| o.speed),
    output::<Tvt>("sideslip", 11, "rad", Some("deg"), "Sideslip angle atan2(v, u)", &["u", "v"], |_, o| o.sideslip),
    output::<Tvt>("latac", 12, "m/s2", Some("g"), "Lateral acceleration of the centre of mass, dv/dt + u r", force_deps!(), |_, o| o.latac),
    output::<Tvt>("longac", 13, "m/s2", Some("g"), "Longitudinal acceleration of the centre of mass, du/dt - v r", force_deps!(), |_, o| o.longac),
    output::<Tvt>("curvature", 14, "1/m", None, "Path curvature r / speed (0 at rest)", &["u", "v", "r"], |_, o| o.curvature),
    output::<Tvt>("turnRadius", 15, "m", None, "Turn radius speed / r, saturated at +-1e6 m", &["u", "v", "r"], |_, o| o.turn_radius),
    // Tracks
    output::<Tvt>("FxLeft", 16, "N", None, "Left track: longitudinal ground force", force_deps!(), |_, o| o.forces.left.fx),
    output::<Tvt>("FyLeft", 17, "N", None, "Left track: lateral ground force", force_deps!(), |_, o| o.forces.left.fy),
    output::<Tvt>("FzLeft", 18, "N", None, "Left track: normal load (with lateral weight transfer)", force_deps!(), |_, o| o.forces.left.fz),
    output::<Tvt>("slipLeft", 19, "m/s", None, "Left track: longitudinal sliding velocity u + C r - Rs omegaLeft", &["omegaLeft", "u", "r", "trackGauge", "sprocketRadius"], |_, o| o.forces.left.slip),
    output::<Tvt>("sprocketTorqueLeft", 20, "N.m", None, "Left track: load torque of the ground on the sprocket, Rs FxLeft", force_deps!(), |_, o| o.forces.left.sprocket_torque),
    output::<Tvt>("sprocketPowerLeft", 21, "W", None, "Left track: power delivered to the ground through the sprocket, Rs FxLeft omegaLeft", force_deps!(), |_, o| o.forces.left.sprocket_power),
    output::<Tvt>("FxRight", 22, "N", None, "Right track: longitudinal ground force", force_deps!(), |_, o| o.forces.right.fx),
    output::<Tvt>("FyRight", 23, "N", None, "Right track: lateral ground force", force_deps!(), |_, o| o.forces.right.fy),
    output::<Tvt>("FzRight", 24, "N", None, "Right track: normal load (with lateral weight transfer)", force_deps!(), |_, o| o.forces.right.fz),
    output::<Tvt>("slipRight", 25, "m/s", None, "Right track: longitudinal sliding velocity u - C r - Rs omegaRight", &["omegaRight", "u", "r", "trackGauge", "sprocketRadius"], |_, o| o.forces.right.slip),
    output::<Tvt>("sprocketTorqueRight", 26, "N.m", None, "Right track: load torque of the ground on the sprocket, Rs FxRight", force_deps!(), |_, o| o.forces.right.sprocket_torque),
    output::<Tvt>("sprocketPowerRight", 27, "W", None, "Right track: power delivered to the ground through the sprocket, Rs FxRight omegaRight", force_deps!(), |_, o| o.forces.right.sprocket_power),
    output::<Tvt>("slidingPower", 28, "W", None, "Power dissipated by sliding, both tracks", force_deps!(), |_, o| o.sliding_power),
    output::<Tvt>("kineticEnergy", 29, "J", None, "Kinetic energy of hull (translation, yaw) and both drives (J omega^2 / 2 each)", &["u", "v", "r", "omegaLeft", "omegaRight", "mass", "yawInertia", "sprocketInertia"], |m, _| m.system.kinetic_energy(&m.state)),
    // Parameters (vehicle: the CVR(T), Table 1, as in TrackedVehicle)
    parameter::<Tvt>("mass", 30, 0, "kg", "Vehicle mass m_v", |m, _| m.system.params.mass, |m, x| m.set_param("mass", |p| p.mass = x)),
    parameter::<Tvt>("yawInertia", 31, 1, "kg.m2", "Yaw moment of inertia about the centre of mass I_z", |m, _| m.system.params.yaw_inertia, |m, x| m.set_param("yawInertia", |p| p.yaw_inertia = x)),
    parameter::<Tvt>("trackGauge", 32, 2, "m", "Distance between the track centre lines 2C", |m, _| m.system.params.track_gauge, |m, x| m.set_param("trackGauge", |p| p.track_gauge = x)),
    parameter::<Tvt>("contactLength", 33, 3, "m", "Length of each track in contact with the ground 2L", |m, _| m.system.params.contact_length, |m, x| m.set_param("contactLength", |p| p.contact_length = x)),
    parameter::<Tvt>("cgHeight", 34, 4, "m", "Height of the centre of mass above the ground H", |m, _| m.system.params.cg_height, |m, x| m.set_param("cgHeight", |p| p.cg_height = x)),
    parameter::<Tvt>("mu", 35, 5, "1", "Coulomb friction coefficient between track and ground", |m, _| m.system.params.mu, |m, x| m.set_param("mu", |p| p.mu = x)),
    parameter::<Tvt>("sprocketRadius", 36, 6, "m", "Sprocket pitch radius R_s (an assumption)", |m, _| m.system.params.sprocket_radius, |m, x| m.set_param("sprocketRadius", |p| p.sprocket_radius = x)),
    parameter::<Tvt>("slipRegularization", 37, 9, "m/s", "Regularising sliding velocity eps in |V_s| = sqrt(u_s^2 + v_s^2 + eps^2)", |m, _| m.system.params.slip_regularization, |m, x| m.set_param("slipRegularization", |p| p.slip_regularization = x)),
    Variable {
        name: "sprocketInertia",
        vr: 38,
        description: "Inertia of each side (track, sprocket, final drive, motor rotor) referred to the sprocket J",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: Some("kg.m2"),
        display_unit: None,
        min: Some(1e-6),
        max: Some(1e6),
        depends_on: &[],
        access: Access::Real {
            get: |m, _| m.system.sprocket_inertia,
            set: Some(|m, x| {
                if !(1e-6..=1e6).contains(&x) {
                    return Err("must be in [1e-6, 1e6] kg.m2".into());
                }
                m.system.sprocket_inertia = x;
                m.integrator.invalidate_jacobian();
                Ok(())
            }),
        },
    },
    parameter::<Tvt>("gravity", 39, 7, "m/s2", "Acceleration due to gravity g", |m, _| m.system.params.gravity, |m, x| m.set_param("gravity", |p| p.gravity = x)),
    Variable {
        name: "nSections",
        vr: 40,
        description: "Sections per track (0 = the continuous limit)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        display_unit: None,
        min: Some(0.0),
        max: Some(crate::physics::params::MAX_SECTIONS as f64),
        depends_on: &[],
        access: Access::Integer {
            get: |m, _| m.system.params.n_sections as i32,
            set: Some(|m, x| {
                let n = u32::try_from(x).map_err(|_| "must be 0 (continuous limit) to 100000".to_string())?;
                m.set_param("nSections", |p| p.n_sections = n)
            }),
        },
    },
    Variable {
        name: "weightTransfer",
        vr: 41,
        description: "Lateral weight transfer (eqs. 14-15) on or off",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Boolean {
            get: |m, _| m.system.params.weight_transfer,
            set: Some(|m, x| m.set_param("weightTransfer", |p| p.weight_transfer = x)),
        },
    },
    parameter::<Tvt>("relativeTolerance", 42, 10, "1", "Relative tolerance of the integrator inside each communication step (set explicitly, it overrides fmi2SetupExperiment's tolerance)", |m, _| m.system.params.relative_tolerance, |m, x| {
        m.set_param("relativeTolerance", |p| p.relative_tolerance = x)?;
        m.tolerance_set = true;
        Ok(())
    }),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::xml::check_table;

    #[test]
    fn table_is_consistent() {
        let problems = check_table::<Tvt>();
        assert!(problems.is_empty(), "{problems:#?}");
    }
}
