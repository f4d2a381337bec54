//! The FMUs this library contains. Each is its physics (in [`crate::physics`] or beside it) plus a
//! variable table behind [`crate::fmi::model::FmuModel`]; adding one is adding its entry here.
pub mod drivetrain;
pub mod tracked_vehicle;
pub mod tracked_vehicle_torque;
pub mod units;

use crate::fmi::model::{Access, Causality, FmuModel, Initial, ModelError, Variability, Variable};
use crate::fmi::registry::ModelEntry;
use crate::physics::params::RANGES;

/// Every model the exported functions can instantiate (chosen by GUID) and the packer packs.
pub static REGISTRY: [ModelEntry; 3] = [
    ModelEntry::of::<tracked_vehicle::TrackedVehicle>(),
    ModelEntry::of::<drivetrain::Drivetrain>(),
    ModelEntry::of::<tracked_vehicle_torque::TrackedVehicleTorque>(),
];

/// A continuous input (start 0).
pub(crate) const fn input<M: FmuModel>(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    description: &'static str,
    get: fn(&M, &M::Outputs) -> f64,
    set: fn(&mut M, f64) -> Result<(), ModelError>,
) -> Variable<M> {
    Variable {
        name,
        vr,
        description,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        unit: Some(unit),
        display_unit: None,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Real {
            get,
            set: Some(set),
        },
    }
}

/// A calculated, continuous output.
pub(crate) const fn output<M: FmuModel>(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
    depends_on: &'static [&'static str],
    get: fn(&M, &M::Outputs) -> f64,
) -> Variable<M> {
    Variable {
        name,
        vr,
        description,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        unit: Some(unit),
        display_unit,
        min: None,
        max: None,
        depends_on,
        access: Access::Real { get, set: None },
    }
}

/// A fixed vehicle parameter whose range is model-core's `RANGES[range]`.
pub(crate) const fn vehicle_parameter<M: FmuModel>(
    name: &'static str,
    vr: u32,
    range: usize,
    unit: &'static str,
    description: &'static str,
    get: fn(&M, &M::Outputs) -> f64,
    set: fn(&mut M, f64) -> Result<(), ModelError>,
) -> Variable<M> {
    Variable {
        name,
        vr,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: Some(unit),
        display_unit: None,
        min: Some(RANGES[range].min),
        max: Some(RANGES[range].max),
        depends_on: &[],
        access: Access::Real {
            get,
            set: Some(set),
        },
    }
}
