//! The one set of builders every FMU's variable table is made of. Value references are the
//! row numbers ([`numbered`]); each builder fixes the causality, variability and initial the
//! standard wants for its kind of variable, and bounds come from the same [`Range`] the setter
//! checks, so what is declared is exactly what is accepted.

use crate::fmi::model::{Access, Causality, FmuModel, Initial, SetResult, Variability, Variable};
use crate::physics::params::Range;

type Get<M> = fn(&M, &<M as FmuModel>::Outputs) -> f64;
type Set<M> = fn(&mut M, f64) -> SetResult;

/// The rows with value references `0..n` in table order.
pub fn numbered<M: FmuModel>(mut rows: Vec<Variable<M>>) -> Vec<Variable<M>> {
    for (i, v) in rows.iter_mut().enumerate() {
        v.vr = i as u32;
    }
    rows
}

fn real<M: FmuModel>(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    access: (Get<M>, Option<Set<M>>),
) -> Variable<M> {
    Variable {
        name,
        vr: 0,
        description,
        causality,
        variability,
        initial,
        unit: Some(unit),
        display_unit: None,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Real {
            get: access.0,
            set: access.1,
        },
    }
}

fn bounded<M: FmuModel>(v: Variable<M>, range: Range) -> Variable<M> {
    Variable {
        min: Some(range.min),
        max: Some(range.max),
        ..v
    }
}

/// A continuous input accepting `range`.
pub fn input<M: FmuModel>(
    name: &'static str,
    unit: &'static str,
    range: Range,
    description: &'static str,
    get: Get<M>,
    set: Set<M>,
) -> Variable<M> {
    let v = real(
        name,
        unit,
        description,
        Causality::Input,
        Variability::Continuous,
        None,
        (get, Some(set)),
    );
    bounded(v, range)
}

/// A continuous state: an output with `initial="exact"`, set before initialization.
pub fn state<M: FmuModel>(
    name: &'static str,
    unit: &'static str,
    display_unit: Option<&'static str>,
    range: Range,
    description: &'static str,
    get: Get<M>,
    set: Set<M>,
) -> Variable<M> {
    let v = real(
        name,
        unit,
        description,
        Causality::Output,
        Variability::Continuous,
        Some(Initial::Exact),
        (get, Some(set)),
    );
    Variable {
        display_unit,
        ..bounded(v, range)
    }
}

/// A calculated continuous output depending on the Knowns `depends_on`.
pub fn output<M: FmuModel>(
    name: &'static str,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
    depends_on: &'static [&'static str],
    get: Get<M>,
) -> Variable<M> {
    let v = real(
        name,
        unit,
        description,
        Causality::Output,
        Variability::Continuous,
        Some(Initial::Calculated),
        (get, None),
    );
    Variable {
        display_unit,
        depends_on,
        ..v
    }
}

/// A calculated Boolean output that changes only at events.
pub fn flag<M: FmuModel>(
    name: &'static str,
    description: &'static str,
    depends_on: &'static [&'static str],
    get: fn(&M, &M::Outputs) -> bool,
) -> Variable<M> {
    Variable {
        name,
        vr: 0,
        description,
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on,
        access: Access::Boolean { get, set: None },
    }
}

/// A fixed Real parameter accepting `range`.
pub fn parameter<M: FmuModel>(
    name: &'static str,
    unit: &'static str,
    range: Range,
    description: &'static str,
    get: Get<M>,
    set: Set<M>,
) -> Variable<M> {
    let v = real(
        name,
        unit,
        description,
        Causality::Parameter,
        Variability::Fixed,
        Some(Initial::Exact),
        (get, Some(set)),
    );
    bounded(v, range)
}

/// A parameter that may also change between communication steps.
pub fn tunable<M: FmuModel>(v: Variable<M>) -> Variable<M> {
    Variable {
        variability: Variability::Tunable,
        ..v
    }
}

/// A fixed Integer parameter accepting `range`.
pub fn integer_parameter<M: FmuModel>(
    name: &'static str,
    range: Range,
    description: &'static str,
    get: fn(&M, &M::Outputs) -> i32,
    set: fn(&mut M, i32) -> SetResult,
) -> Variable<M> {
    Variable {
        name,
        vr: 0,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        display_unit: None,
        min: Some(range.min),
        max: Some(range.max),
        depends_on: &[],
        access: Access::Integer {
            get,
            set: Some(set),
        },
    }
}

/// A fixed Boolean parameter.
pub fn boolean_parameter<M: FmuModel>(
    name: &'static str,
    description: &'static str,
    get: fn(&M, &M::Outputs) -> bool,
    set: fn(&mut M, bool) -> SetResult,
) -> Variable<M> {
    Variable {
        name,
        vr: 0,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Boolean {
            get,
            set: Some(set),
        },
    }
}

/// A Real parameter of the system at `$($field).+`, checked against `$range`. Expands to a
/// row of the table of `Fmu` (the type alias at the call site).
#[macro_export]
macro_rules! parameter {
    ($name:literal, $unit:literal, $range:expr, $desc:literal, $($field:ident).+) => {
        $crate::fmus::table::parameter::<Fmu>(
            $name,
            $unit,
            $range,
            $desc,
            |m, _| m.system.$($field).+,
            |m, x| m.set_param($range, x, |s, x| s.$($field).+ = x),
        )
    };
}

/// A continuous input of the system at `$($field).+`, checked against `$range`.
#[macro_export]
macro_rules! input {
    ($name:literal, $unit:literal, $range:expr, $desc:literal, $($field:tt)+) => {
        $crate::fmus::table::input::<Fmu>(
            $name,
            $unit,
            $range,
            $desc,
            |m, _| m.system.$($field)+,
            |m, x| m.set_input($range, x, |s| s.$($field)+, |s, x| s.$($field)+ = x),
        )
    };
}

/// State `$i` of the state vector, accepting `$range` as an initial value.
#[macro_export]
macro_rules! state {
    ($name:literal, $unit:literal, $display:expr, $range:expr, $desc:literal, $i:expr) => {
        $crate::fmus::table::state::<Fmu>(
            $name,
            $unit,
            $display,
            $range,
            $desc,
            |m, _| m.state[$i],
            |m, x| m.set_state($range, $i, x),
        )
    };
}
