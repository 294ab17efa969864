//! Packages the FMUs. Builds the project's shared library with cargo, then zips, for every
//! committed `modelDescription/<Model>/fmi<N>/modelDescription.xml`, the XML, the library as
//! `binaries/<platform>/<modelIdentifier>.<ext>` (FMI 2 `linux64`, FMI 3 `x86_64-linux`) and
//! `modelDescription/<Model>/documentation/`. Knows nothing of the models beyond those files.
//!
//! `generationDateAndTime` is stamped into the packed XML from `SOURCE_DATE_EPOCH` or else the
//! commit time of HEAD (UTC), so a rebuild of the same commit gives the same FMU.
//!
//! On Linux the library is linked against an old glibc baseline (default 2.17, so that the FMUs
//! load on Debian 11, Ubuntu 20.04, RHEL 8/9 and older) with `cargo zigbuild --target
//! <arch>-unknown-linux-gnu.<baseline>`, when `cargo-zigbuild` and zig are installed
//! (`pip install cargo-zigbuild ziglang`; `scripts/setup.sh` puts both in `.venv`). Without
//! them it falls back to the plain `cargo build --profile dist --lib` and says so: the FMUs then need
//! the build machine's glibc. Either way it prints the highest `GLIBC_x.y` the packed library
//! requires, read from the library's version-needs section.
//!
//! - `cargo-zigbuild` is looked up as `$CARGO_ZIGBUILD`, else on `PATH`, else in `.venv/bin/`;
//!   zig as the `ziglang` module of the Python beside it, else as cargo-zigbuild finds it
//!   (`python3 -m ziglang`, `zig` on `PATH`).
//! - `--glibc X.Y` (or `FMU_BUILD_GLIBC=X.Y`) picks another baseline; `--glibc native` (or
//!   `FMU_BUILD_GLIBC=native`) forces the plain cargo build.
//!
//! Usage: `cargo run -p fmu_build [-- --out DIR] [--no-build] [--glibc X.Y|native]`; default output
//! `target/fmu/fmi<N>/<Model>.fmu`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;

const CRATE: &str = "lorentz_formation";
/// The Cargo profile of the shipped library: release with fat LTO (the workspace Cargo.toml).
const PROFILE: &str = "dist";

