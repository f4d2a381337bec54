//! Imports the packed FMU with the `fmi` crate, the way a Rust host would, and runs the
//! cross-check scenario (the same as tests/python/test_fmi_crosscheck.py runs through fmpy and
//! libcosimpy).
//!
//! The FMU is `$TVFMU_FMU` or `target/fmu/TrackedVehicle.fmu`, built by `scripts/build-fmu`. A
//! plain `cargo test` on a fresh checkout runs before the FMU exists: the test then says so and
//! passes; pytest (after scripts/build-fmu) runs it again with `TVFMU_FMU` set, where a missing
//! FMU fails. With `TVFMU_RESULTS=<file>`, the results are written there as JSON for pytest.
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;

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

#[test]
fn imports_and_simulates_with_the_fmi_crate() {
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
        return;
    }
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
    let mut want: Vec<String> = tracked_vehicle::fmi::exports::FMI2_EXPORTS
        .iter()
        .chain(&tracked_vehicle::fmi::fmi3::exports::FMI3_EXPORTS)
        .map(|s| s.to_string())
        .collect();
    want.sort();
    assert_eq!(got, want);
}
