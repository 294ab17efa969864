"""The Rust master's CCSDS OEM 2.0 output (`lorentz-formation --oem`), read back with an
independent parser: the PyPI `oem` package (KVN reader, epochs as astropy Times).

The OEM files must hold exactly the trajectory.csv rows: epoch = start + t (the CSV prints t with
6 decimals, the OEM epochs carry nanoseconds), states = the CSV's r_c, v_c (chief) and r_d, v_d
(deputy) ECI columns in km and km/s. The CSV prints every f64 in its shortest round-trip form and
the OEM with 17 significant digits, so the parsed km value equals the CSV's metres / 1000 exactly.

Scenario: paper2_sec42_hybrid4_elliptic with orbits = 0.2 (a temporary copy).
"""

from __future__ import annotations

import re
import subprocess
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
from astropy.time import Time
from oem import OrbitEphemerisMessage

import helpers

SCENARIO = helpers.ROOT / "scenarios" / "paper2_sec42_hybrid4_elliptic.toml"
ORBITS = 0.2
EPOCH = "2026-01-01T00:00:00"
#: 2026-01-01T00:00:00 UTC as a Julian date.
EPOCH_JD = 2461041.5
#: |epoch - (start + t_csv)| allowed [s]: half the CSV's last printed digit of t, plus rounding.
EPOCH_TOL = 0.5e-6 + 1e-9

ECI = {
    "chief": [f"{b}_{a}" for b in ("r_c", "v_c") for a in "xyz"],
    "deputy": [f"{b}_{a}" for b in ("r_d", "v_d") for a in "xyz"],
}


def scenario_copy(dir_: Path, plant_extra: str = "") -> Path:
    """The scenario with orbits = ORBITS and, optionally, lines added to its [plant] table."""
    text, n = re.subn(r"(?m)^orbits\s*=.*$", f"orbits = {ORBITS!r}", SCENARIO.read_text())
    assert n == 1
    if plant_extra:
        text, n = re.subn(r"(?m)^\[plant\]\s*$", f"[plant]\n{plant_extra}", text)
        assert n == 1
    path = Path(dir_) / SCENARIO.name
    path.write_text(text)
    assert tomllib.loads(text)["orbits"] == ORBITS
    return path


def master(exe: Path, scenario: Path, fmus: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(exe), "--scenario", str(scenario), "--fmu-dir", str(fmus), "--out", str(out),
         "--quiet", "--no-plots", "--output-every", "0", *extra],
        cwd=helpers.ROOT, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def oem_run(formation_exe, fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("oem_run")
    out = d / "out"
    p = master(formation_exe, scenario_copy(d), fmu_dir / "fmi2", out, "--oem", "--epoch", EPOCH)
    assert p.returncode == 0, p.stderr
    csv = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True, dtype=float)
    return out, csv


def read_oem(path: Path):
    o = OrbitEphemerisMessage.open(str(path))
    assert len(o.segments) == 1
    return o, o.segments[0]


@pytest.mark.parametrize("obj", ["chief", "deputy"])
def test_oem_matches_csv(oem_run, obj):
    """Header and metadata as stated; epochs = start + the CSV's t; states = the CSV's ECI
    columns in km, km/s."""
    out, csv = oem_run
    path = out / f"{obj}.oem"
    text = path.read_text()
    assert text.startswith("CCSDS_OEM_VERS = 2.0\n")
    o, seg = read_oem(path)
    assert o.version == "2.0"
    assert o.header["ORIGINATOR"] == "LORENTZ_FORMATION"
    md = seg.metadata
    assert md["OBJECT_NAME"] == obj.upper()
    assert md["CENTER_NAME"] == "EARTH"
    assert md["REF_FRAME"] == "GCRF"
    assert md["TIME_SYSTEM"] == "UTC"
    # The frame's approximation is stated in the COMMENT lines.
    comments = " ".join(line[len("COMMENT"):].strip() for line in text.splitlines()
                        if line.startswith("COMMENT"))
    for phrase in ("GCRF", "Earth rotation angle", "precession-nutation", "polar motion"):
        assert phrase in comments, phrase

    states = list(seg.states)
    t = csv["t"]
    assert len(states) == len(t) > 1000
    start = Time(EPOCH, format="isot", scale="utc")
    epochs = Time([s.epoch for s in states])
    dt = (epochs - start).sec
    assert np.max(np.abs(dt - t)) <= EPOCH_TOL
    assert np.all(np.diff(dt) > 0)
    # START_TIME / STOP_TIME are the first and last epochs (the reader keeps microseconds).
    assert abs((md["START_TIME"] - epochs[0]).sec) < 1e-6
    assert abs((md["STOP_TIME"] - epochs[-1]).sec) < 1e-6
    assert abs((md["STOP_TIME"] - start).sec - t[-1]) < 1e-6 + EPOCH_TOL

    got = np.array([np.hstack((s.position, s.velocity)) for s in states])
    want = np.column_stack([csv[c] for c in ECI[obj]]) / 1000.0  # m -> km, m/s -> km/s
    assert got.shape == want.shape
    # Same f64s: 17 significant digits in the OEM, shortest round-trip form in the CSV.
    assert np.array_equal(got, want), np.max(np.abs(got - want))
    # Plausible orbit: |r| about the chief's semi-major axis in km, |v| in km/s.
    a_km = tomllib.loads(SCENARIO.read_text())["plant"]["chief_a"] / 1000.0
    r = np.linalg.norm(got[:, :3], axis=1)
    v = np.linalg.norm(got[:, 3:], axis=1)
    assert np.all((r > 0.5 * a_km) & (r < 2.0 * a_km))
    assert np.all((v > 1.0) & (v < 12.0))