/// (FMI 2 platform folder, FMI 3 platform tuple, library prefix, extension).
#[cfg(target_os = "linux")]
const PLATFORM: (&str, &str, &str, &str) = ("linux64", "x86_64-linux", "lib", "so");
#[cfg(target_os = "macos")]
const PLATFORM: (&str, &str, &str, &str) = ("darwin64", "x86_64-darwin", "lib", "dylib");
#[cfg(target_os = "windows")]
const PLATFORM: (&str, &str, &str, &str) = ("win64", "x86_64-windows", "", "dll");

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
    let mut glibc = std::env::var("FMU_BUILD_GLIBC").ok().filter(|s| !s.is_empty());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or("--out needs a directory")?)),
            "--no-build" => build = false,
            "--glibc" => glibc = Some(args.next().ok_or("--glibc needs a version X.Y or `native`")?),
            other => {
                return Err(format!(
                    "unknown argument {other} (use --out DIR, --no-build, --glibc X.Y|native)"
                ));
            }
        }
    }
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let out = out.unwrap_or_else(|| target.join("fmu"));
    let (platform2, platform3, prefix, ext) = PLATFORM;
    let lib_name = format!("{prefix}{CRATE}.{ext}");
    let mode = build_mode(&root, glibc.as_deref().unwrap_or(DEFAULT_GLIBC))?;
    let lib = match &mode {
        Mode::Plain { .. } => target.join(PROFILE).join(&lib_name),
        Mode::Baseline { triple, .. } => target.join(triple).join(PROFILE).join(&lib_name),
    };
    match &mode {
        Mode::Plain { why } => eprintln!("fmu_build: plain cargo build, no glibc baseline: {why}"),
        Mode::Baseline { glibc, triple, tool, .. } => {
            eprintln!(
                "fmu_build: glibc baseline {glibc}: cargo zigbuild --target {triple}.{glibc} ({})",
                tool.display()
            )
        }
    }
    if build {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = match &mode {
            Mode::Plain { .. } => {
                let mut c = Command::new(cargo);
                c.args(["build", "--profile", PROFILE, "--lib", "-p", CRATE]);
                c
            }
            Mode::Baseline { glibc, triple, tool, python } => {
                let mut c = Command::new(tool);
                c.args(["zigbuild", "--profile", PROFILE, "--lib", "-p", CRATE, "--target"])
                    .arg(format!("{triple}.{glibc}"))
                    .env("CARGO", cargo);
                if let Some(py) = python {
                    c.env("CARGO_ZIGBUILD_PYTHON_PATH", py);
                }
                c
            }
        };
        let status = cmd.current_dir(&root).status().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
        if !status.success() {
            return Err(match &mode {
                Mode::Plain { .. } => "cargo build of the FMU library failed".into(),
                Mode::Baseline { glibc, .. } => format!(
                    "cargo zigbuild of the FMU library (glibc {glibc}) failed; \
                     `--glibc native` (FMU_BUILD_GLIBC=native) builds with plain cargo"
                ),
            });
        }
    }
    let stamp = generation_time(&root);
    let lib_bytes = fs::read(&lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
    if cfg!(target_os = "linux") {
        report_glibc(&lib, &lib_bytes, &mode)?;
    }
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
            let xml = match &stamp {
                Some(t) => stamp_generation_time(&xml, t)
                    .ok_or_else(|| format!("{}: no generationTool", md.display()))?,
                None => xml,
            };
            let platform = if version == "fmi2" { platform2 } else { platform3 };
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

/// The glibc baseline of the Linux binaries when cargo-zigbuild is there (Rust's own minimum
/// for x86_64-unknown-linux-gnu).
const DEFAULT_GLIBC: &str = "2.17";

/// How the library is built.
enum Mode {
    /// `cargo build --profile dist --lib`: the binaries need the build machine's glibc.
    Plain { why: String },
    /// `cargo-zigbuild zigbuild --profile dist --lib --target <triple>.<glibc>`, with
    /// `CARGO_ZIGBUILD_PYTHON_PATH` = `python` when zig is that Python's `ziglang` module.
    Baseline { glibc: String, triple: String, tool: PathBuf, python: Option<PathBuf> },
}

/// Picks the baseline build when it is asked for and its tools are installed, else the plain one
/// (with the reason, said in the output).
fn build_mode(root: &Path, glibc: &str) -> Result<Mode, String> {
    if glibc == "native" {
        return Ok(Mode::Plain { why: "asked for (--glibc native / FMU_BUILD_GLIBC=native)".into() });
    }
    let parts: Vec<&str> = glibc.split('.').collect();
    if parts.len() != 2 || parts.iter().any(|p| p.is_empty() || !p.bytes().all(|b| b.is_ascii_digit())) {
        return Err(format!("glibc baseline `{glibc}` is not X.Y (e.g. 2.17) or `native`"));
    }
    if !cfg!(target_os = "linux") {
        return Ok(Mode::Plain { why: "glibc baselines are for Linux builds only".into() });
    }
    let hint = "the binaries need the glibc of this machine; `pip install cargo-zigbuild ziglang` \
                (scripts/setup.sh puts both in .venv) links them against glibc ";
    let Some(tool) = find_zigbuild(root) else {
        return Ok(Mode::Plain {
            why: format!("cargo-zigbuild not found ($CARGO_ZIGBUILD, PATH, .venv/bin): {hint}{glibc}"),
        });
    };
    // zig: the ziglang module of the Python installed beside cargo-zigbuild (one venv), else
    // cargo-zigbuild's own search ($CARGO_ZIGBUILD_PYTHON_PATH or python3 with ziglang, then zig).
    let beside = tool.parent().map(|d| d.join("python3")).filter(|p| runs(p, &["-m", "ziglang", "version"]));
    let found = beside.is_some()
        || runs(
            Path::new(&std::env::var("CARGO_ZIGBUILD_PYTHON_PATH").unwrap_or_else(|_| "python3".into())),
            &["-m", "ziglang", "version"],
        )
        || runs(
            Path::new(&std::env::var("CARGO_ZIGBUILD_ZIG_PATH").unwrap_or_else(|_| "zig".into())),
            &["version"],
        );
    if !found {
        return Ok(Mode::Plain {
            why: format!(
                "{} found but no zig (ziglang module or zig on PATH): {hint}{glibc}",
                tool.display()
            ),
        });
    }
    Ok(Mode::Baseline {
        glibc: glibc.to_string(),
        triple: format!("{}-unknown-linux-gnu", std::env::consts::ARCH),
        tool,
        python: beside,
    })
}

/// cargo-zigbuild: `$CARGO_ZIGBUILD` (a path; nothing else is tried when it is set), else on
/// `PATH`, else the project's `.venv/bin/`. Only one that runs counts.
fn find_zigbuild(root: &Path) -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = match std::env::var_os("CARGO_ZIGBUILD") {
        Some(p) => vec![PathBuf::from(p)],
        None => std::env::var_os("PATH")
            .map(|p| std::env::split_paths(&p).map(|d| d.join("cargo-zigbuild")).collect::<Vec<_>>())
            .unwrap_or_default()
            .into_iter()
            .chain([root.join(".venv").join("bin").join("cargo-zigbuild")])
            .collect(),
    };
    candidates.into_iter().find(|p| p.is_file() && runs(p, &["--version"]))
}

