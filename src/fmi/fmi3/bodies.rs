//! The bodies of the FMI 3.0 functions that are more than a conversion and a call, and the
//! `nValues` check the generated shims (`export_fmi3!`) share.
#![allow(non_snake_case)]

use super::intermediate::Fmi3Intermediate;
use super::logger::logger;
use super::{status, FMI3};
use crate::fmi::core::boundary::{c_str, call, free_instance, slice, slice_mut, Component};
use crate::fmi::core::calling_sequence::{Func, Interface};
use crate::fmi::core::instance::{Pause, Slave};
use crate::fmi::core::logging::{Category, Status};
use crate::fmi::core::registry::{find_model, ModelEntry};
use crate::fmi::model::{Context, EventUpdate};
use fmi_sys::fmi3 as c;
use std::panic::catch_unwind;
use std::path::PathBuf;
use std::ptr;
use std::rc::Rc;

/// Every variable of this FMU is a scalar: `nValues` must equal `nValueReferences` (FMI 3.0.2,
/// section 2.2.6.2), checked before the arrays are read.
pub fn values_mismatch(s: &mut dyn Slave, f: Func, nvr: usize, n_values: usize) -> Option<Status> {
    (nvr != n_values).then(|| {
        s.fail(
            f,
            &format!("nValues = {n_values} differs from nValueReferences = {nvr}; every variable of this FMU is a scalar"),
        )
    })
}

/// An fmi3Instantiate function's failure: one line to the host's logger, no instance.
fn refuse(
    log: c::fmi3LogMessageCallback,
    env: c::fmi3InstanceEnvironment,
    function: &str,
    message: &str,
) -> c::fmi3Instance {
    logger(log, env, "", false).log(
        Status::Error,
        Category::StatusError,
        &format!("{function}: {message}"),
    );
    ptr::null_mut()
}

/// The checks and the instance every fmi3Instantiate function shares.
///
/// # Safety
/// Each string NULL or NUL-terminated.
#[allow(clippy::too_many_arguments)] // what both fmi3Instantiate functions pass on
unsafe fn create(
    registry: &[ModelEntry],
    f: Func,
    instanceName: c::fmi3String,
    instantiationToken: c::fmi3String,
    resourcePath: c::fmi3String,
    loggingOn: bool,
    env: c::fmi3InstanceEnvironment,
    log: c::fmi3LogMessageCallback,
) -> c::fmi3Instance {
    // SAFETY: NULL or NUL-terminated, per the contract.
    let Some(name) = (unsafe { c_str(instanceName) }) else {
        return refuse(log, env, FMI3.name(f), "instanceName is NULL");
    };
    let name = name.to_string_lossy().into_owned();
    // SAFETY: as above.
    let Some(token) = (unsafe { c_str(instantiationToken) }) else {
        return refuse(log, env, FMI3.name(f), "instantiationToken is NULL");
    };
    let entry = match find_model(registry, "instantiationToken", &token.to_string_lossy()) {
        Ok(entry) => entry,
        Err(message) => return refuse(log, env, FMI3.name(f), &message),
    };
    // FMI 3.0 passes a plain path (section 2.3.1), not a URI.
    // SAFETY: as above.
    let resources = unsafe { c_str(resourcePath) }
        .map(|p| PathBuf::from(p.to_string_lossy().into_owned()))
        .filter(|p| p.is_dir());
    let logger = logger(log, env, &name, loggingOn);
    let interface = match f {
        Func::InstantiateModelExchange => Interface::ModelExchange,
        _ => Interface::CoSimulation,
    };
    if interface == Interface::ModelExchange && !(entry.model_exchange)() {
        return refuse(
            log,
            env,
            FMI3.name(f),
            &format!("{} has no Model Exchange interface", entry.model_identifier),
        );
    }
    let context = Context { resources };
    Component::into_raw(entry.instantiate(interface, context, logger, &FMI3))
}

