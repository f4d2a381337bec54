//! fmu_capi: instructions inside fmi2DoStep, by re-running this binary under callgrind.
use std::path::PathBuf;
use std::process::Command;

use super::*;

/// Child mode: one run through the C API, or the integrator driven directly, nothing else
/// (under valgrind).
pub(super) fn callgrind_child(fmu_path: &PathBuf, case: &str, h: f64, direct: bool) {
    let case = match case {
        "fig11" => Case::fig11(h),
        _ => Case::straight(h),
    };
    let y = if direct {
        run_direct(&case).0
    } else {
        let fmu = Fmu::load(fmu_path);
        let refs = Refs::new(&fmu);
        capi_run(&fmu, &refs, &case, HostLoop::DoStep).1
    };
    println!("final {}", json_vec(y.as_slice()));
}

/// Instructions executed inside fmi2DoStep (and what it calls) for one run, or inside
/// `run_direct` (`direct`), or why not.
pub(super) fn callgrind(
    fmu_path: &PathBuf,
    case: &str,
    h: f64,
    direct: bool,
) -> Result<(u64, u64), String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::env::temp_dir().join(format!(
        "tvfmu-callgrind-{}-{case}-{}-{direct}.out",
        std::process::id(),
        (h * 1e3) as u32
    ));
    let toggle = if direct { "*run_direct*" } else { "fmi2DoStep" };
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg("--collect-atstart=no")
        .arg(format!("--toggle-collect={toggle}"))
        .arg(&exe)
        .arg("--callgrind-child")
        .arg(case)
        .arg(format!("{h:?}"))
        .arg(if direct { "direct" } else { "capi" })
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