/// Whether `program args` runs and exits 0 (its output discarded).
fn runs(program: &Path, args: &[&str]) -> bool {
    Command::new(program)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Says which glibc the packed library needs; an error if a baseline build needs more than its
/// baseline (the link went wrong).
fn report_glibc(lib: &Path, bytes: &[u8], mode: &Mode) -> Result<(), String> {
    let needs = version_needs(bytes).map_err(|e| format!("{}: {e}", lib.display()))?;
    let max = needs
        .iter()
        .filter_map(|(_, v)| Some((glibc_version(v)?, v.as_str())))
        .max_by(|a, b| a.0.cmp(&b.0))
        .unwrap_or((Vec::new(), "no GLIBC_ version"));
    eprintln!("fmu_build: {} requires at most {}", lib.display(), max.1);
    if let Mode::Baseline { glibc, .. } = mode
        && glibc_version(&format!("GLIBC_{glibc}")).is_some_and(|base| max.0 > base)
    {
        return Err(format!("{} needs {}, above the glibc baseline {glibc}", lib.display(), max.1));
    }
    Ok(())
}

/// `GLIBC_2.3.4` as [2, 3, 4]; None for other version names.
fn glibc_version(name: &str) -> Option<Vec<u32>> {
    name.strip_prefix("GLIBC_")?.split('.').map(|p| p.parse().ok()).collect()
}

/// The (file, version) pairs of an ELF64 little-endian shared library's version-needs section
/// (`.gnu.version_r`, SHT_GNU_verneed), e.g. ("libc.so.6", "GLIBC_2.14").
fn version_needs(elf: &[u8]) -> Result<Vec<(String, String)>, String> {
    let u16_at =
        |o: usize| elf.get(o..o + 2).map(|b| u16::from_le_bytes([b[0], b[1]])).ok_or("truncated ELF");
    let u32_at = |o: usize| {
        elf.get(o..o + 4).map(|b| u32::from_le_bytes(b.try_into().unwrap())).ok_or("truncated ELF")
    };
    let u64_at = |o: usize| {
        elf.get(o..o + 8).map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize).ok_or("truncated ELF")
    };
    if elf.get(..6) != Some(b"\x7fELF\x02\x01".as_slice()) {
        return Err("not a little-endian ELF64 file".into());
    }
    let (shoff, shentsize, shnum) = (u64_at(0x28)?, u16_at(0x3a)? as usize, u16_at(0x3c)? as usize);
    let section = |i: usize| -> Result<(u32, usize, usize, usize, usize), String> {
        let h = shoff + i * shentsize;
        // sh_type, sh_offset, sh_size, sh_link, sh_info
        Ok((
            u32_at(h + 4)?,
            u64_at(h + 0x18)?,
            u64_at(h + 0x20)?,
            u32_at(h + 0x28)? as usize,
            u32_at(h + 0x2c)? as usize,
        ))
    };
    let cstr = |o: usize| -> Result<String, String> {
        let s = elf.get(o..).ok_or("truncated ELF")?;
        let n = s.iter().position(|&b| b == 0).ok_or("unterminated string")?;
        Ok(String::from_utf8_lossy(&s[..n]).into_owned())
    };
    let mut needs = Vec::new();
    for i in 0..shnum {
        let (kind, off, _, link, count) = section(i)?;
        if kind != 0x6fff_fffe {
            continue;
        }
        let strtab = section(link)?.1;
        let mut vn = off;
        for _ in 0..count {
            let (cnt, file, aux, next) =
                (u16_at(vn + 2)?, u32_at(vn + 4)?, u32_at(vn + 8)?, u32_at(vn + 12)?);
            let file = cstr(strtab + file as usize)?;
            let mut va = vn + aux as usize;
            for _ in 0..cnt {
                needs.push((file.clone(), cstr(strtab + u32_at(va + 8)? as usize)?));
                va += u32_at(va + 12)? as usize;
            }
            if next == 0 {
                break;
            }
            vn += next as usize;
        }
    }
    Ok(needs)
}

