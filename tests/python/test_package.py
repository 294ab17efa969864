"""The Python package python/ (lorentz_formation) as a user gets it: the wheel that
scripts/build_wheel.sh builds, installed into a fresh venv (the `pkg` fixture, conftest.py),
and run from a temporary folder with nothing of the checkout on PATH or PYTHONPATH."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest

SCENARIO = "paper2_sec42_hybrid4_elliptic"
SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_wheel_holds_binary_fmus_scenarios(pkg):
    names = zipfile.ZipFile(pkg.wheel).namelist()
    assert any(n.endswith(".data/scripts/lorentz-formation") for n in names), names
    for fmu in ("FormationPlant.fmu", "HybridLqrController.fmu"):
        assert f"lorentz_formation/fmus/{fmu}" in names
    packaged = {Path(n).name for n in names if n.startswith("lorentz_formation/scenarios/")}
    assert packaged == {p.name for p in SCENARIOS.glob("*.toml")}
    for mod in ("__init__", "__main__", "cli", "case", "sweep", "report", "resources"):
        assert f"lorentz_formation/{mod}.py" in names
    # No Rust sources or build leftovers in the wheel.
    assert not [n for n in names if n.endswith((".rs", "Cargo.toml"))]


def info(pkg, cwd) -> dict:
    return json.loads(pkg.run(["python", "-m", "lorentz_formation", "info", "--json"], cwd=cwd).stdout)


def test_installed_package_finds_its_parts(pkg, tmp_path):
    i = info(pkg, tmp_path)
    assert Path(i["binary"]) == pkg.binary
    site = pkg.venv / "lib"
    assert site in Path(i["fmu_dir"]).parents and (Path(i["fmu_dir"]) / "FormationPlant.fmu").is_file()
    assert site in Path(i["scenario_dir"]).parents
    assert set(i["scenarios"]) == {p.stem for p in SCENARIOS.glob("*.toml")}
    text = pkg.run(["python", "-m", "lorentz_formation", "info"], cwd=tmp_path).stdout
    assert "MISSING" not in text and f"  {SCENARIO}" in text.splitlines()


def test_run_packaged_scenario_from_the_wheel(pkg, tmp_path):
    """A closed-loop case by the name of a packaged scenario, with a --set override: the results
    equal the installed binary's own on the packaged files (no checkout involved in either)."""
    case = tmp_path / "case"
    pkg.run(["python", "-m", "lorentz_formation", "run", SCENARIO, "--orbits", "1", "--out", case,
             "--set", "controller.R_pco=1500", "--no-plots", "--quiet"], cwd=tmp_path)
    m = json.loads((case / "metrics.json").read_text())
    p = json.loads((case / "parameters.json").read_text())
    assert p["controller"]["R_pco"] == 1500.0
    assert m["impulses"] > 0 and m["rms_position"] > 0
    assert (case / "trajectory.csv").is_file() and (case / "trajectory.parquet").is_file()
    import pyarrow.parquet as pq

    traj = pq.read_table(case / "trajectory.parquet")
    assert traj.column_names[:4] == ["t", "rho_x", "rho_y", "rho_z"] and traj.num_rows > 2

    i = info(pkg, tmp_path)
    direct = tmp_path / "direct"
    pkg.run([pkg.binary, "--scenario", Path(i["scenario_dir"]) / f"{SCENARIO}.toml", "--fmu-dir", i["fmu_dir"],
             "--orbits", "1", "--out", direct, "--set", "controller.R_pco=1500", "--no-plots",
             "--quiet", "--no-trajectory"], cwd=tmp_path)
    assert json.loads((direct / "metrics.json").read_text()) == m


def test_clear_errors(pkg, tmp_path):
    p = pkg.run(["python", "-m", "lorentz_formation", "run", "no_such_scenario"], cwd=tmp_path, check=False)
    assert p.returncode == 2
    assert "neither a file nor a packaged scenario" in p.stderr and SCENARIO in p.stderr
    # A scenario without [dispersions] is no Monte Carlo sweep.
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", SCENARIO, "--runs", "2",
                 "--out", tmp_path / "mc"], cwd=tmp_path, check=False)
    assert p.returncode == 2 and "no [dispersions] table" in p.stderr
    # The binary's own failure comes through with its exit status and message.
    p = pkg.run(["python", "-m", "lorentz_formation", "run", SCENARIO, "--orbits", "1", "--out",
                 tmp_path / "bad", "--set", "plant.no_such_parameter=1", "--quiet", "--no-plots"],
                cwd=tmp_path, check=False)
    assert p.returncode != 0 and "formation: " in p.stderr


def test_sweep_a_packaged_scenario_by_name(pkg, tmp_path):
    """A packaged scenario with a [dispersions] table sweeps by its name alone (2 short runs),
    keeping the trajectories as Parquet."""
    import tomllib

    i = info(pkg, tmp_path)
    dispersed = [name for name in i["scenarios"]
                 if "dispersions" in tomllib.loads((Path(i["scenario_dir"]) / f"{name}.toml").read_text())]
    assert dispersed, "no packaged scenario has a [dispersions] table"
    out = tmp_path / "mc"
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", dispersed[0], "--runs", "2", "--orbits", "1",
                 "--workers", "2", "--out", out, "--trajectories", "--output-every", "60"], cwd=tmp_path)
    assert "2 runs: 2 ok, 0 failed" in p.stdout, p.stdout + p.stderr
    import pyarrow.parquet as pq

    table = pq.read_table(out / "runs.parquet").to_pylist()
    assert [r["run"] for r in table] == [0, 1] and table[0]["rms_position"] != table[1]["rms_position"]
    for k, row in enumerate(table):
        run = out / "runs" / f"run_{k}"
        assert not (run / "trajectory.csv").exists()
        traj = pq.read_table(run / "trajectory.parquet")
        assert traj.column_names == ["t", "rho_x", "rho_y", "rho_z", "rhodot_x", "rhodot_y", "rhodot_z",
                                     "e_x", "e_y", "e_z", "e_vx", "e_vy", "e_vz", "q_m", "f_ct"]
        t = traj.column("t").to_pylist()
        assert t[0] == 0.0 and t[1] == pytest.approx(60.0, abs=1e-6) and t[-1] == pytest.approx(row["horizon"], abs=1e-6)
