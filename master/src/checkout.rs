//! For the master's tests and benches run in a checkout: the workspace root and FMUs packaged by
//! `fmu_build` into a private folder (a concurrent build elsewhere cannot swap them midway).

use std::path::{Path, PathBuf};

/// The workspace root (the parent of `master/`) of the checkout this crate was built from.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap_or(Path::new(".."))
}

/// Runs `fmu_build` with `cargo` (the caller's `env!("CARGO")`) into `target/<name>/`; returns
/// that folder, with the FMI 2.0 FMUs in its `fmi2/` and the FMI 3.0 ones in its `fmi3/`.
pub fn package_fmus(cargo: &str, name: &str) -> Result<PathBuf, String> {
    let out = root().join("target").join(name);
    let status = std::process::Command::new(cargo)
        .args(["run", "--release", "-q", "-p", "fmu_build", "--", "--out"])
        .arg(&out)
        .current_dir(root())
        .status()
        .map_err(|e| format!("{cargo} run -p fmu_build: {e}"))?;
    if status.success() { Ok(out) } else { Err(format!("fmu_build into {}: {status}", out.display())) }
}
