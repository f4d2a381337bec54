//! Imports the packed FMU with the `fmi` crate, the way a Rust host would, and runs the
//! cross-check scenario (the same as tests/python/test_fmi_crosscheck.py runs through fmpy and
//! libcosimpy), in Co-Simulation and, integrated by the host, in Model Exchange.
//!
//! The FMU is `$TVFMU_FMU` or `target/fmu/TrackedVehicle.fmu`, built by `scripts/build-fmu`. A
//! plain `cargo test` on a fresh checkout runs before the FMU exists: the test then says so and
//! passes, and so does one whose GUID is not this source's (built before its interface changed);
//! pytest (after scripts/build-fmu) runs it again with `TVFMU_FMU` set, where either fails. With `TVFMU_RESULTS=<file>`, the results are written there as JSON for pytest.
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, ModelExchange};
use fmi::traits::FmiImport;
use fmi::EventFlags;
use std::path::PathBuf;

mod built;

/// The cross-check scenario: a turn at steer ratio 1.69 from 2 m/s, 0.01 s steps for 3 s.
pub const OUTPUTS: [&str; 9] = [
    "X",
    "Y",
    "psi",
    "u",
    "v",
    "r",
    "latac",
    "FxLeft",
    "sprocketTorqueRight",
];

/// The built FMU, or None (said on stderr) where it is not built yet and not asked for.
fn built_fmu() -> Option<PathBuf> {
    let explicit = std::env::var_os("TVFMU_FMU").map(PathBuf::from);
    let path = explicit.clone().unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/TrackedVehicle.fmu")
    });
    if !path.exists() {
        assert!(
            explicit.is_none(),
            "TVFMU_FMU={} does not exist",
            path.display()
        );
        eprintln!(
            "SKIPPED: {} not built yet (scripts/build-fmu); pytest runs this test on the built FMU",
            path.display()
        );
        return None;
    }
    if let Some(why) = built::stale(&path) {
        assert!(explicit.is_none(), "TVFMU_FMU={why}");
        eprintln!("SKIPPED: {why}");
        return None;
    }
    Some(path)
}