/// The build's timestamp (xs:dateTime, UTC): SOURCE_DATE_EPOCH, else HEAD's commit time.
fn generation_time(root: &Path) -> Option<String> {
    let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(s) => s.trim().parse::<i64>().ok()?,
        Err(_) => {
            let out =
                Command::new("git").args(["log", "-1", "--format=%ct"]).current_dir(root).output().ok()?;
            String::from_utf8(out.stdout).ok()?.trim().parse::<i64>().ok()?
        }
    };
    Some(utc_datetime(epoch))
}

/// Seconds since 1970 as `YYYY-MM-DDThh:mm:ssZ` (civil-from-days, proleptic Gregorian).
fn utc_datetime(epoch: i64) -> String {
    let (days, secs) = (epoch.div_euclid(86_400), epoch.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", secs / 3600, secs / 60 % 60, secs % 60)
}

/// The XML with `generationDateAndTime` after the root element's `generationTool` attribute.
fn stamp_generation_time(xml: &str, time: &str) -> Option<String> {
    let at = xml.find(" generationTool=\"")? + " generationTool=\"".len();
    let end = at + xml[at..].find('"')? + 1;
    Some(format!("{} generationDateAndTime=\"{time}\"{}", &xml[..end], &xml[end..]))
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
    // The shared libraries are stored, the rest deflated (FMI allows both methods): an importer
    // that unpacks the FMU for every instance then copies the binary instead of inflating it,
    // which halves the time to open one (some 5 ms to 2 ms).
    let deflated = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in files {
        let opts = if name.starts_with("binaries/") { stored } else { deflated };
        zip.start_file(name.as_str(), opts).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip {}: {e}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_datetime_matches_known_instants() {
        assert_eq!(utc_datetime(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_datetime(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_datetime(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn glibc_versions_order_numerically() {
        assert!(glibc_version("GLIBC_2.14") > glibc_version("GLIBC_2.3.4"));
        assert!(glibc_version("GLIBC_2.17") < glibc_version("GLIBC_2.35"));
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
        assert_eq!(glibc_version("GCC_3.0"), None);
    }

    #[test]
    fn version_needs_of_this_executable() {
        // fmu_build itself is a glibc-linked ELF on Linux: its needs name libc.so.6.
        if cfg!(target_os = "linux") {
            let exe = fs::read(std::env::current_exe().unwrap()).unwrap();
            let needs = version_needs(&exe).unwrap();
            assert!(needs.iter().any(|(f, v)| f == "libc.so.6" && v.starts_with("GLIBC_2.")), "{needs:?}");
        }
        assert!(version_needs(b"not an ELF").is_err());
    }

    #[test]
    fn stamp_goes_after_generation_tool() {
        let xml = r#"<fmiModelDescription a="1" generationTool="x 1" b="2">"#;
        assert_eq!(
            stamp_generation_time(xml, "T").unwrap(),
            r#"<fmiModelDescription a="1" generationTool="x 1" generationDateAndTime="T" b="2">"#
        );
    }
}