/// # Safety
/// Arguments as in FMI 3.0.2, section 4.2.1: strings NULL or NUL-terminated,
/// `requiredIntermediateVariables` NULL or `nRequiredIntermediateVariables` elements.
#[allow(clippy::too_many_arguments)] // the standard's twelve, and the registry
pub unsafe fn instantiate_co_simulation(
    registry: &[ModelEntry],
    instanceName: c::fmi3String,
    instantiationToken: c::fmi3String,
    resourcePath: c::fmi3String,
    visible: c::fmi3Boolean,
    loggingOn: c::fmi3Boolean,
    eventModeUsed: c::fmi3Boolean,
    earlyReturnAllowed: c::fmi3Boolean,
    requiredIntermediateVariables: *const c::fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: c::fmi3InstanceEnvironment,
    logMessage: c::fmi3LogMessageCallback,
    intermediateUpdate: c::fmi3IntermediateUpdateCallback,
) -> c::fmi3Instance {
    // No user interface; never returns early (mightReturnEarlyFromDoStep="false"), so
    // earlyReturnAllowed changes nothing.
    let _ = (visible, earlyReturnAllowed);
    let (env, log, f) = (instanceEnvironment, logMessage, Func::Instantiate);
    catch_unwind(|| {
        if eventModeUsed {
            return refuse(log, env, FMI3.name(f), "eventModeUsed = true, but hasEventMode is false: this FMU has no Event Mode in Co-Simulation (FMI 3.0.2, section 4.2.1)");
        }
        // SAFETY: NULL or nRequiredIntermediateVariables elements, per the contract.
        let Some(required) =
            (unsafe { slice(requiredIntermediateVariables, nRequiredIntermediateVariables) })
        else {
            return refuse(log, env, FMI3.name(f), "requiredIntermediateVariables is NULL with nRequiredIntermediateVariables > 0");
        };
        let host = Fmi3Intermediate::new(intermediateUpdate, env);
        if host.is_none() && !required.is_empty() {
            return refuse(log, env, FMI3.name(f), &format!("requiredIntermediateVariables = {required:?} without an intermediateUpdate callback"));
        }
        // SAFETY: forwarded contract.
        let instance = unsafe {
            create(
                registry,
                f,
                instanceName,
                instantiationToken,
                resourcePath,
                loggingOn,
                env,
                log,
            )
        };
        let Some(host) = host else {
            return instance;
        };
        let mut refused = None;
        // SAFETY: `instance` is NULL or the live instance just made; nothing else holds it.
        unsafe {
            call(instance, f, status, |s| {
                if let Err(why) = s.take_intermediate(Rc::new(host), required) {
                    refused = Some(why);
                }
                Status::Ok
            })
        };
        match refused {
            None => instance,
            Some(why) => {
                // SAFETY: the live instance made above, handed to no one.
                unsafe { free_instance(instance) };
                refuse(log, env, FMI3.name(f), &format!("requiredIntermediateVariables: {why}"))
            }
        }
    })
    .unwrap_or(ptr::null_mut())
}

/// # Safety
/// Arguments as in FMI 3.0.2, section 3.2.1: strings NULL or NUL-terminated.
#[allow(clippy::too_many_arguments)] // the standard's seven, and the registry
pub unsafe fn instantiate_model_exchange(
    registry: &[ModelEntry],
    instanceName: c::fmi3String,
    instantiationToken: c::fmi3String,
    resourcePath: c::fmi3String,
    visible: c::fmi3Boolean,
    loggingOn: c::fmi3Boolean,
    instanceEnvironment: c::fmi3InstanceEnvironment,
    logMessage: c::fmi3LogMessageCallback,
) -> c::fmi3Instance {
    let _ = visible; // no user interface
    catch_unwind(|| {
        // SAFETY: forwarded contract.
        unsafe {
            create(
                registry,
                Func::InstantiateModelExchange,
                instanceName,
                instantiationToken,
                resourcePath,
                loggingOn,
                instanceEnvironment,
                logMessage,
            )
        }
    })
    .unwrap_or(ptr::null_mut())
}

