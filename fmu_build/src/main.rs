//! Packages the FMUs. Builds the project's shared library with cargo, then zips, for every
//! committed `modelDescription/<Model>/fmi<N>/modelDescription.xml`, the XML, the library as
//! `binaries/<platform>/<modelIdentifier>.<ext>` and `modelDescription/<Model>/documentation/`.
//! Knows nothing of the models beyond those files.
//!
//! Usage: `cargo run -p fmu_build [-- --out DIR] [--no-build]`; default output `target/fmu/fmi<N>/<Model>.fmu`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;

const CRATE: &str = "lorentz_formation";

#[cfg(target_os = "linux")]
const PLATFORM: (&str, &str, &str) = ("linux64", "lib", "so");
#[cfg(target_os = "macos")]
const PLATFORM: (&str, &str, &str) = ("darwin64", "lib", "dylib");
#[cfg(target_os = "windows")]
const PLATFORM: (&str, &str, &str) = ("win64", "", "dll");

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu_build: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().ok_or("no workspace root")?.to_path_buf();
    let mut args = std::env::args().skip(1);
    let mut out = None;
    let mut build = true;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or("--out needs a directory")?)),
            "--no-build" => build = false,
            other => return Err(format!("unknown argument {other} (use --out DIR, --no-build)")),
        }
    }
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let out = out.unwrap_or_else(|| target.join("fmu"));
    if build {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(cargo)
            .args(["build", "--release", "--lib", "-p", CRATE])
            .current_dir(&root)
            .status()
            .map_err(|e| format!("cannot run cargo: {e}"))?;
        if !status.success() {
            return Err("cargo build of the FMU library failed".into());
        }
    }
    let (platform, prefix, ext) = PLATFORM;
    let lib = target.join("release").join(format!("{prefix}{CRATE}.{ext}"));
    let lib_bytes = fs::read(&lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
    let md_root = root.join("modelDescription");
    let mut models: Vec<PathBuf> = fs::read_dir(&md_root)
        .map_err(|e| format!("cannot list {}: {e}", md_root.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    models.sort();
    let mut n = 0;
    for model in models {
        for version in ["fmi2", "fmi3"] {
            let md = model.join(version).join("modelDescription.xml");
            if !md.exists() {
                continue;
            }
            let xml = fs::read_to_string(&md).map_err(|e| format!("cannot read {}: {e}", md.display()))?;
            let id = model_identifier(&xml).ok_or_else(|| format!("{}: no modelIdentifier", md.display()))?;
            let dir = out.join(version);
            fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            let fmu = dir.join(format!("{id}.fmu"));
            let mut files = vec![
                ("modelDescription.xml".to_string(), xml.into_bytes()),
                (format!("binaries/{platform}/{id}.{ext}"), lib_bytes.clone()),
            ];
            let docs = model.join("documentation");
            if let Ok(entries) = fs::read_dir(&docs) {
                for e in entries.flatten() {
                    let bytes = fs::read(e.path())
                        .map_err(|err| format!("cannot read {}: {err}", e.path().display()))?;
                    files.push((format!("documentation/{}", e.file_name().to_string_lossy()), bytes));
                }
            }
            write_zip(&fmu, &files)?;
            println!("{}", fmu.display());
            n += 1;
        }
    }
    if n == 0 {
        return Err(format!("no modelDescription.xml found under {}", md_root.display()));
    }
    Ok(())
}

/// The `modelIdentifier` attribute of the CoSimulation element.
fn model_identifier(xml: &str) -> Option<String> {
    let cs = &xml[xml.find("<CoSimulation")?..];
    let start = cs.find("modelIdentifier=\"")? + "modelIdentifier=\"".len();
    let len = cs[start..].find('"')?;
    Some(cs[start..start + len].to_string())
}

fn write_zip(path: &Path, files: &[(String, Vec<u8>)]) -> Result<(), String> {
    let f = fs::File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(f);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in files {
        zip.start_file(name.as_str(), opts).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip {}: {e}", path.display()))?;
    Ok(())
}