#[test]
fn imports_and_simulates_with_the_fmi_crate() {
    let Some(path) = built_fmu() else { return };
    let import: Fmi2Import = fmi::import::from_path(&path).expect("import the FMU");
    let md = import.model_description();
    let vr = |name: &str| {
        md.model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name} in modelDescription.xml"))
            .value_reference
    };
    let mut inst = import
        .instantiate_cs("fmi-crate", false, false)
        .expect("instantiate");
    assert_eq!(inst.get_version(), "2.0");
    assert_eq!(inst.get_types_platform(), "default");
    inst.setup_experiment(Some(1e-6), 0.0, None).expect("setup");
    inst.set_real(&[vr("u")], &[2.0]).expect("initial u");
    inst.enter_initialization_mode().expect("enter init");
    let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 2.0, 0.3);
    inst.set_real(&[vr("omegaLeft"), vr("omegaRight")], &[wl, wr])
        .expect("inputs");
    inst.exit_initialization_mode().expect("exit init");
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut rows = Vec::new();
    let mut values = vec![0.0; vrs.len()];
    let h = 0.01;
    for i in 0..300 {
        inst.do_step(i as f64 * h, h, true).expect("step");
        inst.get_real(&vrs, &mut values).expect("get");
        rows.push(values.clone());
    }
    assert!(inst.last_successful_time().unwrap() > 2.99);
    // A faster left sprocket turns right: clockwise, r > 0, psi grows, Y grows.
    let last = rows.last().unwrap();
    assert!(last[5] > 0.0 && last[2] > 0.0 && last[1] > 0.0, "{last:?}");
    // Errors come back as errors: an output cannot be set.
    assert!(inst.set_real(&[vr("latac")], &[1.0]).is_err());
    if let Some(out) = std::env::var_os("TVFMU_RESULTS") {
        let json = format!(
            "{{\"outputs\": [{}], \"rows\": [{}]}}",
            OUTPUTS
                .iter()
                .map(|n| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(", "),
            rows.iter()
                .map(|r| format!(
                    "[{}]",
                    r.iter()
                        .map(|x| format!("{x:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
        std::fs::write(&out, json).expect("write results");
    }
}

/// The library exports exactly the FMI 2.0 and FMI 3.0 functions.
#[test]
fn exports_exactly_the_fmi2_cs_api() {
    // target/<profile>/deps/<this test> -> target/<profile>/libtracked_vehicle.so
    let exe = std::env::current_exe().expect("test executable");
    let lib = exe
        .parent()
        .and_then(|d| d.parent())
        .map(|d| d.join("libtracked_vehicle.so"))
        .expect("target directory");
    if !cfg!(target_os = "linux") || !lib.exists() {
        eprintln!("SKIPPED: no {}", lib.display());
        return;
    }
    let out = match std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&lib)
        .output()
    {
        Ok(o) if o.status.success() => o,
        _ => {
            eprintln!("SKIPPED: nm not available");
            return;
        }
    };
    let mut got: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_string))
        .collect();
    got.sort();
    let mut want: Vec<String> = tracked_vehicle::fmi::fmi2::exports::FMI2_EXPORTS
        .iter()
        .chain(&tracked_vehicle::fmi::fmi3::exports::FMI3_EXPORTS)
        .map(|s| s.to_string())
        .collect();
    want.sort();
    assert_eq!(got, want);
}

/// The same turn through the `fmi` crate's Model Exchange importer, integrated by the host
/// (classic RK4 at 1 ms over fmi2SetTime/SetContinuousStates/GetDerivatives, with
/// fmi2CompletedIntegratorStep and the event indicators after each step): the states agree with
/// the crate's Co-Simulation run (the FMU's own integrator at relativeTolerance 1e-8) within
/// 1e-6 of their scale.
#[test]
fn model_exchange_through_the_fmi_crate_agrees_with_co_simulation() {
    let Some(path) = built_fmu() else { return };
    let import: Fmi2Import = fmi::import::from_path(&path).expect("import the FMU");
    let md = import.model_description();
    let vr = |name: &str| md.model_variable_by_name(name).unwrap().value_reference;
    let (nx, nz) = (md.num_states(), md.num_event_indicators());
    // The body's six, then the compliant final drive's four (constant with the rigid default).
    assert_eq!(nx, 10);
    let states: Vec<u32> = [
        "X",
        "Y",
        "psi",
        "u",
        "v",
        "r",
        "sprocketSpeedLeft",
        "sprocketSpeedRight",
        "shaftTwistLeft",
        "shaftTwistRight",
    ]
    .map(vr)
    .to_vec();
    let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 2.0, 0.3);
    let (t_end, h) = (3.0, 1e-3);

    // The turn's start, the same for both interfaces: u, then the sprocket speeds.
    fn start<I: Common>(inst: &mut I, [u, left, right]: [u32; 3], omega: (f64, f64)) {
        inst.setup_experiment(Some(1e-8), 0.0, None).unwrap();
        inst.set_real(&[u], &[2.0]).unwrap();
        Common::enter_initialization_mode(inst).unwrap();
        inst.set_real(&[left, right], &[omega.0, omega.1]).unwrap();
        Common::exit_initialization_mode(inst).unwrap();
    }
    let inputs = ["u", "omegaLeft", "omegaRight"].map(vr);
    let mut cs = import.instantiate_cs("fmi-crate-cs", false, false).unwrap();
    start(&mut cs, inputs, (wl, wr));
    cs.do_step(0.0, t_end, true).unwrap();
    let mut want = vec![0.0; nx];
    cs.get_real(&states, &mut want).unwrap();

    let mut me = import.instantiate_me("fmi-crate-me", false, false).unwrap();
    start(&mut me, inputs, (wl, wr));
    let mut flags = EventFlags {
        discrete_states_need_update: true,
        ..EventFlags::default()
    };
    while flags.discrete_states_need_update {
        me.new_discrete_states(&mut flags).unwrap();
    }
    ModelExchange::enter_continuous_time_mode(&mut me).unwrap();
    let mut x = vec![0.0; nx];
    me.get_continuous_states(&mut x).unwrap();
    let mut z = vec![0.0; nz];
    let steps = (t_end / h).round() as usize;
    for i in 0..steps {
        let t = i as f64 * h;
        let mut rate = |t: f64, x: &[f64]| {
            me.set_time(t).unwrap();
            me.set_continuous_states(x).unwrap();
            let mut dx = vec![0.0; nx];
            me.get_derivatives(&mut dx).unwrap();
            dx
        };
        let at = |x: &[f64], k: &[f64], c: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(x, k)| x + c * k).collect()
        };
        let k1 = rate(t, &x);
        let k2 = rate(t + h / 2.0, &at(&x, &k1, h / 2.0));
        let k3 = rate(t + h / 2.0, &at(&x, &k2, h / 2.0));
        let k4 = rate(t + h, &at(&x, &k3, h));
        for (j, x) in x.iter_mut().enumerate() {
            *x += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        me.set_time(t + h).unwrap();
        me.set_continuous_states(&x).unwrap();
        let (mut enter, mut terminate) = (true, true);
        me.completed_integrator_step(true, &mut enter, &mut terminate)
            .unwrap();
        assert!(!enter && !terminate);
        assert!(me.get_event_indicators(&mut z).unwrap());
    }
    let mut got = vec![0.0; nx];
    me.get_real(&states, &mut got).unwrap();
    assert_eq!(got, x, "fmi2GetReal reads the states the host set");
    assert_eq!(
        got[6..],
        [0.0; 4],
        "the rigid drive holds its compliant states"
    );
    // The FMU's absolute-tolerance scales (m, m, rad, m/s, m/s, rad/s).
    let scale = tracked_vehicle::physics::vehicle::ATOL_SCALE;
    let mut worst = 0.0f64;
    for (j, ((g, w), s)) in got.iter().zip(&want).zip(scale).enumerate() {
        let e = (g - w).abs() / (w.abs() + s);
        assert!(e < 1e-6, "state {j}: ME {g} against CS {w}: {e:e}");
        worst = worst.max(e);
    }
    eprintln!("fmi crate: Model Exchange (RK4, 1 ms) against Co-Simulation: {worst:e} of scale");
    assert!(
        want[5] > 0.0 && want[2] > 0.0,
        "the vehicle turned: {want:?}"
    );
}
