//! Get and set by value reference, through the model's slot table ([`Slot`]): each value
//! reference resolved with a bounds check and a load, each check the standard requires of it
//! (its type; for a set, the state, FMI 2.0.4 section 4.2.4, and the value) a compare and a
//! branch, every refusal worded out of line from the variable table. Outputs are lazy:
//! computed when a calculated variable is read after a step or a set, once.

use super::{fmt_real, Instance};
use crate::fmi::core::calling_sequence::{Func, State, Word};
use crate::fmi::core::logging::Status;
use crate::fmi::core::slots::{refusal, RealRead, Slot, Var};
use crate::fmi::model::{Access, FmuModel, ModelError, SetResult, VarType, Variable};
use std::ffi::{c_char, CStr, CString};

/// Getting and setting variables by value reference. A Boolean is a C `int` (`get_boolean`,
/// `set_boolean`) or a C `bool` (`get_bool`, `set_bool`), as the standard's type is.
pub trait Values {
    /// The Real variables, and where the standard declares them, the independent variable and
    /// the event indicators.
    fn get_real(&mut self, vr: Option<&[u32]>, out: Option<&mut [f64]>) -> Status;
    fn get_integer(&mut self, vr: Option<&[u32]>, out: Option<&mut [i32]>) -> Status;
    fn get_boolean(&mut self, vr: Option<&[u32]>, out: Option<&mut [i32]>) -> Status;
    fn get_bool(&mut self, vr: Option<&[u32]>, out: Option<&mut [bool]>) -> Status;
    /// Writes pointers to strings owned by the instance, valid until the next call.
    fn get_string(&mut self, vr: Option<&[u32]>, out: Option<&mut [*const c_char]>) -> Status;
    fn set_real(&mut self, vr: Option<&[u32]>, values: Option<&[f64]>) -> Status;
    fn set_integer(&mut self, vr: Option<&[u32]>, values: Option<&[i32]>) -> Status;
    /// Any non-zero `int` is true.
    fn set_boolean(&mut self, vr: Option<&[u32]>, values: Option<&[i32]>) -> Status;
    /// Read as bytes (a C host may pass any byte as a bool); any non-zero byte is true.
    fn set_bool(&mut self, vr: Option<&[u32]>, values: Option<&[u8]>) -> Status;
    fn set_string(&mut self, vr: Option<&[u32]>, values: Option<&[Option<&CStr>]>) -> Status;
    /// A get or set of a type no variable of this FMU has (`type_name`: Float32, Int8, ...,
    /// Binary, Clock): nothing to read or write, so every value reference is an error. `values`
    /// says whether the value array is non-NULL.
    fn no_such_type(
        &mut self,
        f: Func,
        type_name: &str,
        vr: Option<&[u32]>,
        values: bool,
    ) -> Status;
}

impl<M: FmuModel> Instance<M> {
    /// The slot of `vr` if it is a variable of type `ty`: a bounds check and a compare.
    #[inline(always)]
    fn var_of(&self, vr: u32, ty: VarType) -> Option<Var<M>> {
        match self.slots.get(vr as usize) {
            Some(Slot::Variable(v)) if v.access.var_type() == ty => Some(*v),
            _ => None,
        }
    }

