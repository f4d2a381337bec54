//! Our FMU in the co-simulation benchmark: its library unpacked from the .fmu (the `fmi`
//! crate), its setup for the harness, and the same sequence of integrator calls driven
//! directly (its counters, and the bound without the FMI layer).
use std::ffi::CString;
use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use tracked_vehicle::fmus::tracked_vehicle::rigid_solver;
use tracked_vehicle::integrator::Stats;
use tracked_vehicle::physics::{Inputs, State};
use tvfmu_cvode_peer::cvode::CsDriver;
use tvfmu_cvode_peer::harness::Setup;

use crate::cases::Case;

const STATES: [&str; 6] = ["X", "Y", "psi", "u", "v", "r"];

pub struct Ours {
    /// Holds the unpacked FMU (a temporary folder) while the library is in use.
    import: Fmi2Import,
    pub library: PathBuf,
}

impl Ours {
    pub fn load(path: &Path) -> Ours {
        let import: Fmi2Import = fmi::import::from_path(path)
            .unwrap_or_else(|e| panic!("import {}: {e}", path.display()));
        let id = "TrackedVehicle";
        let library = import
            .archive_path()
            .join(import.shared_lib_path(id).unwrap());
        Ours { import, library }
    }

    fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name} in modelDescription.xml"))
            .value_reference
    }

    /// Starting at `u0` with relativeTolerance `rtol` (set explicitly, as section 8 does).
    pub fn setup(&self, u0: f64, rtol: f64) -> Setup {
        Setup {
            guid: CString::new(self.import.model_description().guid.as_str()).unwrap(),
            resource_location: CString::new(self.import.canonical_resource_path_string()).unwrap(),
            real_start: vec![(self.vr("u"), u0), (self.vr("relativeTolerance"), rtol)],
            bool_start: vec![],
            inputs: [self.vr("omegaLeft"), self.vr("omegaRight")],
            outputs: STATES.map(|s| self.vr(s)),
        }
    }
}

/// The CVODE peer (c/cvode_fmu.c) as `driver`: its GUID and value references, as its variable
/// table says.
pub fn peer_setup(u0: f64, rtol: f64, driver: CsDriver) -> Setup {
    const U: u32 = 3;
    const RELATIVE_TOLERANCE: u32 = 8;
    const REINIT_AT_INPUT_CHANGE: u32 = 0;
    const STOP_AT_EVERY_POINT: u32 = 1;
    Setup {
        guid: CString::new("{tvfmu-cvode-peer-fmi2cs-1}").unwrap(),
        resource_location: CString::new("").unwrap(),
        real_start: vec![(U, u0), (RELATIVE_TOLERANCE, rtol)],
        bool_start: vec![
            (REINIT_AT_INPUT_CHANGE, driver == CsDriver::ReInit),
            (STOP_AT_EVERY_POINT, driver != CsDriver::PastPoints),
        ],
        inputs: [6, 7],
        outputs: [0, 1, 2, 3, 4, 5],
    }
}

/// The FMU's calls to its integrator: a new input value stales the Jacobian and drops the
/// step in flight (`Shell::set_input`), then one `advance_dense(t, t + h)` (steps at most STEP_CAP) per
/// fmi2DoStep with the FMU's tolerances and work bound. Its counters are the FMU's where it
/// ends in the FMU's final state to the last bit.
pub fn direct(case: &Case, rtol: f64) -> (State, Stats) {
    let mut veh = case.vehicle();
    let mut solver = rigid_solver(rtol, 0);
    let mut y = case.y0();
    for (k, &[l, r]) in case.inputs.iter().enumerate() {
        let w = Inputs {
            omega_left: l,
            omega_right: r,
        };
        if w != veh.inputs {
            veh.inputs = w;
            solver.inputs_changed();
        }
        let t = k as f64 * case.h;
        solver
            .advance_dense(&veh, t, &mut y, t + case.h)
            .expect("advance_dense");
    }
    (y, solver.stats().clone())
}
