//! The TrackedVehicle FMU: the physics of [`crate::physics`] behind the generic FMI layer, and
//! its variable table (SPEC section 6): the one place that says what the FMU exposes.

use super::{input, output, vehicle_parameter as parameter};
use crate::fmi::model::{
    Access, Causality, Context, DefaultExperiment, FmuModel, Initial, ModelError, StepFailure,
    Unit, Variability, Variable,
};
use crate::integrator::Rosenbrock;
use crate::physics::vehicle::ATOL_SCALE;
use crate::physics::{idx, Forces, Inputs, Outputs, Params, State, Vehicle, N_STATES};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Work bound of one `fmi2DoStep`: integrator step attempts allowed, from the cost of one.
/// Measured (release, this project's 2-core machine): about 0.9 us per step attempt in the
/// continuous limit, plus about 27 ns per section and track pair (2.7 ms at 100000 sections).
/// The budget is 0.15 s of work, so a step the integrator cannot finish (a 1e300 s step, a
/// stiff transient at 100000 sections) ends in fmi2Discard within a second even on a shared
/// machine several times slower than the one measured.
pub fn max_steps(n_sections: u32) -> u64 {
    const BUDGET_SECONDS: f64 = 0.15;
    let step_seconds = 0.9e-6 + 27e-9 * n_sections as f64;
    (BUDGET_SECONDS / step_seconds).clamp(20.0, 1e7) as u64
}

/// Largest sprocket speed an input accepts [rad/s] (1e5 rad/s is some 1e6 rpm: far beyond any
/// drive, yet every product in the force model stays finite). Larger values are rejected with
/// their name and value rather than turned into infinities or NaN.
pub const MAX_SPROCKET_SPEED: f64 = 1e5;
/// Largest velocity state (u, v [m/s], r [rad/s]) and position state (X, Y [m], psi [rad]) that
/// fmi2SetReal accepts as an initial condition.
pub const MAX_VELOCITY: f64 = 1e7;
pub const MAX_POSE: f64 = 1e15;

fn check_sprocket_speed(x: f64) -> Result<(), ModelError> {
    if x.abs() <= MAX_SPROCKET_SPEED {
        Ok(())
    } else {
        Err(format!("|value| must be at most {MAX_SPROCKET_SPEED:e} rad/s").into())
    }
}

/// An integrator step may cover at most this many communication steps.
pub const STEP_OVER: f64 = 100.0;

/// The model behind the FMU: parameters, inputs, state, and the integrator's memory. The whole
/// value is the FMU state (clone for fmi2GetFMUstate, serde for fmi2SerializeFMUstate).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrackedVehicle {
    pub params: Params,
    pub inputs: Inputs,
    pub state: State,
    integrator: Rosenbrock<N_STATES>,
    /// fmi2SetupExperiment's tolerance, when defined.
    experiment_tolerance: Option<f64>,
    /// relativeTolerance was set explicitly: it then wins over the experiment's tolerance.
    tolerance_set: bool,
    lifted: (bool, bool),
    events: Vec<String>,
}

impl TrackedVehicle {
    fn vehicle(&self) -> Vehicle {
        Vehicle::new(self.params, self.inputs)
    }

    /// The tolerance the integrator uses: an explicitly set `relativeTolerance`, else the
    /// experiment's tolerance (clamped to [1e-12, 1e-2]), else the parameter's default.
    pub fn effective_tolerance(&self) -> f64 {
        match (self.tolerance_set, self.experiment_tolerance) {
            (false, Some(tol)) => tol.clamp(1e-12, 1e-2),
            _ => self.params.relative_tolerance,
        }
    }

    fn atol(rtol: f64) -> SVector<f64, N_STATES> {
        SVector::from(ATOL_SCALE) * rtol
    }

    fn lift_flags(out: &Outputs) -> (bool, bool) {
        Self::track_lift_flags(&out.forces)
    }

    fn track_lift_flags(f: &Forces) -> (bool, bool) {
        (
            f.lift_off && f.left.fz <= 0.0,
            f.lift_off && f.right.fz <= 0.0,
        )
    }