    /// The variable of value reference `vr` if it is of type `ty`, else the logged error (the
    /// derivative calls' check; the get and set loops use [`Self::var_of`]).
    pub(super) fn resolve_one(
        &mut self,
        f: Func,
        vr: u32,
        ty: VarType,
    ) -> Result<&'static Variable<M>, Status> {
        match self.variable(vr) {
            Some(v) if v.var_type() == ty => Ok(v),
            _ => Err(self.bad_vr(f, vr, ty)),
        }
    }

    /// Logs why `vr` is not a variable of type `ty` (off the hot path of every get).
    #[cold]
    #[inline(never)]
    fn bad_vr(&mut self, f: Func, vr: u32, ty: VarType) -> Status {
        let message = match self.variable(vr) {
            Some(v) => format!(
                "value reference {vr} is the {} variable {}, not a {} variable",
                self.standard.type_name(v.var_type()),
                v.name,
                self.standard.type_name(ty)
            ),
            None => format!(
                "unknown {} value reference {vr}",
                self.standard.type_name(ty)
            ),
        };
        self.error(f, &message)
    }

    /// The variable of a value reference that [`Self::resolve_one`] accepted.
    pub(super) fn var(&self, vr: u32) -> &'static Variable<M> {
        self.variable(vr)
            .expect("a value reference resolve_one accepted")
    }

    /// A model error as the text of a log line: with the variable's current value when the
    /// model names a Real variable of its table.
    pub(super) fn describe(&mut self, e: &ModelError) -> String {
        let Some(name) = e.variable else {
            return e.reason.to_string();
        };
        match M::variables().iter().find(|v| v.name == name) {
            Some(Variable {
                access: Access::Real { get, .. },
                ..
            }) => {
                self.refresh();
                let x = get(&self.sim.model, &self.outputs);
                format!("{name} = {} is rejected: {}", fmt_real(x), e.reason)
            }
            _ => e.to_string(),
        }
    }

    /// The common entry of every get and set: calling sequence, NULL arrays.
    #[inline(always)]
    fn enter_arrays<'a, T>(
        &mut self,
        f: Func,
        vrs: Option<&'a [u32]>,
        values: Option<T>,
    ) -> Result<(&'a [u32], T), Status> {
        self.enter(f)?;
        let (Some(vrs), Some(values)) = (vrs, values) else {
            return Err(self.null_arrays(f));
        };
        if self.sim.state == State::IntermediateUpdate {
            self.check_intermediate(f, vrs)?;
        }
        Ok((vrs, values))
    }

    /// The trace of a get or set of `n` values that succeeded.
    #[inline(always)]
    pub(super) fn trace_values(&self, f: Func, n: usize) -> Status {
        let standard = self.standard;
        self.trace(f, move || {
            format!("{}={n}", standard.word(Word::ValueCount))
        });
        Status::Ok
    }

    /// The error of a NULL array with a count > 0.
    #[cold]
    #[inline(never)]
    fn null_arrays(&mut self, f: Func) -> Status {
        let vr = self.standard.word(Word::ValueReferences);
        let values = self.standard.word(Word::Values);
        let n = self.standard.word(Word::ValueCount);
        self.error(f, &format!("{vr}[] or {values}[] is NULL with {n} > 0"))
    }

    /// Reads the variable of each value reference (of type `ty`) into `out`, computing the
    /// outputs first if a calculated one is among them; `Err(vr)`: the first that is not a
    /// variable of type `ty` (not logged: the caller words it, or reads it another way).
    #[inline(always)]
    fn read_values<T>(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Access<M>, &M, &M::Outputs) -> T,
    ) -> Result<(), u32> {
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            let Some(v) = self.var_of(vr, ty) else {
                return Err(vr);
            };
            if v.calculated {
                self.refresh();
            }
            *slot = read(&v.access, &self.sim.model, &self.outputs);
        }
        Ok(())
    }

    /// The continuous states at the head of `vrs` into `out`, read where the model stores
    /// them: per value a bounds check (which is also the test that it is a state) and a load,
    /// no call, no outputs needed. How many were read.
    #[inline(always)]
    fn read_states(&self, vrs: &[u32], out: &mut [f64]) -> usize {
        let x = self.sim.model.state_values();
        for (k, (slot, &vr)) in out.iter_mut().zip(vrs).enumerate() {
            match self
                .state_of
                .get(vr as usize)
                .and_then(|&i| x.get(i as usize))
            {
                Some(&value) => *slot = value,
                None => return k,
            }
        }
        out.len().min(vrs.len())
    }

    /// The Real variables of `vrs` into `out`, in one pass: a bounds check, a null test and a
    /// flag a value before the getter's call, the outputs computed first if a calculated one
    /// needs them. `Err(vr)`: the first that is not a Real variable (not logged: the caller
    /// words it, or reads it another way).
    #[inline(always)]
    fn read_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), u32> {
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            let Some(&Some(RealRead { get, calculated })) = self.reals.get(vr as usize) else {
                return Err(vr);
            };
            if calculated {
                self.refresh();
            }
            *slot = get(&self.sim.model, &self.outputs);
        }
        Ok(())
    }

    /// A get of type `ty`. One pass: a bad value reference is an error whatever was written
    /// before it.
    #[inline(always)]
    fn get<T>(
        &mut self,
        f: Func,
        ty: VarType,
        vrs: Option<&[u32]>,
        out: Option<&mut [T]>,
        read: impl Fn(&Access<M>, &M, &M::Outputs) -> T,
    ) -> Status {
        let (vrs, out) = match self.enter_arrays(f, vrs, out) {
            Ok(x) => x,
            Err(s) => return s,
        };
        match self.read_values(ty, vrs, out, read) {
            Ok(()) => self.trace_values(f, vrs.len()),
            Err(vr) => self.bad_vr(f, vr, ty),
        }
    }

    /// A set of type `ty`: every value reference, state and value checked first (a compare
    /// and a branch each), so that a rejected call changes nothing; then every value written.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn set<T: Copy>(
        &mut self,
        f: Func,
        ty: VarType,
        vrs: Option<&[u32]>,
        values: Option<&[T]>,
        show: impl Fn(T) -> String,
        check: impl Fn(T) -> Option<&'static str>,
        write: impl Fn(&Access<M>, &mut M, T) -> SetResult,
    ) -> Status {
        let (vrs, values) = match self.enter_arrays(f, vrs, values) {
            Ok(x) => x,
            Err(s) => return s,
        };
        let state = self.sim.state;
        for (&vr, &x) in vrs.iter().zip(values) {
            match self.slots.get(vr as usize) {
                Some(Slot::Variable(v))
                    if v.access.var_type() == ty
                        && v.settable.contains(state)
                        && check(x).is_none() => {}
                _ => return self.refuse_set(f, ty, vrs, values, show, check),
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            if let Some(Slot::Variable(v)) = self.slots.get(vr as usize) {
                if let Err(why) = write(&v.access, &mut self.sim.model, x) {
                    self.outputs_stale = true;
                    return self.rejected(f, vr, &show(x), &why.to_string());
                }
            }
        }
        if !vrs.is_empty() {
            self.outputs_stale = true;
        }
        self.trace_values(f, vrs.len())
    }

    /// Why a set was refused before anything was written: the first value reference that is
    /// not a variable of type `ty` (whatever the others are), else the first variable that may
    /// not be set now or whose value `check` refuses.
    #[cold]
    #[inline(never)]
    fn refuse_set<T: Copy>(
        &mut self,
        f: Func,
        ty: VarType,
        vrs: &[u32],
        values: &[T],
        show: impl Fn(T) -> String,
        check: impl Fn(T) -> Option<&'static str>,
    ) -> Status {
        if let Some(&vr) = vrs.iter().find(|&&vr| self.var_of(vr, ty).is_none()) {
            return self.bad_vr(f, vr, ty);
        }
        let state = self.sim.state;
        for (&vr, &x) in vrs.iter().zip(values) {
            let Some(v) = self.variable(vr) else { continue };
            if let Some(why) = refusal(v, state) {
                let message = format!(
                    "cannot set {} (value reference {}, causality {}, variability {}) to {} in state {}: {}",
                    v.name,
                    v.vr,
                    v.causality.as_str(),
                    v.variability.as_str(),
                    show(x),
                    self.standard.state_name(state),
                    why.message(self.standard)
                );
                return self.error(f, &message);
            }
            if let Some(why) = check(x) {
                return self.rejected(f, vr, &show(x), why);
            }
        }
        // Not reached: the slots' masks are the refusals above.
        self.error(f, "refused")
    }

    /// The log line of a value the model or the type's check rejects.
    #[cold]
    #[inline(never)]
    fn rejected(&mut self, f: Func, vr: u32, shown: &str, why: &str) -> Status {
        let name = self.variable(vr).map_or("?", |v| v.name);
        self.error(f, &format!("{name} = {shown} is rejected: {why}"))
    }
}