/// # Safety
/// `c` as for every instance function; each out-argument NULL (an error) or writable.
pub unsafe fn update_discrete_states(
    c: c::fmi3Instance,
    discreteStatesNeedUpdate: *mut c::fmi3Boolean,
    terminateSimulation: *mut c::fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut c::fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut c::fmi3Boolean,
    nextEventTimeDefined: *mut c::fmi3Boolean,
    nextEventTime: *mut c::fmi3Float64,
) -> c::fmi3Status {
    let f = Func::NewDiscreteStates;
    // SAFETY: each out-argument NULL or writable, per the contract; `c` per `call`'s.
    unsafe {
        let outs = (
            discreteStatesNeedUpdate.as_mut(),
            terminateSimulation.as_mut(),
            nominalsOfContinuousStatesChanged.as_mut(),
            valuesOfContinuousStatesChanged.as_mut(),
            nextEventTimeDefined.as_mut(),
            nextEventTime.as_mut(),
        );
        call(c, f, status, |s| {
            let (
                Some(again),
                Some(terminate),
                Some(nominals),
                Some(values),
                Some(defined),
                Some(next),
            ) = outs
            else {
                return s.fail(f, "an out-argument is NULL");
            };
            let mut update = EventUpdate::default();
            let status = s.new_discrete_states(Some(&mut update));
            *again = update.discrete_states_need_update;
            *terminate = update.terminate_simulation;
            *nominals = update.nominals_changed;
            *values = update.states_changed;
            *defined = update.next_event_time.is_some();
            *next = update.next_event_time.unwrap_or(0.0);
            status
        })
    }
}

/// # Safety
/// As [`instantiate_co_simulation`]'s strings.
#[allow(clippy::too_many_arguments)] // the standard's ten
pub unsafe fn instantiate_scheduled_execution(
    instanceName: c::fmi3String,
    instantiationToken: c::fmi3String,
    resourcePath: c::fmi3String,
    visible: c::fmi3Boolean,
    loggingOn: c::fmi3Boolean,
    instanceEnvironment: c::fmi3InstanceEnvironment,
    logMessage: c::fmi3LogMessageCallback,
    clockUpdate: c::fmi3ClockUpdateCallback,
    lockPreemption: c::fmi3LockPreemptionCallback,
    unlockPreemption: c::fmi3UnlockPreemptionCallback,
) -> c::fmi3Instance {
    let _ = (
        instanceName,
        instantiationToken,
        resourcePath,
        visible,
        loggingOn,
    );
    let _ = (clockUpdate, lockPreemption, unlockPreemption);
    catch_unwind(|| {
        refuse(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateScheduledExecution",
            "this FMU implements Co-Simulation and Model Exchange only",
        )
    })
    .unwrap_or(ptr::null_mut())
}

/// # Safety
/// `c` as for every instance function.
pub unsafe fn enter_initialization_mode(
    c: c::fmi3Instance,
    toleranceDefined: c::fmi3Boolean,
    tolerance: c::fmi3Float64,
    startTime: c::fmi3Float64,
    stopTimeDefined: c::fmi3Boolean,
    stopTime: c::fmi3Float64,
) -> c::fmi3Status {
    let tol = toleranceDefined.then_some(tolerance);
    let stop = stopTimeDefined.then_some(stopTime);
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::EnterInitializationMode, status, |s| {
            s.enter_initialization_with(tol, startTime, stop)
        })
    }
}