    /// Whether a track can lift off at all with these parameters. Each track's lateral force
    /// coefficient has |phi| < 1 (Coulomb: |Fy| < mu Fz), so with k = H / 2C the loads of eqs.
    /// 14-15, `Fz_r (1 - a) = W (1/2 - mu k phi_l)`, `|a| = mu k |phi_l - phi_r| < 2 mu k`,
    /// stay above `W (1/2 - mu k) / (1 + 2 mu k)` > 0 whenever `mu k < 1/2`, i.e. `mu H < C`
    /// (the CVR(T): 0.81 m < 0.858 m). The margin keeps rounding far from the boundary.
    fn can_lift_off(p: &Params) -> bool {
        p.weight_transfer && p.mu * p.cg_height / p.track_gauge >= 0.5 * (1.0 - 1e-6)
    }

    /// Checks one parameter against model-core's rule for it, alone.
    fn check_param(&self, params: Params, name: &str) -> Result<(), ModelError> {
        match params.validate() {
            Err(e) if e.name == name => Err(format!("must be {}", e.allowed).into()),
            _ => Ok(()),
        }
    }

    fn set_param(
        &mut self,
        name: &str,
        change: impl FnOnce(&mut Params),
    ) -> Result<(), ModelError> {
        let mut p = self.params;
        change(&mut p);
        self.check_param(p, name)?;
        self.params = p;
        self.integrator.invalidate_jacobian();
        // Keeps max_steps a function of nSections at all times, which check_restored relies on.
        self.integrator.set_max_steps(max_steps(p.n_sections));
        Ok(())
    }

    fn set_sprocket_speed(&mut self, left: bool, x: f64) -> Result<(), ModelError> {
        check_sprocket_speed(x)?;
        let omega = if left {
            &mut self.inputs.omega_left
        } else {
            &mut self.inputs.omega_right
        };
        // Hosts set every input before every step; only a new value stales the Jacobian.
        if *omega != x {
            *omega = x;
            self.integrator.invalidate_jacobian();
        }
        Ok(())
    }

    fn set_state(&mut self, i: usize, x: f64) -> Result<(), ModelError> {
        let limit = if i == idx::X || i == idx::Y || i == idx::PSI {
            MAX_POSE
        } else {
            MAX_VELOCITY
        };
        if x.abs() > limit {
            return Err(format!(
                "|value| must be at most {limit:e} (beyond it the forces' products overflow)"
            )
            .into());
        }
        self.state[i] = x;
        self.integrator.reset();
        Ok(())
    }
}

impl FmuModel for TrackedVehicle {
    type Outputs = Outputs;

    const MODEL_IDENTIFIER: &'static str = "TrackedVehicle";
    const DESCRIPTION: &'static str = "Handling of a skid-steered tracked vehicle (Purdy and Wormell 2003): 3-DOF plan motion with Coulomb track-ground friction and lateral weight transfer; sprocket speeds in, motion and track forces out";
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
        let mut integrator = Rosenbrock::new(rtol, Self::atol(rtol));
        integrator.set_max_steps(max_steps(params.n_sections));
        TrackedVehicle {
            params,
            inputs: Inputs::default(),
            state: State::zeros(),
            integrator,
            experiment_tolerance: None,
            tolerance_set: false,
            lifted: (false, false),
            events: Vec::new(),
        }
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>) {
        self.experiment_tolerance = tolerance;
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.params.validate().map_err(|e| e.to_string())?;
        let rtol = self.effective_tolerance();
        self.integrator.set_tolerances(rtol, Self::atol(rtol));
        self.integrator
            .set_max_steps(max_steps(self.params.n_sections));
        self.integrator.reset();
        self.lifted = Self::lift_flags(&self.calculate());
        Ok(())
    }

    fn calculate(&self) -> Outputs {
        self.vehicle().outputs(&self.state)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let vehicle = self.vehicle();
        let mut y = self.state;
        // Steps run over communication points (up to STEP_OVER of them) and y(t + h) is
        // interpolated: with unchanged inputs the cost is what the accuracy needs, not one
        // step per point (issue 7). Any set of an input, state or parameter drops the step in
        // flight (the setters invalidate the integrator's Jacobian).
        self.integrator
            .advance_dense(&vehicle, t, &mut y, t + h, STEP_OVER * h)
            .map_err(|e| StepFailure {
                message: e.to_string(),
            })?;
        self.state = y;
        // Lift-off events need the loads at the new state: the forces alone (not every
        // output), and only when the parameters allow a lift-off at all (0.2 us of a 0.7 us
        // fmi2DoStep otherwise, issue 7).
        let now = if Self::can_lift_off(&self.params) {
            Self::track_lift_flags(&vehicle.forces(y[idx::U], y[idx::V], y[idx::R]))
        } else {
            (false, false)
        };
        for (was, is, side) in [
            (self.lifted.0, now.0, "left"),
            (self.lifted.1, now.1, "right"),
        ] {
            if was != is {
                self.events.push(if is {
                    format!("the {side} track lifts off (its load is 0)")
                } else {
                    format!("the {side} track is on the ground again")
                });
            }
        }
        self.lifted = now;
        Ok(())
    }

    fn take_events(&mut self) -> Vec<String> {
        std::mem::take(&mut self.events)
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        // The setters keep every parameter in its range and reject non-finite values; the
        // integrator never accepts a non-finite state.
        self.params.validate().map_err(|e| e.to_string())?;
        check_sprocket_speed(self.inputs.omega_left)?;
        check_sprocket_speed(self.inputs.omega_right)?;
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
            .check_restored(max_steps(self.params.n_sections))?)
    }
}