impl<M: FmuModel> Instance<M> {
    /// The Booleans as the standard's C type (`from`).
    fn get_booleans<T>(
        &mut self,
        vr: Option<&[u32]>,
        out: Option<&mut [T]>,
        from: fn(bool) -> T,
    ) -> Status {
        self.get(
            Func::GetBoolean,
            VarType::Boolean,
            vr,
            out,
            |a, m, o| match a {
                Access::Boolean { get, .. } => from(get(m, o)),
                _ => unreachable!("the slot's type is checked first"),
            },
        )
    }

    /// `truth` reads the standard's C type.
    fn set_booleans<T: Copy>(
        &mut self,
        vr: Option<&[u32]>,
        values: Option<&[T]>,
        truth: fn(T) -> bool,
    ) -> Status {
        self.set(
            Func::SetBoolean,
            VarType::Boolean,
            vr,
            values,
            |x: T| (if truth(x) { "true" } else { "false" }).to_string(),
            |_| None,
            |a, m, x| match a {
                Access::Boolean { set: Some(set), .. } => set(m, truth(x)),
                _ => unreachable!("a variable without a setter is never settable"),
            },
        )
    }
}

/// A Real variable's value (the slot's type checked before).
#[inline(always)]
fn read_real<M: FmuModel>(a: &Access<M>, m: &M, o: &M::Outputs) -> f64 {
    match a {
        Access::Real { get, .. } => get(m, o),
        _ => unreachable!("the slot's type is checked first"),
    }
}

