//! One child run of a bench binary under callgrind, counting a single function: what the
//! benches that count instructions (fmu_capi, options) share.
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What one counted child run gave.
pub struct Profile {
    /// Every instruction inside the toggled function and what it calls.
    pub total: u64,
    /// The callgrind profile.
    pub text: String,
    /// What the child printed.
    pub stdout: String,
}

/// Re-runs this binary with `args` (a child mode) under callgrind, counting `toggle` (and what
/// it calls) alone; or why not.
pub fn count_child(args: &[String], toggle: &str) -> Result<Profile, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    // One file per child: this process's id and a count of its children.
    static CHILDREN: AtomicUsize = AtomicUsize::new(0);
    let out = std::env::temp_dir().join(format!(
        "tvfmu-callgrind-{}-{}.out",
        std::process::id(),
        CHILDREN.fetch_add(1, Ordering::Relaxed)
    ));
    let run = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg("--collect-atstart=no")
        .arg(format!("--toggle-collect={toggle}"))
        .arg(&exe)
        .args(args)
        .output()
        .map_err(|e| format!("valgrind: {e}"))?;
    if !run.status.success() {
        let _ = std::fs::remove_file(&out);
        return Err(format!(
            "valgrind failed: {}",
            String::from_utf8_lossy(&run.stderr)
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
    Ok(Profile {
        total,
        text,
        stdout: String::from_utf8_lossy(&run.stdout).into_owned(),
    })
}
