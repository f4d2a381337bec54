//! What FMI 3.0 asks of an instance beyond the calls it shares with FMI 2.0 (those are named
//! and sequenced by the instance's [`Standard`]): fmi3Boolean (a C `bool`), the types this FMU
//! has no variables of, fmi3DoStep's out-arguments, and variable dependencies.

use super::{Instance, Values};
use crate::fmi::calling_sequence::{Func, Interface, Standard, State};
use crate::fmi::fmi3::structure::{event_indicator_of, is_unknown, knowns, time_vr, Phase};
use crate::fmi::logging::Status;
use crate::fmi::model::FmuModel;

/// The FMI 3.0 calls of an instance that FMI 2.0 does not have.
pub trait Fmi3Calls {
    /// Makes a new instance follow `s` (set once, by the instantiating function).
    fn set_standard(&mut self, s: Standard);
    /// The time reached (fmi3DoStep's `lastSuccessfulTime`).
    fn last_successful_time(&self) -> f64;
    /// fmi3GetFloat64: the table's Float64 variables, and those FMI 3.0 adds after them (time
    /// and the event indicators).
    fn get_float64(&mut self, vr: Option<&[u32]>, out: Option<&mut [f64]>) -> Status;
    /// fmi3GetBoolean.
    fn get_bool(&mut self, vr: Option<&[u32]>, out: Option<&mut [bool]>) -> Status;
    /// fmi3SetBoolean; any non-zero byte is true (a C host may pass any byte).
    fn set_bool(&mut self, vr: Option<&[u32]>, values: Option<&[u8]>) -> Status;
    /// fmi3Get/SetXXX of a type no variable of this FMU has (Float32, Int8, ..., Binary,
    /// Clock): nothing to read or write, so every value reference is an error. `values` says
    /// whether the value array is non-NULL.
    fn no_such_type(
        &mut self,
        f: Func,
        type_name: &str,
        vr: Option<&[u32]>,
        values: bool,
    ) -> Status;
    /// fmi3GetNumberOfVariableDependencies.
    fn number_of_dependencies(&mut self, vr: u32, out: Option<&mut usize>) -> Status;
    /// fmi3GetVariableDependencies: the value references of the knowns `vr` depends on.
    fn dependencies(&mut self, vr: u32, independents: Option<&mut [u32]>) -> Status;
    /// fmi3GetNumberOfContinuousStates (`states`) or fmi3GetNumberOfEventIndicators.
    fn number_of(&mut self, states: bool, out: Option<&mut usize>) -> Status;
    /// fmi3GetAdjointDerivative: `out[j] = sum_i seed[i] d unknowns[i] / d knowns[j]`, from
    /// the exact forward columns of the model's directional derivative.
    fn adjoint_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status;
}

impl<M: FmuModel> Instance<M> {
    /// The dependencies of the current mode: Initialization Mode's before it is left.
    fn phase(&self) -> Phase {
        match self.sim.state {
            State::Instantiated | State::InitializationMode => Phase::Initialization,
            _ => Phase::Simulation(self.interface == Interface::ModelExchange),
        }
    }

    /// The number of knowns `vr` depends on now, or the error status (logged).
    fn count_dependencies(&mut self, f: Func, vr: u32) -> Result<usize, Status> {
        self.enter(f)?;
        self.trace(f, || format!("dependent={vr}"));
        let phase = self.phase();
        match self.variable(vr) {
            Some(v) if is_unknown(v, phase) => Ok(knowns(v, phase).count()),
            Some(v) => {
                let message = format!(
                    "{} (value reference {vr}) is not an unknown in state {} (ModelStructure lists the outputs and, for Model Exchange, the state derivatives; in Initialization Mode those computed there)",
                    v.name,
                    self.sim.state.name_in(self.standard)
                );
                Err(self.error(f, &message))
            }
            None => Err(self.error(f, &format!("unknown value reference {vr}"))),
        }
    }
}

impl<M: FmuModel> Fmi3Calls for Instance<M> {
    fn set_standard(&mut self, s: Standard) {
        self.standard = s;
    }

    fn last_successful_time(&self) -> f64 {
        self.sim.time
    }

    fn get_float64(&mut self, vr: Option<&[u32]>, out: Option<&mut [f64]>) -> Status {
        let n = self.continuous.map_or(0, |c| c.n_event_indicators);
        let indicator = |v: u32| event_indicator_of::<M>(v, n);
        let added = |v: u32| v == time_vr::<M>() || indicator(v).is_some();
        let Some(vrs) = vr.filter(|vrs| vrs.iter().any(|&v| added(v))) else {
            return self.get_real(vr, out);
        };
        let Some(out) = out else {
            return self.get_real(vr, None); // the NULL array's error
        };
        // Time or an event indicator among them: the rest one at a time (a rare call).
        let f = Func::GetReal;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let mut z = vec![0.0; n];
        if let Some(c) = self.continuous {
            (c.event_indicators)(&self.sim.model, self.sim.time, &mut z);
        }
        for (slot, &v) in out.iter_mut().zip(vrs) {
            match indicator(v) {
                Some(i) => *slot = z[i],
                None if v == time_vr::<M>() => *slot = self.sim.time,
                None => match self.get_real(Some(&[v]), Some(std::slice::from_mut(slot))) {
                    Status::Ok => {}
                    failed => return failed,
                },
            }
        }
        Status::Ok
    }