/// With an intermediateUpdate callback the step runs in parts (FMI 3.0.2, section 4.2.2): after
/// each internal step that ends inside it, the host is called with no borrow of the instance
/// live, since it calls the instance (fmi3GetFloat64, fmi3SetFloat64) from its callback.
///
/// # Safety
/// `c` as for every instance function; each out-argument NULL (an error) or writable.
#[allow(clippy::too_many_arguments)] // the standard's eight
pub unsafe fn do_step(
    c: c::fmi3Instance,
    currentCommunicationPoint: c::fmi3Float64,
    communicationStepSize: c::fmi3Float64,
    noSetFMUStatePriorToCurrentPoint: c::fmi3Boolean,
    eventHandlingNeeded: *mut c::fmi3Boolean,
    terminateSimulation: *mut c::fmi3Boolean,
    earlyReturn: *mut c::fmi3Boolean,
    lastSuccessfulTime: *mut c::fmi3Float64,
) -> c::fmi3Status {
    let f = Func::DoStep;
    let outs = [eventHandlingNeeded, terminateSimulation, earlyReturn];
    let null_out = outs.iter().any(|p| p.is_null()) || lastSuccessfulTime.is_null();
    // No Event Mode, no early return, never a request to stop: after a discard the instance is
    // at the last successful time, and the host may go on from there (a smaller step) or stop.
    let finish = |s: &mut dyn Slave| {
        // SAFETY: each out-argument non-null (checked) and writable, per the contract; written
        // once the step is over, not held across the host's callback.
        unsafe {
            for p in outs {
                p.write(false);
            }
            lastSuccessfulTime.write(s.time());
        }
    };
    let mut pause = None;
    // SAFETY: `c` per `call`'s contract.
    let mut result = unsafe {
        call(c, f, status, |s| {
            if null_out {
                return s.fail(
                    f,
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
                );
            }
            let (done, paused) = s.step_in_parts(
                currentCommunicationPoint,
                communicationStepSize,
                noSetFMUStatePriorToCurrentPoint,
            );
            pause = paused;
            if pause.is_none() {
                finish(s);
            }
            done
        })
    };
    while let Some(Pause { time, host }) = pause.take() {
        // The instance is in Intermediate Update Mode and not borrowed: the host's calls from
        // its callback enter it through `call` like any other.
        host.update(time);
        drop(host);
        // SAFETY: as above; the calling sequence kept the host from freeing it meanwhile.
        result = unsafe {
            call(c, f, status, |s| {
                let (done, paused) = s.resume_step();
                pause = paused;
                if pause.is_none() {
                    finish(s);
                }
                done
            })
        };
    }
    result
}

/// # Safety
/// `c` as for every instance function; `nDependencies` NULL (an error) or writable.
pub unsafe fn get_number_of_variable_dependencies(
    c: c::fmi3Instance,
    valueReference: c::fmi3ValueReference,
    nDependencies: *mut usize,
) -> c::fmi3Status {
    // SAFETY: `nDependencies` NULL or writable; `c` per `call`'s contract.
    unsafe {
        let out = nDependencies.as_mut();
        call(c, Func::GetNumberOfVariableDependencies, status, |s| {
            s.number_of_dependencies(valueReference, out)
        })
    }
}

/// # Safety
/// `c` as for every instance function; each array NULL or `nDependencies` writable elements.
pub unsafe fn get_variable_dependencies(
    c: c::fmi3Instance,
    dependent: c::fmi3ValueReference,
    elementIndicesOfDependent: *mut usize,
    independents: *mut c::fmi3ValueReference,
    elementIndicesOfIndependents: *mut usize,
    dependencyKinds: *mut c::fmi3DependencyKind,
    nDependencies: usize,
) -> c::fmi3Status {
    let f = Func::GetVariableDependencies;
    // SAFETY: the host's arrays of nDependencies elements; `c` per `call`'s contract.
    unsafe {
        let n = nDependencies;
        let arrays = (
            slice_mut(elementIndicesOfDependent, n),
            slice_mut(independents, n),
            slice_mut(elementIndicesOfIndependents, n),
            slice_mut(dependencyKinds, n),
        );
        call(c, f, status, |s| {
            let (Some(dependent_elements), Some(vrs), Some(elements), Some(kinds)) = arrays else {
                return s.dependencies(dependent, None);
            };
            let status = s.dependencies(dependent, Some(vrs));
            if status == Status::Ok {
                // Scalars (element index 0); no dependency is known to be linear or constant.
                dependent_elements.fill(0);
                elements.fill(0);
                kinds.fill(c::fmi3DependencyKind_fmi3Dependent);
            }
            status
        })
    }
}

/// # Safety
/// `instance` as for every instance function; each array NULL or of its length.
pub unsafe fn get_output_derivatives(
    instance: c::fmi3Instance,
    valueReferences: *const c::fmi3ValueReference,
    nValueReferences: usize,
    orders: *const c::fmi3Int32,
    values: *mut c::fmi3Float64,
    nValues: usize,
) -> c::fmi3Status {
    let (f, n) = (Func::GetRealOutputDerivatives, nValueReferences);
    // SAFETY: `instance` per `call`'s contract; the arrays are read only once their lengths
    // agree.
    unsafe {
        call(instance, f, status, |s| {
            if let Some(failed) = values_mismatch(s, f, n, nValues) {
                return failed;
            }
            let (vr, order) = (slice(valueReferences, n), slice(orders, n));
            s.get_real_output_derivatives(vr, order, slice_mut(values, n))
        })
    }
}
