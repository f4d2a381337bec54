//! Imports the packed FMI 3.0 FMU with the `fmi` crate's FMI 3 importer, the way a Rust host
//! would, runs it in Co-Simulation on a manoeuvre that turns both ways, and compares it with the
//! FMI 2.0 FMU through the same crate's FMI 2 importer: the same library behind both standards
//! gives the same numbers.
//!
//! The FMUs are `$TVFMU_FMU_DIR` (else `target/fmu`)/`TrackedVehicle.fmu` and `fmi3/TrackedVehicle.fmu`,
//! built by `scripts/build-fmu`. Before they exist, or where they are stale (tests/built), the test
//! says so and passes, as tests/fmi_import.rs does; with `TVFMU_FMU_DIR` set either fails.
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport as _;
use std::path::PathBuf;

mod built;

const STATES: [&str; 6] = ["X", "Y", "psi", "u", "v", "r"];
const H: f64 = 0.01;
const STEPS: usize = 600;

/// The sprocket speeds at step `i`: straight, a right turn, a left turn.
fn inputs(i: usize) -> [f64; 2] {
    match i * 3 / STEPS {
        0 => [10.0, 10.0],
        1 => [14.0, 7.0],
        _ => [7.0, 14.0],
    }
}

fn fmu_dir() -> Option<PathBuf> {
    let explicit = std::env::var_os("TVFMU_FMU_DIR").map(PathBuf::from);
    let dir = explicit
        .clone()
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu"));
    if dir.join("fmi3/TrackedVehicle.fmu").exists() {
        let Some(why) = built::stale(&dir.join("TrackedVehicle.fmu")) else {
            return Some(dir);
        };
        assert!(explicit.is_none(), "TVFMU_FMU_DIR: {why}");
        eprintln!("SKIPPED: {why}");
        return None;
    }
    assert!(
        explicit.is_none(),
        "no fmi3/TrackedVehicle.fmu in {}",
        dir.display()
    );
    eprintln!(
        "SKIPPED: {} not built yet (scripts/build-fmu)",
        dir.display()
    );
    None
}

/// The attributes of FMI 3.0's Float64 (FMI 3.0.2, section 2.4.7.4) that fmi-schema 0.8.0's
/// strict parser does not know (its `FmiFloat64` has no unit, displayUnit or nominal) and
/// rejects the whole modelDescription.xml for.
const UNKNOWN_TO_FMI_SCHEMA: [&str; 3] = ["unit", "displayUnit", "nominal"];

/// `xml` without ` attr="..."` for each of `attrs` on the variable elements.
fn without(xml: &str, attrs: &[&str]) -> String {
    let mut out = String::with_capacity(xml.len());
    for line in xml.lines() {
        let mut line = line.to_string();
        if line.trim_start().starts_with("<Float64 ") {
            for a in attrs {
                let key = format!(" {a}=\"");
                while let Some(i) = line.find(&key) {
                    let end = line[i + key.len()..].find('"').expect("closed") + i + key.len() + 1;
                    line.replace_range(i..end, "");
                }
            }
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// The FMU with its modelDescription.xml cut to what fmi-schema 0.8.0 parses (the binary, and
/// so everything the test runs, unchanged), in memory.
fn for_fmi_schema(fmu: &std::path::Path) -> Vec<u8> {
    use std::io::{Read, Write};
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        if entry.is_dir() {
            let options = zip::write::SimpleFileOptions::default();
            out.add_directory(name, options).unwrap();
            continue;
        }
        let mut data = Vec::new();
        entry.read_to_end(&mut data).unwrap();
        if name == "modelDescription.xml" {
            data = without(&String::from_utf8(data).unwrap(), &UNKNOWN_TO_FMI_SCHEMA).into_bytes();
        }
        out.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        out.write_all(&data).unwrap();
    }
    out.finish().unwrap().into_inner()
}

/// The states after each step, through the FMI 3.0 importer.
fn run_fmi3(dir: &std::path::Path) -> Vec<[f64; 6]> {
    let fmu = for_fmi_schema(&dir.join("fmi3/TrackedVehicle.fmu"));
    let import: fmi::fmi3::import::Fmi3Import =
        fmi::import::new(std::io::Cursor::new(fmu)).expect("import FMI 3.0");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "3.0");
    let vr = |name: &str| {
        md.model_variables
            .find_by_name(name)
            .unwrap_or_else(|| panic!("{name} in modelDescription.xml"))
            .value_reference()
    };
    let mut inst = import
        .instantiate_cs("fmi3-crate", false, false, false, false, &[])
        .expect("instantiate");
    assert_eq!(inst.get_version(), "3.0");
    inst.set_float64(&[vr("u")], &[3.0]).expect("initial u");
    inst.enter_initialization_mode(Some(1e-8), 0.0, None)
        .expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    let state_vrs: Vec<u32> = STATES.iter().map(|n| vr(n)).collect();
    let omega = [vr("omegaLeft"), vr("omegaRight")];
    let mut rows = Vec::new();
    for i in 0..STEPS {
        inst.set_float64(&omega, &inputs(i)).expect("inputs");
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        inst.do_step(
            i as f64 * H,
            H,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
        .expect("step");
        assert!(!event && !terminate && !early, "step {i}");
        assert_eq!(
            last,
            i as f64 * H + H,
            "lastSuccessfulTime is the end of the step"
        );
        let mut y = [0.0; 6];
        inst.get_float64(&state_vrs, &mut y).expect("get");
        rows.push(y);
    }
    // Errors come back as errors: an output cannot be set, a step must start at the FMU's time.
    assert!(inst.set_float64(&[vr("latac")], &[1.0]).is_err());
    rows
}

/// The same through the FMI 2.0 importer.
fn run_fmi2(dir: &std::path::Path) -> Vec<[f64; 6]> {
    let import: fmi::fmi2::import::Fmi2Import =
        fmi::import::from_path(dir.join("TrackedVehicle.fmu")).expect("import FMI 2.0");
    let md = import.model_description();
    let vr = |name: &str| md.model_variable_by_name(name).unwrap().value_reference;
    let mut inst = import.instantiate_cs("fmi2-crate", false, false).unwrap();
    inst.setup_experiment(Some(1e-8), 0.0, None).unwrap();
    inst.set_real(&[vr("u")], &[3.0]).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let state_vrs: Vec<u32> = STATES.iter().map(|n| vr(n)).collect();
    let omega = [vr("omegaLeft"), vr("omegaRight")];
    let mut rows = Vec::new();
    for i in 0..STEPS {
        inst.set_real(&omega, &inputs(i)).unwrap();
        inst.do_step(i as f64 * H, H, true).unwrap();
        let mut y = [0.0; 6];
        inst.get_real(&state_vrs, &mut y).unwrap();
        rows.push(y);
    }
    rows
}

#[test]
fn fmi3_co_simulation_through_the_fmi_crate_is_fmi2_co_simulation() {
    let Some(dir) = fmu_dir() else { return };
    let three = run_fmi3(&dir);
    let two = run_fmi2(&dir);
    assert_eq!(three, two, "the same library behind both standards");
    let r: Vec<f64> = three.iter().map(|y| y[5]).collect();
    assert!(r.iter().any(|&r| r > 0.05) && r.iter().any(|&r| r < -0.05));
    assert!(three.iter().flatten().all(|x| x.is_finite()));
}