// ---------------------------------------------------------------------------------------------
// The variable table

type TV = TrackedVehicle;

/// Knowns that every track force depends on (besides the body velocities and the inputs).
macro_rules! force_deps {
    ($($extra:literal),*) => {
        &["omegaLeft", "omegaRight", "u", "v", "r", "trackGauge", "contactLength", "cgHeight",
          "mu", "sprocketRadius", "gravity", "nSections", "weightTransfer", "slipRegularization"
          $(, $extra)*]
    };
}

const fn state(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
    get: fn(&TV, &Outputs) -> f64,
    set: fn(&mut TV, f64) -> Result<(), ModelError>,
) -> Variable<TV> {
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
            get,
            set: Some(set),
        },
    }
}

static VARIABLES: [Variable<TV>; 48] = [
    // Inputs
    input::<TV>(
        "omegaLeft",
        0,
        "rad/s",
        "Left sprocket angular speed (positive drives forward)",
        |m, _| m.inputs.omega_left,
        |m, x| m.set_sprocket_speed(true, x),
    ),
    input::<TV>(
        "omegaRight",
        1,
        "rad/s",
        "Right sprocket angular speed (positive drives forward)",
        |m, _| m.inputs.omega_right,
        |m, x| m.set_sprocket_speed(false, x),
    ),
    // States: outputs with initial="exact", so the importer sets the initial condition
    state("X", 2, "m", None, "Earth-fixed position of the centre of mass, X axis", |m, _| m.state[idx::X], |m, x| m.set_state(idx::X, x)),
    state("Y", 3, "m", None, "Earth-fixed position of the centre of mass, Y axis (to the right of X)", |m, _| m.state[idx::Y], |m, x| m.set_state(idx::Y, x)),
    state("psi", 4, "rad", Some("deg"), "Heading, from X toward Y (clockwise seen from above)", |m, _| m.state[idx::PSI], |m, x| m.set_state(idx::PSI, x)),
    state("u", 5, "m/s", Some("km/h"), "Forward velocity of the centre of mass (body x axis)", |m, _| m.state[idx::U], |m, x| m.set_state(idx::U, x)),
    state("v", 6, "m/s", None, "Lateral velocity of the centre of mass (body y axis, to the right)", |m, _| m.state[idx::V], |m, x| m.set_state(idx::V, x)),
    state("r", 7, "rad/s", Some("deg/s"), "Yaw rate (positive clockwise seen from above: a right turn)", |m, _| m.state[idx::R], |m, x| m.set_state(idx::R, x)),
    // Motion
    output::<TV>("speed", 8, "m/s", Some("km/h"), "Speed of the centre of mass, sqrt(u^2 + v^2)", &["u", "v"], |_, o| o.speed),
    output::<TV>("sideslip", 9, "rad", Some("deg"), "Sideslip angle atan2(v, u)", &["u", "v"], |_, o| o.sideslip),
    output::<TV>("latac", 10, "m/s2", Some("g"), "Lateral acceleration of the centre of mass, dv/dt + u r", force_deps!(), |_, o| o.latac),
    output::<TV>("longac", 11, "m/s2", Some("g"), "Longitudinal acceleration of the centre of mass, du/dt - v r", force_deps!(), |_, o| o.longac),
    output::<TV>("VX", 12, "m/s", None, "Earth-fixed velocity, X component", &["psi", "u", "v"], |_, o| o.vx),
    output::<TV>("VY", 13, "m/s", None, "Earth-fixed velocity, Y component", &["psi", "u", "v"], |_, o| o.vy),
    output::<TV>("curvature", 14, "1/m", None, "Path curvature r / speed (0 at rest)", &["u", "v", "r"], |_, o| o.curvature),
    output::<TV>("turnRadius", 15, "m", None, "Turn radius speed / r, saturated at +-1e6 m", &["u", "v", "r"], |_, o| o.turn_radius),
    // Left track
    output::<TV>("FxLeft", 16, "N", None, "Left track: longitudinal ground force", force_deps!("mass"), |_, o| o.forces.left.fx),
    output::<TV>("FyLeft", 17, "N", None, "Left track: lateral ground force", force_deps!("mass"), |_, o| o.forces.left.fy),
    output::<TV>("MzLeft", 18, "N.m", None, "Left track: yaw moment about its contact-patch centre", force_deps!("mass"), |_, o| o.forces.left.mz),
    output::<TV>("FzLeft", 19, "N", None, "Left track: normal load (with lateral weight transfer)", force_deps!("mass"), |_, o| o.forces.left.fz),
    output::<TV>("slipLeft", 20, "m/s", None, "Left track: longitudinal sliding velocity u + C r - Rs omegaLeft", &["omegaLeft", "u", "r", "trackGauge", "sprocketRadius"], |_, o| o.forces.left.slip),
    output::<TV>("sprocketTorqueLeft", 21, "N.m", None, "Left track: torque the drivetrain must deliver to the sprocket, Rs FxLeft", force_deps!("mass"), |_, o| o.forces.left.sprocket_torque),
    output::<TV>("sprocketPowerLeft", 22, "W", None, "Left track: power delivered through the sprocket", force_deps!("mass"), |_, o| o.forces.left.sprocket_power),
    output::<TV>("slidingPowerLeft", 23, "W", None, "Left track: power dissipated by sliding", force_deps!("mass"), |_, o| o.forces.left.sliding_power),
    // Right track
    output::<TV>("FxRight", 24, "N", None, "Right track: longitudinal ground force", force_deps!("mass"), |_, o| o.forces.right.fx),
    output::<TV>("FyRight", 25, "N", None, "Right track: lateral ground force", force_deps!("mass"), |_, o| o.forces.right.fy),
    output::<TV>("MzRight", 26, "N.m", None, "Right track: yaw moment about its contact-patch centre", force_deps!("mass"), |_, o| o.forces.right.mz),
    output::<TV>("FzRight", 27, "N", None, "Right track: normal load (with lateral weight transfer)", force_deps!("mass"), |_, o| o.forces.right.fz),
    output::<TV>("slipRight", 28, "m/s", None, "Right track: longitudinal sliding velocity u - C r - Rs omegaRight", &["omegaRight", "u", "r", "trackGauge", "sprocketRadius"], |_, o| o.forces.right.slip),
    output::<TV>("sprocketTorqueRight", 29, "N.m", None, "Right track: torque the drivetrain must deliver to the sprocket, Rs FxRight", force_deps!("mass"), |_, o| o.forces.right.sprocket_torque),
    output::<TV>("sprocketPowerRight", 30, "W", None, "Right track: power delivered through the sprocket", force_deps!("mass"), |_, o| o.forces.right.sprocket_power),
    output::<TV>("slidingPowerRight", 31, "W", None, "Right track: power dissipated by sliding", force_deps!("mass"), |_, o| o.forces.right.sliding_power),
    output::<TV>("slidingPower", 32, "W", None, "Power dissipated by sliding, both tracks", force_deps!("mass"), |_, o| o.sliding_power),
    // Lift-off
    Variable {
        name: "liftOff",
        vr: 33,
        description: "A track has lifted off: its load would be negative and is held at zero",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: force_deps!(),
        access: Access::Boolean { get: |_, o| o.forces.lift_off, set: None },
    },
    Variable {
        name: "liftOffLeft",
        vr: 34,
        description: "The left track has lifted off (carries no load)",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: force_deps!(),
        access: Access::Boolean { get: |_, o| TV::lift_flags(o).0, set: None },
    },
    Variable {
        name: "liftOffRight",
        vr: 35,
        description: "The right track has lifted off (carries no load)",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: force_deps!(),
        access: Access::Boolean { get: |_, o| TV::lift_flags(o).1, set: None },
    },
    // Parameters (defaults: the CVR(T), Table 1)
    parameter::<TV>("mass", 36, 0, "kg", "Vehicle mass m_v", |m, _| m.params.mass, |m, x| m.set_param("mass", |p| p.mass = x)),
    parameter::<TV>("yawInertia", 37, 1, "kg.m2", "Yaw moment of inertia about the centre of mass I_z", |m, _| m.params.yaw_inertia, |m, x| m.set_param("yawInertia", |p| p.yaw_inertia = x)),
    parameter::<TV>("trackGauge", 38, 2, "m", "Distance between the track centre lines 2C", |m, _| m.params.track_gauge, |m, x| m.set_param("trackGauge", |p| p.track_gauge = x)),
    parameter::<TV>("contactLength", 39, 3, "m", "Length of each track in contact with the ground 2L", |m, _| m.params.contact_length, |m, x| m.set_param("contactLength", |p| p.contact_length = x)),
    parameter::<TV>("cgHeight", 40, 4, "m", "Height of the centre of mass above the ground H", |m, _| m.params.cg_height, |m, x| m.set_param("cgHeight", |p| p.cg_height = x)),
    Variable {
        variability: Variability::Tunable,
        ..parameter("mu", 41, 5, "1", "Coulomb friction coefficient between track and ground (tunable between steps)", |m, _| m.params.mu, |m, x| m.set_param("mu", |p| p.mu = x))
    },
    parameter::<TV>("sprocketRadius", 42, 6, "m", "Sprocket pitch radius R_s (not given in the paper: an assumption)", |m, _| m.params.sprocket_radius, |m, x| m.set_param("sprocketRadius", |p| p.sprocket_radius = x)),
    parameter::<TV>("gravity", 43, 7, "m/s2", "Acceleration due to gravity g", |m, _| m.params.gravity, |m, x| m.set_param("gravity", |p| p.gravity = x)),
    Variable {
        name: "nSections",
        vr: 44,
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
            get: |m, _| m.params.n_sections as i32,
            set: Some(|m, x| {
                let n = u32::try_from(x).map_err(|_| "must be 0 (continuous limit) to 100000".to_string())?;
                m.set_param("nSections", |p| p.n_sections = n)
            }),
        },
    },
    Variable {
        name: "weightTransfer",
        vr: 45,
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
            get: |m, _| m.params.weight_transfer,
            set: Some(|m, x| m.set_param("weightTransfer", |p| p.weight_transfer = x)),
        },
    },
    parameter::<TV>("slipRegularization", 46, 9, "m/s", "Regularising sliding velocity eps in |V_s| = sqrt(u_s^2 + v_s^2 + eps^2)", |m, _| m.params.slip_regularization, |m, x| m.set_param("slipRegularization", |p| p.slip_regularization = x)),
    parameter::<TV>("relativeTolerance", 47, 10, "1", "Relative tolerance of the integrator inside each communication step (set explicitly, it overrides fmi2SetupExperiment's tolerance)", |m, _| m.params.relative_tolerance, |m, x| {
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
    fn no_load_reaches_zero_where_can_lift_off_says_it_cannot() {
        // The bound behind skipping the lift-off check in do_step: over random states and
        // sprocket speeds, with mu H just below C and with the defaults, no track lifts.
        let base = Params::default();
        assert!(!TV::can_lift_off(&base));
        let edge = Params {
            cg_height: 0.999 * base.half_gauge() / base.mu,
            ..base
        };
        let lifts = Params {
            cg_height: 3.0,
            ..base
        };
        assert!(!TV::can_lift_off(&edge) && TV::can_lift_off(&lifts));
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = |scale: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            scale * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
        };
        let mut lifted = 0;
        for i in 0..20_000 {
            let n_sections = [0, 1, 10][i % 3];
            let inputs = Inputs {
                omega_left: rnd(40.0),
                omega_right: rnd(40.0),
            };
            let (u, v, r) = (rnd(12.0), rnd(12.0), rnd(8.0));
            for p in [base, edge] {
                let p = Params { n_sections, ..p };
                let f = Vehicle::new(p, inputs).forces(u, v, r);
                assert!(!f.lift_off, "{p:?} {inputs:?} {u} {v} {r}");
                assert!(f.left.fz > 0.0 && f.right.fz > 0.0);
            }
            let p = Params {
                n_sections,
                ..lifts
            };
            lifted += Vehicle::new(p, inputs).forces(u, v, r).lift_off as u32;
        }
        assert!(
            lifted > 100,
            "the high centre of mass lifts a track: {lifted}"
        );
    }

    #[test]
    fn table_is_consistent() {
        let problems = check_table::<TV>();
        assert!(problems.is_empty(), "{problems:#?}");
    }

    #[test]
    fn ranges_are_in_table_order() {
        for (name, i) in [
            ("mass", 0),
            ("yawInertia", 1),
            ("trackGauge", 2),
            ("contactLength", 3),
            ("cgHeight", 4),
            ("mu", 5),
            ("sprocketRadius", 6),
            ("gravity", 7),
            ("nSections", 8),
            ("slipRegularization", 9),
            ("relativeTolerance", 10),
        ] {
            assert_eq!(crate::physics::params::RANGES[i].name, name);
        }
    }

    #[test]
    fn every_spec_variable_is_there() {
        let names: Vec<&str> = VARIABLES.iter().map(|v| v.name).collect();
        for n in [
            "omegaLeft",
            "omegaRight",
            "X",
            "Y",
            "psi",
            "u",
            "v",
            "r",
            "speed",
            "sideslip",
            "latac",
            "longac",
            "VX",
            "VY",
            "curvature",
            "turnRadius",
            "FxLeft",
            "FyLeft",
            "MzLeft",
            "FzLeft",
            "slipLeft",
            "sprocketTorqueLeft",
            "sprocketPowerLeft",
            "FxRight",
            "FyRight",
            "MzRight",
            "FzRight",
            "slipRight",
            "sprocketTorqueRight",
            "sprocketPowerRight",
            "liftOff",
            "slidingPower",
            "mass",
            "yawInertia",
            "trackGauge",
            "contactLength",
            "cgHeight",
            "mu",
            "sprocketRadius",
            "gravity",
            "nSections",
            "weightTransfer",
            "slipRegularization",
            "relativeTolerance",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
    }

    /// `<ModelStructure>` is exact: every declared dependency of a Real output is a real one,
    /// and there is no other, found by perturbing each Known at generic points.
    #[test]
    fn declared_dependencies_are_the_actual_ones() {
        use std::collections::BTreeSet;
        let vars = TV::variables();
        let knowns: Vec<&Variable<TV>> = vars
            .iter()
            .filter(|v| {
                v.causality != Causality::Output || v.effective_initial() == Some(Initial::Exact)
            })
            .collect();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut found: Vec<BTreeSet<&str>> = vec![BTreeSet::new(); vars.len()];
        for n_sections in [0u32, 8] {
            for _ in 0..3 {
                let mut m = TV::instantiate(&Context::default());
                m.params.n_sections = n_sections;
                m.state = State::new(
                    rnd(),
                    rnd(),
                    rnd(),
                    2.0 + 3.0 * rnd(),
                    rnd() - 0.5,
                    rnd() - 0.3,
                );
                m.inputs.omega_left = 10.0 + 10.0 * rnd();
                m.inputs.omega_right = 5.0 + 10.0 * rnd();
                let base = m.calculate();
                for k in &knowns {
                    let mut p = m.clone();
                    match &k.access {
                        Access::Real {
                            get,
                            set: Some(set),
                        } => {
                            let x = get(&p, &base);
                            set(&mut p, x * (1.0 + 1e-4) + 1e-4).unwrap();
                        }
                        Access::Integer {
                            get,
                            set: Some(set),
                        } => {
                            let x = get(&p, &base);
                            set(&mut p, x + 3).unwrap();
                        }
                        Access::Boolean {
                            get,
                            set: Some(set),
                        } => {
                            let x = get(&p, &base);
                            set(&mut p, !x).unwrap();
                        }
                        _ => unreachable!("{} is a Known", k.name),
                    }
                    let pert = p.calculate();
                    for (i, v) in vars.iter().enumerate() {
                        if let Access::Real { get, set: None } = &v.access {
                            let (a, b) = (get(&m, &base), get(&p, &pert));
                            if (a - b).abs() > 1e-9 * a.abs().max(b.abs()) {
                                found[i].insert(k.name);
                            }
                        }
                    }
                }
            }
        }
        for (i, v) in vars.iter().enumerate() {
            if let Access::Real { set: None, .. } = &v.access {
                let declared: BTreeSet<&str> = v.depends_on.iter().copied().collect();
                assert_eq!(declared, found[i], "dependencies of {}", v.name);
            }
        }
    }
}
