//! The FMUs this library contains. Each is an ODE system of [`crate::physics`] inside the one
//! integration shell ([`shell::Shell`]) plus its variable table, made of the builders in
//! [`table`]; adding one is a page and its entry in [`REGISTRY`].
pub mod drivetrain;
pub mod shell;
pub mod table;
pub mod tracked_vehicle;
pub mod tracked_vehicle_torque;
pub mod units;
pub mod vehicle;

use crate::fmi::registry::ModelEntry;

/// Every model the exported functions can instantiate (chosen by GUID) and the packer packs.
pub static REGISTRY: [ModelEntry; 4] = [
    ModelEntry::of::<tracked_vehicle::TrackedVehicle>(),
    ModelEntry::of::<tracked_vehicle_torque::TrackedVehicleTorque>(),
    ModelEntry::of::<drivetrain::Drivetrain>(),
    ModelEntry::of::<drivetrain::DrivetrainTorque>(),
];

#[cfg(test)]
mod tests;
