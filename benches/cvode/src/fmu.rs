//! The FMU through its C API (the `fmi` crate dlopens the built .fmu's library), and the same
//! sequence of `advance_dense` calls driven directly, for the integrator's counters.
use std::path::Path;
use std::time::Instant;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use tracked_vehicle::fmus::tracked_vehicle::rigid_solver;
use tracked_vehicle::integrator::Stats;
use tracked_vehicle::physics::{State, N_STATES};

use crate::Case;

const STATES: [&str; N_STATES] = ["X", "Y", "psi", "u", "v", "r"];

pub struct Fmu {
    import: Fmi2Import,
    states: [u32; N_STATES],
    inputs: [u32; 2],
    u: u32,
    rtol: u32,
}

impl Fmu {
    pub fn load(path: &Path) -> Fmu {
        let import: Fmi2Import = fmi::import::from_path(path)
            .unwrap_or_else(|e| panic!("import {}: {e}", path.display()));
        let vr = |name: &str| {
            import
                .model_description()
                .model_variable_by_name(name)
                .unwrap_or_else(|_| panic!("{name} in modelDescription.xml"))
                .value_reference
        };
        Fmu {
            states: STATES.map(vr),
            inputs: [vr("omegaLeft"), vr("omegaRight")],
            u: vr("u"),
            rtol: vr("relativeTolerance"),
            import,
        }
    }

    fn instantiate(&self) -> InstanceCS {
        self.import
            .instantiate_cs("cvode-peer", false, false)
            .expect("fmi2Instantiate")
    }

    /// One run on a fresh instance: fmi2SetupExperiment to the last fmi2DoStep, reading the 6
    /// states after every step (the same output points as the peer). Returns (seconds, final
    /// state).
    pub fn run(&self, case: &Case, rtol: f64, h: f64, sink: &mut [f64; N_STATES]) -> (f64, State) {
        let mut inst = self.instantiate();
        let n = case.steps(h);
        let start = Instant::now();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.set_real(&[self.u, self.rtol], &[case.u0, rtol])
            .unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real(&self.inputs, &[case.omega.0, case.omega.1])
            .unwrap();
        inst.exit_initialization_mode().unwrap();
        for i in 0..n {
            inst.do_step(i as f64 * h, h, true).unwrap();
            inst.get_real(&self.states, sink).unwrap();
        }
        let secs = start.elapsed().as_secs_f64();
        inst.terminate().unwrap();
        (secs, State::from(*sink))
    }
}

/// The FMU's sequence of integrator calls (one `advance_dense(t, t + h, STEP_CAP)` per
/// fmi2DoStep, the FMU's tolerances and work bound), for its counters; valid where its final
/// state equals the FMU's to the last bit.
pub fn direct(case: &Case, rtol: f64, h: f64) -> (State, Stats) {
    let veh = case.vehicle();
    let mut solver = rigid_solver(rtol, 0);
    let mut y = case.y0();
    for i in 0..case.steps(h) {
        let t = i as f64 * h;
        solver
            .advance_dense(&veh, t, &mut y, t + h)
            .expect("advance_dense");
    }
    (y, solver.stats().clone())
}