    fn get_bool(&mut self, vr: Option<&[u32]>, out: Option<&mut [bool]>) -> Status {
        self.get_booleans(vr, out, |b| b)
    }

    fn set_bool(&mut self, vr: Option<&[u32]>, values: Option<&[u8]>) -> Status {
        self.set_booleans(vr, values, |x| x != 0)
    }

    fn no_such_type(
        &mut self,
        f: Func,
        type_name: &str,
        vr: Option<&[u32]>,
        values: bool,
    ) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        let (Some(vrs), true) = (vr, values) else {
            return self.error(
                f,
                "valueReferences[] or values[] is NULL with nValueReferences > 0",
            );
        };
        let Some(&first) = vrs.first() else {
            return Status::Ok;
        };
        let message = match self.variable(first) {
            Some(v) => format!(
                "value reference {first} is the {} variable {}, not a {type_name} variable (this FMU has none)",
                v.var_type().name_in(self.standard),
                v.name
            ),
            None => format!("unknown {type_name} value reference {first} (this FMU has no {type_name} variables)"),
        };
        self.error(f, &message)
    }

    fn number_of_dependencies(&mut self, vr: u32, out: Option<&mut usize>) -> Status {
        let f = Func::GetNumberOfVariableDependencies;
        let n = match self.count_dependencies(f, vr) {
            Ok(n) => n,
            Err(s) => return s,
        };
        match out {
            Some(out) => {
                *out = n;
                Status::Ok
            }
            None => self.error(f, "nDependencies is NULL"),
        }
    }

    fn dependencies(&mut self, vr: u32, independents: Option<&mut [u32]>) -> Status {
        let f = Func::GetVariableDependencies;
        let n = match self.count_dependencies(f, vr) {
            Ok(n) => n,
            Err(s) => return s,
        };
        let Some(out) = independents else {
            return self.error(f, "an output array is NULL with nDependencies > 0");
        };
        if out.len() != n {
            let message = format!(
                "nDependencies = {} but {} has {n} (fmi3GetNumberOfVariableDependencies)",
                out.len(),
                self.variable(vr).map_or("?", |v| v.name)
            );
            return self.error(f, &message);
        }
        let phase = self.phase();
        if let Some(v) = self.variable(vr) {
            for (slot, k) in out.iter_mut().zip(knowns(v, phase)) {
                *slot = k.vr;
            }
        }
        Status::Ok
    }

    fn number_of(&mut self, states: bool, out: Option<&mut usize>) -> Status {
        let f = match states {
            true => Func::GetNumberOfContinuousStates,
            false => Func::GetNumberOfEventIndicators,
        };
        if let Err(s) = self.enter(f) {
            return s;
        }
        let (Some(c), Interface::ModelExchange) = (self.continuous, self.interface) else {
            return self.error(
                f,
                "illegal call sequence: a Model Exchange function, and this instance is Co-Simulation",
            );
        };
        let Some(out) = out else {
            return self.error(f, "the output argument is NULL");
        };
        *out = if states {
            c.n_states
        } else {
            c.n_event_indicators
        };
        Status::Ok
    }

    fn adjoint_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status {
        let f = Func::GetAdjointDerivative;
        let why = "providesAdjointDerivatives is false";
        let (c, unknowns, knowns, seed) =
            match self.enter_derivative(f, why, unknowns, knowns, seed, out.is_some()) {
                Ok(args) => args,
                Err(s) => return s,
            };
        let out = out.expect("checked");
        // Column j of the Jacobian is the directional derivative along known j, taken a
        // chunk of unknowns at a time into a stack buffer (no allocation).
        let mut column = [0.0; 64];
        for (slot, &k) in out.iter_mut().zip(knowns) {
            *slot = 0.0;
            for (rows, seed) in unknowns.chunks(column.len()).zip(seed.chunks(column.len())) {
                let part = &mut column[..rows.len()];
                (c.directional_derivative)(&self.sim.model, rows, &[k], &[1.0], part);
                *slot += part.iter().zip(seed).map(|(d, s)| d * s).sum::<f64>();
            }
        }
        if let Some(j) = out.iter().position(|x| !x.is_finite()) {
            let name = self.variable(knowns[j]).map_or("?", |v| v.name);
            let message = format!("the adjoint derivative for {name} is not finite at this state");
            return self.error(f, &message);
        }
        Status::Ok
    }
}
