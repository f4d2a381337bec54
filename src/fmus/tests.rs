//! Tests every FMU of the registry passes alike.
use super::drivetrain::{Drivetrain, DrivetrainTorque};
use super::tracked_vehicle::TrackedVehicle;
use super::tracked_vehicle::TrackedVehicleTorque;
use crate::fmi::model::{Access, Causality, Context, FmuModel, Variable};
use crate::fmi::table_check::check_table;
use crate::physics::derivative_tests::xorshift;
use std::collections::BTreeSet;

fn table_is_consistent<M: FmuModel>() {
    let problems = check_table::<M>();
    assert!(
        problems.is_empty(),
        "{}: {problems:#?}",
        M::MODEL_IDENTIFIER
    );
}

#[test]
fn every_table_is_consistent() {
    table_is_consistent::<TrackedVehicle>();
    table_is_consistent::<TrackedVehicleTorque>();
    table_is_consistent::<Drivetrain>();
    table_is_consistent::<DrivetrainTorque>();
}

/// Perturbs Known `k` of `m` a little (Real: relative and absolute, Integer: +3, Boolean: not).
fn perturb<M: FmuModel>(m: &mut M, k: &Variable<M>) {
    let base = m.calculate();
    let ok = match &k.access {
        Access::Real {
            get,
            set: Some(set),
        } => {
            let x = get(m, &base);
            let y = (x * (1.0 + 1e-4) + 1e-4).min(k.max.unwrap_or(f64::MAX));
            set(m, if y == x { x * (1.0 - 1e-4) - 1e-4 } else { y })
        }
        Access::Integer {
            get,
            set: Some(set),
        } => {
            // Within the range (trackModel is 0 or 1).
            let x = get(m, &base);
            let y = (x + 3).min(k.max.map_or(i32::MAX, |m| m as i32));
            set(m, if y == x { x - 1 } else { y })
        }
        Access::Boolean {
            get,
            set: Some(set),
        } => {
            let x = get(m, &base);
            set(m, !x)
        }
        _ => unreachable!("{} is a Known", k.name),
    };
    ok.unwrap_or_else(|e| panic!("{}: {e}", k.name));
}

