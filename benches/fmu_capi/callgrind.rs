//! fmu_capi: instructions inside fmi2DoStep, by re-running this binary under callgrind.
use super::shared_callgrind::count_child;
use std::path::{Path, PathBuf};

use super::point::{fmi3_fmu, point_counts, point_json, print_point, Api};
use super::*;

/// What one callgrind run counts.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Collect {
    /// fmi2DoStep in the DoStep host loop.
    DoStep,
    /// The integrator driven with the FMU's advance() calls (`run_direct`).
    Direct,
    /// fmi2GetReal of the 6 states, each after an fmi2DoStep.
    GetStates,
}

impl Collect {
    fn arg(self) -> &'static str {
        match self {
            Collect::DoStep => "capi",
            Collect::Direct => "direct",
            Collect::GetStates => "get",
        }
    }
}

/// Child mode: one run through the C API, or the integrator driven directly, nothing else
/// (under valgrind).
pub(super) fn callgrind_child(fmu_path: &PathBuf, case: &str, h: f64, mode: &str) {
    let case = match case {
        "fig11" => Case::fig11(h),
        _ => Case::straight(h),
    };
    let y = if mode == Collect::Direct.arg() {
        run_direct(&case).0
    } else {
        let fmu = Fmu::load(fmu_path);
        let refs = Refs::new(&fmu);
        let host = if mode == Collect::GetStates.arg() {
            HostLoop::DoStepGetStates
        } else {
            HostLoop::DoStep
        };
        capi_run(&fmu, &refs, &case, host).1
    };
    println!("final {}", json_vec(y.as_slice()));
}

/// What one callgrind run counted.
pub(super) struct Counted {
    /// Every instruction inside the toggled function and what it calls.
    pub total: u64,
    /// Of those, the instructions inside the model's functions that the FMI layer called
    /// ([`model_share`]).
    pub model: u64,
    /// What the child printed.
    pub stdout: String,
}

/// Whether a function (its name in a callgrind profile) is the FMI layer's: the crate's
/// `fmi` module, or an exported `fmi2*`/`fmi3*` function.
fn is_fmi_layer(name: &str) -> bool {
    [
        "tracked_vehicle::fmi::",
        "<tracked_vehicle::fmi::",
        "fmi2",
        "fmi3",
    ]
    .iter()
    .any(|p| name.starts_with(p))
}

/// Whether a function is the model's: its ODE system, physics and integrator, or a getter or
/// setter of its variable table (closures, which the profile names `FnOnce::call_once`).
fn is_model(name: &str) -> bool {
    [
        "tracked_vehicle::fmus::",
        "tracked_vehicle::physics::",
        "tracked_vehicle::integrator::",
        "FnOnce::call_once",
    ]
    .iter()
    .any(|p| name.contains(p))
}

/// The instructions of the calls from the FMI layer into the model, in a callgrind profile
/// (each call's cost line after its `calls=` line is inclusive). Whatever else the FMI layer
/// calls (the C library, std) counts as the FMI layer's.
fn model_share(profile: &str) -> u64 {
    let mut names = std::collections::HashMap::new();
    let mut name_of = |spec: &str| -> String {
        // "(id) name" the first time, "(id)" after.
        let (id, name) = spec.split_once(' ').unwrap_or((spec, ""));
        if !name.is_empty() {
            names.insert(id.to_string(), name.to_string());
        }
        names.get(id).cloned().unwrap_or_default()
    };
    let (mut caller, mut callee) = (String::new(), String::new());
    let mut in_call = false;
    let mut model = 0;
    for line in profile.lines() {
        if let Some(spec) = line.strip_prefix("fn=") {
            caller = name_of(spec);
        } else if let Some(spec) = line.strip_prefix("cfn=") {
            callee = name_of(spec);
        } else if line.starts_with("calls=") {
            in_call = true;
        } else if in_call {
            in_call = false;
            if is_fmi_layer(&caller) && is_model(&callee) {
                let cost = line
                    .split_whitespace()
                    .last()
                    .and_then(|c| c.parse::<u64>().ok());
                model += cost.unwrap_or(0);
            }
        }
    }
    model
}