impl<M: FmuModel> Instance<M> {
    /// The Real variables with the independent variable or an event indicator among them
    /// (where the standard numbers them as variables: a rare call), from the first value on.
    #[cold]
    #[inline(never)]
    fn get_reals_with_time(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let f = Func::GetReal;
        let n = self.continuous.map_or(0, |c| c.n_event_indicators);
        let mut z = vec![0.0; n];
        if let Some(c) = self.continuous {
            (c.event_indicators)(&self.sim.model, self.sim.time, &mut z);
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = match self.slots.get(vr as usize).copied() {
                Some(Slot::Time) => self.sim.time,
                Some(Slot::EventIndicator(i)) => z[i],
                _ => match self.var_of(vr, VarType::Real) {
                    Some(v) => {
                        self.refresh();
                        read_real(&v.access, &self.sim.model, &self.outputs)
                    }
                    None => return self.bad_vr(f, vr, VarType::Real),
                },
            };
        }
        self.trace_values(f, vrs.len())
    }

    /// The rest of a get of Reals from value `k` on, the first that is not a state: out of
    /// line, so that a get of states alone saves no registers.
    #[inline(never)]
    fn get_reals_from(&mut self, k: usize, vrs: &[u32], out: &mut [f64]) -> Status {
        let f = Func::GetReal;
        match self.read_reals(&vrs[k..], &mut out[k..]) {
            Ok(()) => self.trace_values(f, vrs.len()),
            Err(_) if self.standard.time_and_indicators_are_variables => {
                self.get_reals_with_time(vrs, out)
            }
            Err(vr) => self.bad_vr(f, vr, VarType::Real),
        }
    }
}

impl<M: FmuModel> Values for Instance<M> {
    fn get_real(&mut self, vr: Option<&[u32]>, out: Option<&mut [f64]>) -> Status {
        let f = Func::GetReal;
        let (vrs, out) = match self.enter_arrays(f, vr, out) {
            Ok(x) => x,
            Err(s) => return s,
        };
        let k = self.read_states(vrs, out);
        if k == vrs.len() {
            return self.trace_values(f, k);
        }
        self.get_reals_from(k, vrs, out)
    }

    fn get_integer(&mut self, vr: Option<&[u32]>, out: Option<&mut [i32]>) -> Status {
        self.get(
            Func::GetInteger,
            VarType::Integer,
            vr,
            out,
            |a, m, o| match a {
                Access::Integer { get, .. } => get(m, o),
                _ => unreachable!("the slot's type is checked first"),
            },
        )
    }

    fn get_boolean(&mut self, vr: Option<&[u32]>, out: Option<&mut [i32]>) -> Status {
        self.get_booleans(vr, out, |b| b as i32)
    }