/// `<ModelStructure>` is exact: every declared dependency of a Real output is a real one, and
/// there is no other, found by perturbing each Known at generic points (inputs and states set
/// to random values of each order in `scales`: the union over points where a limit is active
/// and points where none is), with the parameters at their defaults and, for each of `setups`,
/// with those parameters set (an option's dependencies exist only where it is on).
fn declared_dependencies_are_the_actual_ones<M: FmuModel>(
    scales: &[f64],
    setups: &[&[(&str, f64)]],
) {
    let vars = M::variables();
    let knowns: Vec<&Variable<M>> = vars.iter().filter(|v| v.access.has_setter()).collect();
    let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
    let mut found: Vec<BTreeSet<&str>> = vec![BTreeSet::new(); vars.len()];
    let defaults: &[(&str, f64)] = &[];
    for (&scale, setup) in scales.iter().cycle().take(4 * scales.len()).flat_map(|s| {
        std::iter::once(defaults)
            .chain(setups.iter().copied())
            .map(move |o| (s, o))
    }) {
        let mut m = M::instantiate(&Context::default());
        for &(name, x) in setup {
            let v = vars.iter().find(|v| v.name == name).expect(name);
            match &v.access {
                Access::Real { set: Some(set), .. } => set(&mut m, x).unwrap(),
                Access::Boolean { set: Some(set), .. } => set(&mut m, x != 0.0).unwrap(),
                Access::Integer { set: Some(set), .. } => set(&mut m, x as i32).unwrap(),
                _ => unreachable!("{name} is a parameter"),
            }
        }
        for v in vars {
            let generic = v.causality == Causality::Input
                || v.causality == Causality::Output
                || v.state.is_some();
            if let (true, Access::Real { set: Some(set), .. }) = (generic, &v.access) {
                set(&mut m, scale * (0.3 + 2.0 * rnd())).unwrap();
            }
        }
        let base = m.calculate();
        for k in &knowns {
            let mut p = m.clone();
            perturb(&mut p, k);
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
    let mut wrong = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        if let Access::Real { set: None, .. } = &v.access {
            let declared: BTreeSet<&str> = v.depends_on.iter().copied().collect();
            if declared != found[i] {
                let extra: Vec<_> = declared.difference(&found[i]).collect();
                let missing: Vec<_> = found[i].difference(&declared).collect();
                wrong.push(format!(
                    "{}: declared but not found {extra:?}, found but not declared {missing:?}",
                    v.name
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}: {wrong:#?}", M::MODEL_IDENTIFIER);
}

#[test]
fn every_declared_dependency_is_the_actual_one() {
    // Every option beyond the paper (docs/model.md section 10) on.
    let options: &[(&str, f64)] = &[
        ("slopeAngle", 0.1),
        ("slopeHeading", 0.4),
        ("rollingResistance", 0.03),
        ("cgOffset", 0.1),
        ("longitudinalWeightTransfer", 1.0),
        ("muRightFactor", 0.8),
    ];
    // And the shear-displacement law, with every option and alone.
    let shear = &[options, &[("trackModel", 1.0), ("shearModulus", 0.03)]].concat();
    let alone: &[(&str, f64)] = &[("trackModel", 1.0)];
    let setups = [options, shear, alone];
    // TrackedVehicle's compliant final drive, alone and with every option.
    let drive: &[(&str, f64)] = &[
        ("shaftStiffness", 2e5),
        ("shaftDamping", 800.0),
        ("sprocketInertia", 1.0),
    ];
    let drive_options = &[options, drive].concat();
    let drive_shear = &[shear, drive].concat();
    let speed_setups = [options, shear, alone, drive, drive_options, drive_shear];
    declared_dependencies_are_the_actual_ones::<TrackedVehicle>(&[1.0], &speed_setups);
    declared_dependencies_are_the_actual_ones::<TrackedVehicleTorque>(&[1.0], &setups);
    declared_dependencies_are_the_actual_ones::<Drivetrain>(&[1e-3, 1.0, 10.0], &[]);
    declared_dependencies_are_the_actual_ones::<DrivetrainTorque>(&[1e-3, 1.0, 10.0], &[]);
}

/// fmi2GetXXX computes the outputs only for a variable without a setter
/// (src/fmi/core/instance/values.rs): every settable row must read its stored value alone.
fn settable_rows_ignore_the_outputs<M: FmuModel>() {
    let mut m = M::instantiate(&Context::default());
    // Move every settable Real off its start value (inside its bounds), so outputs are not
    // trivially zero.
    for v in M::variables() {
        if let Access::Real { set: Some(set), .. } = v.access {
            let (lo, hi) = (v.min.unwrap_or(-1e3), v.max.unwrap_or(1e3));
            let _ = set(&mut m, lo + 0.37 * (hi.min(lo + 1e3) - lo));
        }
    }
    let (stale, fresh) = (M::Outputs::default(), m.calculate());
    for v in M::variables().iter().filter(|v| v.access.has_setter()) {
        let same = match &v.access {
            Access::Real { get, .. } => get(&m, &stale).to_bits() == get(&m, &fresh).to_bits(),
            Access::Integer { get, .. } => get(&m, &stale) == get(&m, &fresh),
            Access::Boolean { get, .. } => get(&m, &stale) == get(&m, &fresh),
            Access::String { get, .. } => get(&m, &stale) == get(&m, &fresh),
        };
        assert!(
            same,
            "{}: settable {} reads the outputs",
            M::MODEL_IDENTIFIER,
            v.name
        );
    }
}

#[test]
fn every_settable_row_reads_its_stored_value() {
    settable_rows_ignore_the_outputs::<TrackedVehicle>();
    settable_rows_ignore_the_outputs::<TrackedVehicleTorque>();
    settable_rows_ignore_the_outputs::<Drivetrain>();
    settable_rows_ignore_the_outputs::<DrivetrainTorque>();
}

/// The instance's value-reference tables (src/fmi/core/slots.rs) say of each value reference
/// what the variable table says: a get of a Real reads its getter and needs the outputs
/// exactly when it has no setter; nothing else is a Real; each variable's settable states are
/// those the standard's rule allows.
fn slots_follow_the_table<M: FmuModel>() {
    use crate::fmi::core::calling_sequence::State;
    use crate::fmi::core::slots::{refusal, Slot, Tables};
    let tables = Tables::<M>::default();
    let m = M::instantiate(&Context::default());
    let outputs = m.calculate();
    let vars = M::variables();
    for (vr, (slot, real)) in tables.slots.iter().zip(&tables.reals).enumerate() {
        let row = vars.iter().find(|v| v.vr as usize == vr);
        match (row, slot, real) {
            (Some(v), Slot::Variable(var), real) => {
                assert_eq!(vars[var.row as usize].vr, v.vr, "{}", v.name);
                assert_eq!(var.calculated, !v.access.has_setter(), "{}", v.name);
                for s in State::ALL {
                    let allowed = refusal(v, s).is_none();
                    assert_eq!(var.settable.contains(s), allowed, "{} in {s:?}", v.name);
                }
                match (&v.access, real) {
                    (Access::Real { get, .. }, Some(r)) => {
                        assert_eq!(r.calculated, !v.access.has_setter(), "{}", v.name);
                        let (a, b) = (get(&m, &outputs), (r.get)(&m, &outputs));
                        assert_eq!(a.to_bits(), b.to_bits(), "{}", v.name);
                    }
                    (Access::Real { .. }, None) => panic!("{}: no Real getter", v.name),
                    (_, Some(_)) => panic!("{}: not a Real, read as one", v.name),
                    (_, None) => {}
                }
            }
            (None, _, Some(_)) => panic!(
                "{}: value reference {vr} read as a Real",
                M::MODEL_IDENTIFIER
            ),
            (None, Slot::Variable(_), _) => {
                panic!("{}: value reference {vr} has no row", M::MODEL_IDENTIFIER)
            }
            (Some(v), _, _) => panic!("{}: no variable slot", v.name),
            (None, _, None) => {}
        }
    }
    let highest = vars.iter().map(|v| v.vr as usize).max().unwrap_or(0);
    assert!(tables.slots.len() > highest && tables.reals.len() == tables.slots.len());
}

#[test]
fn the_value_reference_tables_follow_every_table() {
    slots_follow_the_table::<TrackedVehicle>();
    slots_follow_the_table::<TrackedVehicleTorque>();
    slots_follow_the_table::<Drivetrain>();
    slots_follow_the_table::<DrivetrainTorque>();
}

/// A get reads a state where the model stores it ([`FmuModel::state_values`], through
/// [`Tables::state_of`](crate::fmi::core::slots::Tables)) instead of calling its row's getter:
/// the two agree bit for bit on every state, each moved to a value of its own, and nothing
/// else is read that way.
fn states_read_directly_are_the_getters<M: FmuModel>() {
    use crate::fmi::core::slots::{Tables, NOT_A_STATE};
    let tables = Tables::<M>::default();
    let mut m = M::instantiate(&Context::default());
    for (k, v) in M::variables().iter().enumerate() {
        if let (Some(_), Access::Real { set: Some(set), .. }) = (v.state, v.access) {
            let (lo, hi) = (v.min.unwrap_or(-1e3), v.max.unwrap_or(1e3));
            // A value of its own within the range, whatever the row's place in the table.
            let x = lo + (0.1 + 0.8 * (k % 17) as f64 / 17.0) * (hi.min(lo + 1e3) - lo);
            assert!(set(&mut m, x).is_ok(), "{}", v.name);
        }
    }
    let outputs = m.calculate();
    let n = M::continuous().map_or(0, |c| c.n_states);
    assert_eq!(m.state_values().len(), n, "{}", M::MODEL_IDENTIFIER);
    for (vr, &i) in tables.state_of.iter().enumerate() {
        let row = M::variables().iter().find(|v| v.vr as usize == vr);
        match (row, i) {
            (Some(v), NOT_A_STATE) => assert_eq!(v.state, None, "{}", v.name),
            (Some(v), i) => {
                assert_eq!(v.state, Some(i as usize), "{}", v.name);
                let Access::Real { get, .. } = v.access else {
                    panic!("{}: not a Real", v.name)
                };
                let direct = m.state_values()[i as usize];
                assert_eq!(direct.to_bits(), get(&m, &outputs).to_bits(), "{}", v.name);
            }
            (None, i) => assert_eq!(i, NOT_A_STATE, "value reference {vr}"),
        }
    }
}

#[test]
fn states_are_read_where_the_model_stores_them() {
    states_read_directly_are_the_getters::<TrackedVehicle>();
    states_read_directly_are_the_getters::<TrackedVehicleTorque>();
    states_read_directly_are_the_getters::<Drivetrain>();
    states_read_directly_are_the_getters::<DrivetrainTorque>();
}

#[test]
fn the_integrators_tolerance_reaches_the_shear_law() {
    // The experiment's tolerance (clamped), or relativeTolerance when set explicitly, is what
    // the shear law's quadrature is computed to, in both FMUs of the vehicle.
    fn check<M: FmuModel>(law: impl Fn(&M) -> f64) {
        let at = |experiment: Option<f64>, explicit: Option<f64>| {
            let mut m = M::instantiate(&Context::default());
            m.setup_experiment(experiment);
            if let Some(x) = explicit {
                let set = M::variables()
                    .iter()
                    .find(|v| v.name == "relativeTolerance");
                match &set.unwrap().access {
                    Access::Real { set: Some(set), .. } => set(&mut m, x).unwrap(),
                    _ => unreachable!(),
                }
            }
            m.exit_initialization().unwrap();
            law(&m)
        };
        assert_eq!(at(None, None), 1e-6);
        assert_eq!(at(Some(1e-9), None), 1e-9);
        assert_eq!(at(Some(1.0), None), 1e-2);
        assert_eq!(at(Some(1e-9), Some(1e-4)), 1e-4);
    }
    check::<TrackedVehicle>(|m| m.system.vehicle.params.shear_tolerance);
    check::<TrackedVehicleTorque>(|m| m.system.params.shear_tolerance);
}
