//! fmu_capi: instructions inside fmi2DoStep, by re-running this binary under callgrind.
use std::path::PathBuf;
use std::process::Command;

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

/// Instructions executed inside fmi2DoStep (and what it calls) for one run, inside
/// `run_direct`, or inside fmi2GetReal, as `what` says; or why not.
pub(super) fn callgrind(
    fmu_path: &PathBuf,
    case: &str,
    h: f64,
    what: Collect,
) -> Result<(u64, u64), String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::env::temp_dir().join(format!(
        "tvfmu-callgrind-{}-{case}-{}-{}.out",
        std::process::id(),
        (h * 1e3) as u32,
        what.arg()
    ));
    let toggle = match what {
        Collect::DoStep => "fmi2DoStep",
        Collect::Direct => "*run_direct*",
        Collect::GetStates => "fmi2GetReal",
    };
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg("--collect-atstart=no")
        .arg(format!("--toggle-collect={toggle}"))
        .arg(&exe)
        .arg("--callgrind-child")
        .arg(case)
        .arg(format!("{h:?}"))
        .arg(what.arg())
        .arg("--fmu")
        .arg(fmu_path)
        .output()
        .map_err(|e| format!("valgrind: {e}"))?;
    if !status.status.success() {
        return Err(format!(
            "valgrind failed: {}",
            String::from_utf8_lossy(&status.stderr)
        ));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&out);
    let total = text
        .lines()
        .find_map(|l| {
            l.strip_prefix("totals:")
                .or_else(|| l.strip_prefix("summary:"))
        })
        .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
        .ok_or("no totals in the callgrind output")?;
    let steps = (60.0 / h).round() as u64;
    Ok((total, steps))
}
