//! The two vehicle FMUs, TrackedVehicle (sprocket speeds in: [`speed`]) and
//! TrackedVehicleTorque (drive torques in: [`torque`]), and what they share: the ranges their
//! states and inputs accept, the work bound of a step, lift-off ([`lift_off`]) and the rows of
//! their tables ([`rows`]). Each FMU is then only its ODE system and the rows that differ.

use super::shell::{with_params, OdeFmu, WithParams};
use crate::physics::params::Range;
use crate::physics::torque_vehicle::TorqueVehicle;
use crate::physics::{Outputs, Params, Vehicle};
use nalgebra::SVector;

pub mod lift_off;
pub mod rows;
pub mod speed;
pub mod torque;

pub use speed::{rigid_solver, TrackedVehicle};
pub use torque::TrackedVehicleTorque;

/// Largest velocity state (u, v [m/s]) that an FMU accepts as an initial condition: beyond it
/// the forces' products overflow.
pub const VELOCITY: Range = Range::symmetric(1e7);
/// Largest yaw rate accepted as an initial condition [rad/s]: the pose turns at most 0.5 rad
/// per integrator step (`integrator::pose::max_turn`), so a spin costs steps in proportion: 20
/// per 10 ms at 1e3 rad/s (160 turns a second, beyond any vehicle, and more than sprocket
/// speeds of 1e3 rad/s reach), 2e5 at 1e7 rad/s, beyond the work bound of one fmi2DoStep.
pub const YAW_RATE: Range = Range::symmetric(1e3);
/// Largest position [m]: a float resolves 1.2e-7 m at 1e9 m; at 1e15 m it resolves 0.125 m, and
/// a vehicle at 5 m/s does not move in a 10 ms step.
pub const POSITION: Range = Range::symmetric(1e9);
/// Largest heading [rad]: a float resolves 2e-9 rad at 1e7 rad (1.6 million turns); at 1e15 rad
/// it resolves 0.125 rad, and the earth-fixed velocities are off by that angle.
pub const HEADING: Range = Range::symmetric(1e7);
/// Sprocket speeds an input or initial state accepts [rad/s] (1e5 rad/s is some 1e6 rpm: far
/// beyond any drive, yet every product in the force model stays finite).
pub const SPROCKET_SPEED: Range = Range::symmetric(1e5);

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

/// [`OdeFmu::cost_advice`] of a vehicle: its sections, if any.
pub fn sections_advice(p: &Params) -> Option<String> {
    (p.n_sections > 0).then(|| {
        format!(
            "fewer sections (nSections = {}; 0, the continuous limit, is the cheapest)",
            p.n_sections
        )
    })
}

/// A system that is the vehicle at some sprocket speeds.
pub trait VehicleSystem<const N: usize>:
    OdeFmu<N, Outputs = Outputs<N>> + WithParams<Params = Params>
{
    /// The plain vehicle at the sprocket speeds state `y` implies.
    fn vehicle(&self, y: &SVector<f64, N>) -> Vehicle;
}

with_params!(TorqueVehicle => Params);
