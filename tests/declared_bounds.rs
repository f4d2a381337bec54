//! What modelDescription.xml declares is what the FMU does: FMI 2.0 bounds are inclusive
//! (FMI 2.0.4, section 2.2.7: `min <= value <= max`), so for every parameter of every FMU its
//! declared min and max are accepted in Initialization Mode (and fmi2ExitInitializationMode
//! succeeds with them), and the value just beyond (the next float outward, or one more integer)
//! is refused with fmi2Error and one log line naming the function, the variable and the value.
mod common;

use common::*;
use tracked_vehicle::ffi::*;

/// A value for a parameter, and how the FMU prints it.
#[derive(Clone, Copy, Debug)]
enum Value {
    Real(f64),
    Integer(i32),
}

impl Value {
    fn text(self) -> String {
        match self {
            Value::Real(x) => format!("{x:?}"),
            Value::Integer(n) => n.to_string(),
        }
    }
}

/// A new instance of `m` in Initialization Mode.
fn in_initialization_mode(m: &'static Model) -> Host {
    let h = Host::of(m);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2SetupExperiment(h.c, 1, 1e-6, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(h.c), OK);
    }
    h
}

fn set(h: &Host, v: &Var, x: Value) -> fmi_sys::fmi2::fmi2Status {
    match x {
        Value::Real(x) => h.set(&v.name, x),
        Value::Integer(n) => h.set_integer(&v.name, n),
    }
}

/// The declared bounds of each parameter, and the values just beyond them.
fn bounds(v: &Var) -> Vec<(Value, Value)> {
    let mut out = Vec::new();
    match v.ty {
        Type::Real => {
            if let Some(min) = v.min {
                out.push((Value::Real(min), Value::Real(min.next_down())));
            }
            if let Some(max) = v.max {
                out.push((Value::Real(max), Value::Real(max.next_up())));
            }
        }
        Type::Integer => {
            let int = |x: f64| {
                assert!(
                    x.fract() == 0.0 && x.abs() <= i32::MAX as f64,
                    "{}: {x}",
                    v.name
                );
                x as i32
            };
            if let Some(min) = v.min.map(int).filter(|&n| n > i32::MIN) {
                out.push((Value::Integer(min), Value::Integer(min - 1)));
            }
            if let Some(max) = v.max.map(int).filter(|&n| n < i32::MAX) {
                out.push((Value::Integer(max), Value::Integer(max + 1)));
            }
        }
        _ => assert!(v.min.is_none() && v.max.is_none(), "{}: bounds", v.name),
    }
    out
}

/// The parameters that a bound of `name` is consistent only with (TrackedVehicle's compliant
/// final drive: a stiff shaft needs a sprocket inertia, damping and inertia need a shaft).
fn companions(id: &str, name: &str, bound: Value) -> &'static [(&'static str, f64)] {
    let nonzero = matches!(bound, Value::Real(x) if x != 0.0);
    match (id, name, nonzero) {
        ("TrackedVehicle", "shaftStiffness", true) => &[("sprocketInertia", 1.0)],
        ("TrackedVehicle", "shaftDamping", true) => {
            &[("shaftStiffness", 1e5), ("sprocketInertia", 1.0)]
        }
        ("TrackedVehicle", "sprocketInertia", true) => &[("shaftStiffness", 1e5)],
        _ => &[],
    }
}

#[test]
fn every_parameter_accepts_its_declared_min_and_max_and_refuses_the_value_beyond() {
    let mut wrong = Vec::new();
    let mut checked = 0;
    for m in models() {
        for v in m.parameters() {
            for (bound, beyond) in bounds(v) {
                checked += 1;
                let what = format!("{}.{} = {}", m.id, v.name, bound.text());
                let h = in_initialization_mode(m);
                for &(name, x) in companions(m.id, &v.name, bound) {
                    let c = m.parameters().find(|p| p.name == name).expect(name);
                    assert_eq!(set(&h, c, Value::Real(x)), OK, "{what}: {name}");
                }
                let s = set(&h, v, bound);
                // SAFETY: a live instance.
                let exit = unsafe { fmi2ExitInitializationMode(h.c) };
                if s != OK || exit != OK {
                    wrong.push(format!(
                        "{what} (declared) refused: set {s}, exit {exit}: {:?}",
                        h.take().iter().map(|r| &r.message).collect::<Vec<_>>()
                    ));
                }

                let what = format!("{}.{} = {}", m.id, v.name, beyond.text());
                let h = in_initialization_mode(m);
                let s = set(&h, v, beyond);
                let records = h.take();
                let function = match beyond {
                    Value::Real(_) => "fmi2SetReal",
                    Value::Integer(_) => "fmi2SetInteger",
                };
                let named = |r: &&tracked_vehicle::fmi::core::logging::Record| {
                    [function, v.name.as_str(), &beyond.text()]
                        .iter()
                        .all(|p| r.message.contains(p))
                };
                if s != ERROR || records.len() != 1 || !records.iter().any(|r| named(&r)) {
                    wrong.push(format!(
                        "{what} (beyond the declared range): status {s}, log {:?}",
                        records.iter().map(|r| &r.message).collect::<Vec<_>>()
                    ));
                }
            }
        }
    }
    assert!(checked > 0);
    assert!(
        wrong.is_empty(),
        "{} of {checked}:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}
