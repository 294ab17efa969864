//! The `lorentz-formation` binary as a user runs it: streamed, decimated output whose metrics do
//! not depend on the output rate; Monte Carlo runs that depend on (seed, run) only; a dispersed
//! value the FMU refuses fails with the FMU's message.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use lorentz_master::checkout::{package_fmus, root};

/// FMI 2.0 FMUs packaged once into a private folder.
fn fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| package_fmus(env!("CARGO"), "test-fmus-cli").unwrap().join("fmi2"))
}

/// Runs the binary on `scenario` into a fresh folder `tag`; returns the folder and the output.
fn master(scenario: &Path, tag: &str, extra: &[&str]) -> (PathBuf, std::process::Output) {
    let out = std::env::temp_dir().join(format!("lorentz-cli-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_lorentz-formation"))
        .arg("--scenario")
        .arg(scenario)
        .arg("--fmu-dir")
        .arg(fmus())
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--no-plots"])
        .args(extra)
        .output()
        .expect("run lorentz-formation");
    (out, o)
}

fn sec42() -> PathBuf {
    root().join("scenarios").join("paper2_sec42_hybrid4_elliptic.toml")
}

fn csv_times(dir: &Path) -> Vec<f64> {
    std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn decimated_output_keeps_the_metrics() {
    let (full, a) = master(&sec42(), "full", &["--orbits", "0.3", "--output-every", "0"]);
    let (thin, b) = master(&sec42(), "thin", &["--orbits", "0.3", "--output-every", "25"]);
    assert!(a.status.success() && b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    // Metrics are computed online at every communication point, whatever is written.
    let m = |d: &Path| std::fs::read_to_string(d.join("metrics.json")).unwrap();
    assert_eq!(m(&full), m(&thin));
    let (tf, tt) = (csv_times(&full), csv_times(&thin));
    let stop = *tf.last().unwrap();
    assert!(tf.len() > 17_000, "{} rows at 0.1 s", tf.len());
    // One row per 25 s from 0 (the first row at or after each multiple), and the horizon.
    assert_eq!(tt.len(), (stop / 25.0).ceil() as usize + 1, "{tt:?}");
    assert_eq!(*tt.last().unwrap(), stop);
    for (k, t) in tt[..tt.len() - 1].iter().enumerate() {
        assert!((t - 25.0 * k as f64).abs() < 0.1 + 1e-6, "row {k} at {t}");
    }
    // The kept rows are the full output's rows at those times, byte for byte.
    let lines = |d: &Path| std::fs::read_to_string(d.join("trajectory.csv")).unwrap();
    let all = lines(&full);
    for l in lines(&thin).lines() {
        assert!(all.lines().any(|x| x == l), "row {l} not in the full output");
    }
    let _ = std::fs::remove_dir_all(full);
    let _ = std::fs::remove_dir_all(thin);
}

/// The Monte Carlo scenario with `extra` lines appended to its dispersions.
fn mc_scenario(tag: &str, extra: &str) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join("scenarios").join("montecarlo_sec42_hybrid4_elliptic.toml"))
            .unwrap();
    let path = std::env::temp_dir().join(format!("lorentz-cli-{}-{tag}.toml", std::process::id()));
    std::fs::write(&path, format!("{text}{extra}")).unwrap();
    path
}

#[test]
fn a_run_is_a_function_of_seed_and_index() {
    let sc = mc_scenario(
        "mc",
        "\"controller.R_ct\" = { dist = \"uniform\", low = -0.1, high = 0.1, mode = \"scale\" }\n",
    );
    let run = |k: &str, tag: &str| master(&sc, tag, &["--orbits", "0.2", "--run", k, "--no-trajectory"]);
    let ((d1, a), (d2, b), (d3, c)) = (run("5", "r5a"), run("5", "r5b"), run("6", "r6"));
    for o in [&a, &b, &c] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&d1, "metrics.json"), read(&d2, "metrics.json"));
    assert_ne!(read(&d1, "metrics.json"), read(&d3, "metrics.json"));
    let p: serde_json::Value = serde_json::from_str(&read(&d1, "parameters.json")).unwrap();
    let dispersed = p["dispersed"].as_object().unwrap();
    assert_eq!(dispersed.len(), 10, "{dispersed:?}");
    let r_ct = dispersed["controller.R_ct"].as_f64().unwrap();
    assert!((r_ct / 1e10 - 1.0).abs() <= 0.1 && p["controller"]["R_ct"].as_f64() == Some(r_ct), "{p}");
    // The values dispersed are the ones the FMUs got.
    let g = dispersed["shared.greenwich_angle0"].as_f64().unwrap();
    assert_eq!(p["plant"]["greenwich_angle0"].as_f64(), Some(g));
    assert_eq!(p["controller"]["greenwich_angle0"].as_f64(), Some(g));
    assert!((0.0..std::f64::consts::TAU).contains(&g));
    let b0 = dispersed["plant.B0"].as_f64().unwrap();
    assert!((b0 / 3.0696e-5 - 1.0).abs() <= 0.05 + 1e-12, "B0 {b0} (nominal 30696 nT, +-5 %)");
    assert_eq!(p["deputy_offset"][0].as_f64(), dispersed["deputy_offset.x"].as_f64());
    assert_eq!((p["run"].as_u64(), p["seed"].as_u64()), (Some(5), Some(20_261_218)));
    for d in [d1, d2, d3] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_refused_dispersed_value_fails_with_the_fmu_message() {
    let sc = mc_scenario(
        "bad",
        "\"plant.chief_e\" = { dist = \"uniform\", low = 1.0, high = 1.5, mode = \"set\" }\n",
    );
    let (dir, o) = master(&sc, "bad", &["--orbits", "0.2", "--run", "0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("chief_e") && err.contains("not an ellipse"), "{err}");
    // What the failed run was given is on record.
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("parameters.json")).unwrap()).unwrap();
    let e = p["dispersed"]["plant.chief_e"].as_f64().unwrap();
    assert!((1.0..1.5).contains(&e) && p["plant"]["chief_e"].as_f64() == Some(e), "{p}");
    assert_eq!(p["complete"].as_bool(), Some(false));
    assert!(!dir.join("metrics.json").exists());
    let _ = std::fs::remove_dir_all(dir);
}
