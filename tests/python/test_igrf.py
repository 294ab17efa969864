"""IGRF-14 of `src/astro/igrf.rs` against an independent implementation, ppigrf 2.1.0 (IAGA
V-MOD's pure-Python IGRF, its own coefficient file IGRF14.shc and its own Legendre code).

The Rust side is `examples/igrf_eval.rs` (stdin `year r_m colat_rad lon_rad`, stdout
`B_r B_theta B_phi` in nT). ppigrf's geocentric entry point `igrf_gc(r_km, theta_deg, phi_deg,
date)` returns (B_r, B_theta, B_phi) in nT with the same sign conventions (up, south, east).

Dates: ppigrf interpolates the coefficients linearly in elapsed time between the models'
1 January datetimes (pandas `interpolate(method="time")`; 2025-2030 through its 2030.0 column,
2025.0 + 5 SV), while the IGRF programs and ours interpolate linearly in the decimal year. The two
weights differ by up to about a day in five years, which is up to 5e-6 of |B| at these points,
more than the tolerance. So each random datetime D is handed to ppigrf as it is and to the Rust
side as the decimal year with the same interpolation weight, Y0 + 5 (D - Y0-01-01) /
((Y0+5)-01-01 - Y0-01-01). What is compared is the coefficient interpolation and the field
synthesis; the calendar decimal year is tested in test_epoch.py.
"""

from __future__ import annotations

import datetime as dt
import shutil
import subprocess

import numpy as np
import ppigrf
import pytest

import helpers

EXE = helpers.TARGET_DIR / "release" / "examples" / "igrf_eval"
N_POINTS = 200
REL_TOL = 1e-6          # per component, relative to |B|


@pytest.fixture(scope="module")
def igrf_exe():
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "build", "--release", "--example", "igrf_eval"])
    assert EXE.is_file()
    return EXE


def rust_field(exe, rows, degree=13):
    """B_r, B_theta, B_phi [nT] from the Rust example, one row per (year, r_m, colat, lon)."""
    text = "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows)
    out = subprocess.run([str(exe), str(degree)], input=text, capture_output=True, text=True,
                         check=True, timeout=120).stdout
    return out.splitlines()


def equivalent_year(d: dt.datetime) -> float:
    """The decimal year whose linear-in-year weight equals ppigrf's linear-in-time weight."""
    y0 = 1900 + 5 * ((d.year - 1900) // 5)
    a, b = dt.datetime(y0, 1, 1), dt.datetime(y0 + 5, 1, 1)
    return y0 + 5.0 * ((d - a) / (b - a))


def random_points(seed=2025):
    rng = np.random.default_rng(seed)
    r_km = rng.uniform(6500.0, 13000.0, N_POINTS)
    colat = np.degrees(np.arccos(rng.uniform(-1.0, 1.0, N_POINTS)))
    # 40 points next to the poles: 1e-6 deg to 1 deg from the axis (ppigrf divides by sin theta,
    # so not on it), 20 at each pole.
    near = 10.0 ** rng.uniform(-6.0, 0.0, 40)
    colat[:20] = near[:20]
    colat[20:40] = 180.0 - near[20:]
    lon = rng.uniform(0.0, 360.0, N_POINTS)
    t0, t1 = dt.datetime(1975, 1, 1), dt.datetime(2029, 12, 31, 23, 59, 59)
    span = int((t1 - t0).total_seconds())
    dates = [t0 + dt.timedelta(seconds=int(s)) for s in rng.integers(0, span, N_POINTS)]
    return r_km, colat, lon, dates


def reference(r_km, colat, lon, date, degree=13):
    br, bt, bp = ppigrf.igrf_gc(r_km, colat, lon, date, max_degree=degree)
    return np.array([br.item(), bt.item(), bp.item()])


@pytest.mark.parametrize("degree", [13, 1])
def test_field_matches_ppigrf(igrf_exe, degree):
    r_km, colat, lon, dates = random_points()
    rows = [(equivalent_year(d), r * 1e3, np.radians(c), np.radians(l))
            for r, c, l, d in zip(r_km, colat, lon, dates)]
    lines = rust_field(igrf_exe, rows, degree)
    assert len(lines) == N_POINTS
    worst, worst_at, worst_pole = 0.0, None, 0.0
    for i, line in enumerate(lines):
        assert not line.startswith("ERR"), (rows[i], line)
        ours = np.array([float(x) for x in line.split()])
        ref = reference(r_km[i], colat[i], lon[i], dates[i], degree)
        rel = np.max(np.abs(ours - ref)) / np.linalg.norm(ref)
        if i < 40:
            worst_pole = max(worst_pole, rel)
        if rel > worst:
            worst, worst_at = rel, (dates[i], r_km[i], colat[i], lon[i], ours, ref)
    print(f"\nIGRF-14 degree {degree} vs ppigrf at {N_POINTS} points: "
          f"max |dB_i|/|B| = {worst:.3e} at {worst_at[:4]}; within 1 deg of a pole {worst_pole:.3e}")
    assert worst <= REL_TOL, worst_at


def test_model_epochs_match_ppigrf_exactly(igrf_exe):
    """At 1 January of model years both sides use the table values with no interpolation."""
    rows, refs = [], []
    for year in (1975, 1990, 2000, 2015, 2020, 2025):
        rows.append((float(year), 7.0e6, 0.7, 2.0))
        refs.append(reference(7000.0, np.degrees(0.7), np.degrees(2.0), dt.datetime(year, 1, 1)))
    for line, ref in zip(rust_field(igrf_exe, rows), refs):
        ours = np.array([float(x) for x in line.split()])
        assert np.max(np.abs(ours - ref)) <= 1e-9 * np.linalg.norm(ref), (ours, ref)


def test_dates_outside_validity_are_refused(igrf_exe):
    lines = rust_field(igrf_exe, [(1899.9, 7e6, 1.0, 1.0), (2030.1, 7e6, 1.0, 1.0), (2030.0, 7e6, 1.0, 1.0)])
    assert lines[0].startswith("ERR") and "1900.0" in lines[0]
    assert lines[1].startswith("ERR")
    assert not lines[2].startswith("ERR")