    fn get_bool(&mut self, vr: Option<&[u32]>, out: Option<&mut [bool]>) -> Status {
        self.get_booleans(vr, out, |b| b)
    }

    fn get_string(&mut self, vr: Option<&[u32]>, out: Option<&mut [*const c_char]>) -> Status {
        let f = Func::GetString;
        let (vrs, out) = match self.enter_arrays(f, vr, out) {
            Ok(x) => x,
            Err(s) => return s,
        };
        // Every value reference first: the strings of the last call stay valid if one is bad.
        if let Some(&bad) = vrs
            .iter()
            .find(|&&vr| self.var_of(vr, VarType::String).is_none())
        {
            return self.bad_vr(f, bad, VarType::String);
        }
        self.strings.clear();
        for &vr in vrs {
            let Some(v) = self.var_of(vr, VarType::String) else {
                continue;
            };
            if v.calculated {
                self.refresh();
            }
            let Access::String { get, .. } = &v.access else {
                continue;
            };
            let text = get(&self.sim.model, &self.outputs);
            self.strings
                .push(CString::new(text.replace('\0', "")).unwrap_or_default());
        }
        for (slot, s) in out.iter_mut().zip(&self.strings) {
            *slot = s.as_ptr();
        }
        self.trace_values(Func::GetString, vrs.len())
    }

    fn set_real(&mut self, vr: Option<&[u32]>, values: Option<&[f64]>) -> Status {
        self.set(
            Func::SetReal,
            VarType::Real,
            vr,
            values,
            fmt_real,
            |x: f64| (!x.is_finite()).then_some("not a finite number"),
            |a, m, x| match a {
                Access::Real { set: Some(set), .. } => set(m, x),
                _ => unreachable!("a variable without a setter is never settable"),
            },
        )
    }

    fn set_integer(&mut self, vr: Option<&[u32]>, values: Option<&[i32]>) -> Status {
        self.set(
            Func::SetInteger,
            VarType::Integer,
            vr,
            values,
            |x: i32| x.to_string(),
            |_| None,
            |a, m, x| match a {
                Access::Integer { set: Some(set), .. } => set(m, x),
                _ => unreachable!("a variable without a setter is never settable"),
            },
        )
    }

    fn set_boolean(&mut self, vr: Option<&[u32]>, values: Option<&[i32]>) -> Status {
        self.set_booleans(vr, values, |x| x != 0)
    }

    fn set_bool(&mut self, vr: Option<&[u32]>, values: Option<&[u8]>) -> Status {
        self.set_booleans(vr, values, |x| x != 0)
    }

    fn set_string(&mut self, vr: Option<&[u32]>, values: Option<&[Option<&CStr>]>) -> Status {
        let f = Func::SetString;
        if let Some(values) = values {
            if let Some(i) = values.iter().position(|v| v.is_none()) {
                if self.enter(f).is_err() {
                    return Status::Error;
                }
                return self.error(f, &format!("value[{i}] is NULL"));
            }
        }
        self.set(
            f,
            VarType::String,
            vr,
            values,
            |x: Option<&CStr>| format!("{:?}", x.map(|s| s.to_string_lossy()).unwrap_or_default()),
            |x| match x {
                Some(s) if s.to_str().is_err() => Some("not UTF-8"),
                _ => None,
            },
            |a, m, x| match a {
                Access::String { set: Some(set), .. } => {
                    set(m, x.and_then(|s| s.to_str().ok()).unwrap_or(""))
                }
                _ => unreachable!("a variable without a setter is never settable"),
            },
        )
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
            return self.null_arrays(f);
        };
        let Some(&first) = vrs.first() else {
            return Status::Ok;
        };
        let message = match self.variable(first) {
            Some(v) => format!(
                "value reference {first} is the {} variable {}, not a {type_name} variable (this FMU has none)",
                self.standard.type_name(v.var_type()),
                v.name
            ),
            None => format!("unknown {type_name} value reference {first} (this FMU has no {type_name} variables)"),
        };
        self.error(f, &message)
    }
}
