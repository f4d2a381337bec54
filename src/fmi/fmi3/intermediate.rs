//! The host's `fmi3IntermediateUpdateCallback` as the core's [`IntermediateHost`].

use crate::fmi::core::instance::IntermediateHost;
use fmi_sys::fmi3 as c;

/// The callback and the instance environment fmi3InstantiateCoSimulation was given.
pub struct Fmi3Intermediate {
    callback: unsafe extern "C" fn(
        c::fmi3InstanceEnvironment,
        c::fmi3Float64,
        c::fmi3Boolean,
        c::fmi3Boolean,
        c::fmi3Boolean,
        c::fmi3Boolean,
        *mut c::fmi3Boolean,
        *mut c::fmi3Float64,
    ),
    environment: c::fmi3InstanceEnvironment,
}

impl Fmi3Intermediate {
    /// The host's callback, if it gave one.
    pub fn new(
        callback: c::fmi3IntermediateUpdateCallback,
        environment: c::fmi3InstanceEnvironment,
    ) -> Option<Self> {
        callback.map(|callback| Fmi3Intermediate {
            callback,
            environment,
        })
    }
}

impl IntermediateHost for Fmi3Intermediate {
    fn update(&self, t: f64) {
        // canReturnEarly = false (canReturnEarlyAfterIntermediateUpdate="false"): the host
        // may not ask for an early return, so what it writes there is not read.
        let (mut early_return_requested, mut early_return_time) = (false, t);
        // SAFETY: the host's callback, copied at instantiation and callable for the instance's
        // lifetime (FMI 3.0.2, section 2.3.1); both out-arguments are ours and writable. Set,
        // get and the step's end are all allowed: every call is after an accepted internal
        // step (section 4.2.2).
        unsafe {
            (self.callback)(
                self.environment,
                t,
                true,
                true,
                true,
                false,
                &mut early_return_requested,
                &mut early_return_time,
            );
        }
    }
}
