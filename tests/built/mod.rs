//! The check the tests that import the packed FMUs make first: an FMU left in target/fmu from
//! before an interface change would test old code, so they refuse it by its GUID.
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport as _;
use std::path::Path;

/// Why the FMI 2.0 `TrackedVehicle.fmu` at `path` was not built from this source's interface
/// (its GUID differs), or None.
pub fn stale(path: &Path) -> Option<String> {
    let import: Fmi2Import = fmi::import::from_path(path).expect("import the FMU");
    let built = &import.model_description().guid;
    let source = tracked_vehicle::fmus::REGISTRY
        .iter()
        .find(|m| m.model_identifier == "TrackedVehicle")
        .expect("TrackedVehicle in the registry")
        .guid;
    (built != source).then(|| {
        format!(
            "{} is stale: its GUID {built} is not this source's {source} (run scripts/build-fmu)",
            path.display()
        )
    })
}