/// Instructions executed inside `toggle` (and what it calls) while this binary runs with
/// `args` (a child mode) and `--fmu fmu_path`, and what the child printed; or why not.
pub(super) fn count(args: &[String], fmu_path: &Path, toggle: &str) -> Result<Counted, String> {
    let mut args = args.to_vec();
    args.push("--fmu".into());
    args.push(fmu_path.display().to_string());
    let p = count_child(&args, toggle)?;
    Ok(Counted {
        total: p.total,
        model: model_share(&p.text),
        stdout: p.stdout,
    })
}

/// Instructions executed inside fmi2DoStep (and what it calls) for one run, inside
/// `run_direct`, or inside fmi2GetReal, as `what` says; or why not.
pub(super) fn callgrind(
    fmu_path: &Path,
    case: &str,
    h: f64,
    what: Collect,
) -> Result<(u64, u64), String> {
    let toggle = match what {
        Collect::DoStep => "fmi2DoStep",
        Collect::Direct => "*run_direct*",
        Collect::GetStates => "fmi2GetReal",
    };
    let args = [
        "--callgrind-child".to_string(),
        case.to_string(),
        format!("{h:?}"),
        what.arg().to_string(),
    ];
    let total = count(&args, fmu_path, toggle)?.total;
    let steps = (60.0 / h).round() as u64;
    Ok((total, steps))
}

/// The callgrind section: the 60 s runs' fmi2DoStep against the integrator alone, then one
/// communication point and one instantiation through each standard. Returns its JSON members.
pub(super) fn callgrind_section(fmu: &Path) -> String {
    let mut cg = Vec::new();
    let mut direct_point = None;
    println!("\ncallgrind: instructions executed inside fmi2DoStep (and what it calls), 60 s;");
    println!("  direct = inside the integrator driven with the same advance() calls;");
    println!("  get = inside fmi2GetReal of the 6 states after each fmi2DoStep");
    for (case, h) in [
        ("fig11", 0.01),
        ("fig11", 0.001),
        ("straight", 0.01),
        ("straight", 0.001),
    ] {
        match (
            callgrind(fmu, case, h, Collect::DoStep),
            callgrind(fmu, case, h, Collect::Direct),
            callgrind(fmu, case, h, Collect::GetStates),
        ) {
            (Ok((ir, steps)), Ok((ir_direct, _)), Ok((ir_get, _))) => {
                println!(
                    "  {case:8} h = {:2} ms: {ir:12} Ir  ({:.0} per fmi2DoStep; direct {:.0}; get {:.0})",
                    h * 1e3,
                    ir as f64 / steps as f64,
                    ir_direct as f64 / steps as f64,
                    ir_get as f64 / steps as f64
                );
                cg.push(format!(
                    "{{\"case\": \"{case}\", \"h\": {h:?}, \"ir\": {ir}, \"ir_direct\": {ir_direct}, \"ir_get\": {ir_get}, \"dosteps\": {steps}}}"
                ));
                if case == "straight" && h == 0.001 {
                    direct_point = Some(ir_direct as f64 / steps as f64);
                }
            }
            (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => {
                println!("  {case} h = {h}: {e}")
            }
        }
    }
    let points = point_section(fmu, direct_point);
    format!(
        "\"callgrind\": [{}], \"callgrind_point\": [{points}]",
        cg.join(", ")
    )
}

/// The callgrind counts of one communication point and one instantiation through each
/// standard, printed; returns their JSON objects, joined. `direct_point`: the integrator's
/// instructions a point driven alone, if measured.
pub(super) fn point_section(fmu: &Path, direct_point: Option<f64>) -> String {
    println!("\ncallgrind: one communication point (straight running at 1 ms: nearly every point interpolates),");
    println!("  mean instructions per call, and in brackets the FMI layer's alone (the call less what it spends");
    println!("  in the model: its step with the integrator, its getters and setters); and one instantiation");
    let mut points = Vec::new();
    for api in [Api::Fmi2, Api::Fmi3] {
        if api == Api::Fmi3 && !fmi3_fmu(fmu).exists() {
            println!("  {} not built: FMI 3.0 skipped", fmi3_fmu(fmu).display());
            continue;
        }
        match point_counts(fmu, api) {
            Ok(p) => {
                print_point(&p);
                points.push(point_json(&p, direct_point));
            }
            Err(e) => println!("  {e}"),
        }
    }
    points.join(", ")
}