def test_csv_without_oem_keeps_its_columns(formation_exe, fmu_dir, tmp_path):
    """Without --oem the CSV has the columns of fmpy_master.py's (no ECI columns), and no OEM."""
    out = tmp_path / "out"
    p = master(formation_exe, scenario_copy(tmp_path), fmu_dir / "fmi2", out)
    assert p.returncode == 0, p.stderr
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,rho_x,rho_y,rho_z,rhodot_x,rhodot_y,rhodot_z,e_x,e_y,e_z,e_vx,e_vy,e_vz,q_m,f_ct"
    assert not list(out.glob("*.oem"))


def test_oem_without_epoch_is_refused(formation_exe, fmu_dir, tmp_path):
    """--oem with neither --epoch nor plant.start_epoch_jd: refused before the run, clearly."""
    out = tmp_path / "out"
    p = master(formation_exe, scenario_copy(tmp_path), fmu_dir / "fmi2", out, "--oem")
    assert p.returncode != 0
    assert "--oem needs an absolute start epoch" in p.stderr
    assert "--epoch" in p.stderr and "start_epoch_jd" in p.stderr
    assert not out.exists()


def test_epoch_without_oem_is_refused(formation_exe, fmu_dir, tmp_path):
    """--epoch only labels the OEM files: alone it is a usage error."""
    p = master(formation_exe, scenario_copy(tmp_path), fmu_dir / "fmi2", tmp_path / "out",
               "--epoch", EPOCH)
    assert p.returncode != 0
    assert "--oem" in p.stderr


def test_epoch_contradicting_the_scenario_is_refused(formation_exe, fmu_dir, tmp_path):
    """The scenario's plant.start_epoch_jd is read from its [plant] table (whether or not the FMU
    has the parameter): an --epoch a day off is refused before the run."""
    out = tmp_path / "out"
    sc = scenario_copy(tmp_path, f"start_epoch_jd = {EPOCH_JD + 1.0!r}")
    p = master(formation_exe, sc, fmu_dir / "fmi2", out, "--oem", "--epoch", EPOCH)
    assert p.returncode != 0
    assert "start_epoch_jd" in p.stderr and "86400" in p.stderr
    assert not out.exists()


def plant_has_start_epoch(fmu_dir: Path) -> bool:
    with zipfile.ZipFile(fmu_dir / "fmi2" / "FormationPlant.fmu") as z:
        return 'name="start_epoch_jd"' in z.read("modelDescription.xml").decode()


def test_oem_epoch_from_scenario(formation_exe, fmu_dir, tmp_path):
    """Without --epoch the OEM starts at the scenario's plant.start_epoch_jd (needs a plant FMU
    with that parameter)."""
    if not plant_has_start_epoch(fmu_dir):
        pytest.skip("this FormationPlant.fmu has no start_epoch_jd parameter yet")
    out = tmp_path / "out"
    sc = scenario_copy(tmp_path, f"start_epoch_jd = {EPOCH_JD!r}")
    p = master(formation_exe, sc, fmu_dir / "fmi2", out, "--oem")
    assert p.returncode == 0, p.stderr
    _, seg = read_oem(out / "chief.oem")
    start = Time(EPOCH_JD, format="jd", scale="utc")
    assert abs((next(iter(seg.states)).epoch - start).sec) < 1e-4  # a JD in an f64 resolves ~40 us
    assert abs((seg.metadata["START_TIME"] - start).sec) < 1e-4
