//! The FMUs this library contains. Each is an ODE system of [`crate::physics`] inside the one
//! integration shell ([`shell::Shell`]) plus its variable table, made of the builders in
//! [`table`] and the shell's rows; adding one is a page and its entry in [`REGISTRY`].
//!
//! - [`shell`]: the shell (state, integrator, tolerance, events, Co-Simulation and Model
//!   Exchange), and the rows that read and write it;
//! - [`table`]: the row builders, one per kind of variable;
//! - [`tracked_vehicle`]: TrackedVehicle and TrackedVehicleTorque, with what they share (lift-off,
//!   the body and track rows);
//! - [`drivetrain`]: Drivetrain and DrivetrainTorque;
//! - [`units`]: the units every table draws from.
pub mod drivetrain;
pub mod shell;
pub mod table;
pub mod tracked_vehicle;
pub mod units;

pub use drivetrain::{Drivetrain, DrivetrainTorque};
pub use tracked_vehicle::{TrackedVehicle, TrackedVehicleTorque};

// Every model the exported functions can instantiate (chosen by GUID) and the packer packs, with
// its GUID (a hash of its interface: tests/platforms_guid.rs says when it must change).
crate::fmi::registry::fmi_models! {
    pub static REGISTRY, PACKAGING = [
        tracked_vehicle::TrackedVehicle = "{f2ae3c34-2602-568e-418c-b9d04cdc4e0f}",
        tracked_vehicle::TrackedVehicleTorque = "{58ed3dda-b371-88fc-e5e2-06a2ed81cf51}",
        drivetrain::Drivetrain = "{b8827c76-837e-ea88-9c45-4f330e03a4b4}",
        drivetrain::DrivetrainTorque = "{2f99fd6e-c81f-9a19-f9af-2c02890369c4}",
    ];
}

#[cfg(test)]
mod derivative_tests;
#[cfg(test)]
mod interpolation_tests;
#[cfg(test)]
mod tests;
