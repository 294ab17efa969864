"""Start epoch, Earth rotation angle and decimal year of `src/astro/epoch.rs` against ERFA
(pyerfa 2.0.1.5, the C library of the IAU SOFA algorithms) and Python's own calendar.

The Rust side is `examples/epoch_eval.rs` (stdin `t_seconds EPOCH`, stdout
`jd_utc era_rad decimal_year` at start + t). The reference takes UT1 = UTC as the Rust side does
and counts t on the UTC day count (no leap seconds): JD(UT1) = 2451545 + (D - 2000-01-01T12:00)
in days, ERA = erfa.era00(2451545.0, that difference).
"""

from __future__ import annotations

import datetime as dt
import math
import shutil
import subprocess

import erfa
import numpy as np
import pytest

import helpers

EXE = helpers.TARGET_DIR / "release" / "examples" / "epoch_eval"
J2000 = dt.datetime(2000, 1, 1, 12)
DAY = dt.timedelta(days=1)


@pytest.fixture(scope="module")
def epoch_exe():
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "build", "--release", "--example", "epoch_eval"])
    assert EXE.is_file()
    return EXE


def run_rust(exe, rows):
    text = "".join(f"{t!r} {s}\n" for t, s in rows)
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True,
                         timeout=60).stdout
    return out.splitlines()


def decimal_year(d: dt.datetime) -> float:
    a, b = dt.datetime(d.year, 1, 1), dt.datetime(d.year + 1, 1, 1)
    return d.year + (d - a) / (b - a)


def angle_diff(a, b):
    return abs((a - b + math.pi) % (2.0 * math.pi) - math.pi)


def test_against_erfa_at_random_epochs(epoch_exe):
    rng = np.random.default_rng(14)
    t0 = dt.datetime(1975, 1, 1)
    rows, starts = [], []
    for k in range(200):
        start = t0 + dt.timedelta(microseconds=int(rng.integers(0, 55 * 365 * 86_400 * 10**6)))
        t = float(rng.uniform(-1e5, 1e6))
        if k % 2:
            # ISO 8601, microseconds, with a Z, an offset or nothing.
            zone = ["Z", "", "+05:30"][k % 3]
            local = start + (dt.timedelta(hours=5, minutes=30) if zone == "+05:30" else dt.timedelta())
            rows.append((t, local.strftime("%Y-%m-%dT%H:%M:%S.%f") + zone))
        else:
            jd = 2451545.0 + (start - J2000) / DAY
            rows.append((t, f"JD {jd!r}"))
            start = J2000 + dt.timedelta(days=jd - 2451545.0)
        starts.append(start)
    lines = run_rust(epoch_exe, rows)
    assert len(lines) == len(rows)
    worst_era = worst_year = worst_jd = 0.0
    for (t, text), start, line in zip(rows, starts, lines):
        assert not line.startswith("ERR"), (text, line)
        jd, era, year = (float(x) for x in line.split())
        d = start + dt.timedelta(seconds=t)
        du = (d - J2000) / DAY
        worst_era = max(worst_era, angle_diff(era, float(erfa.era00(2451545.0, du))))
        worst_year = max(worst_year, abs(year - decimal_year(d)))
        worst_jd = max(worst_jd, abs(jd - (2451545.0 + du)))
    print(f"\nERA vs erfa.era00: max {worst_era:.2e} rad; decimal year: {worst_year:.2e} yr; "
          f"JD: {worst_jd:.2e} d")
    # 1e-9 rad is 14 us of rotation: the microsecond rounding of Python's timedelta.
    assert worst_era < 1e-9
    assert worst_year < 1e-10
    assert worst_jd < 1e-8


def test_sofa_published_value(epoch_exe):
    """SOFA's test of iauEra00: MJD 54388.0 (2007-10-15T00:00 UT1) gives 0.4022837240028158102."""
    lines = run_rust(epoch_exe, [(0.0, "2007-10-15T00:00:00Z"), (86400.0, "2007-10-14")])
    for line in lines:
        assert abs(float(line.split()[1]) - 0.4022837240028158102) < 1e-12
    assert abs(float(erfa.era00(2400000.5, 54388.0)) - 0.4022837240028158102) < 1e-12


def test_bad_epochs_are_refused(epoch_exe):
    lines = run_rust(epoch_exe, [(0.0, "2025-02-30T00:00:00Z"), (0.0, "tomorrow"), (0.0, "JD nan")])
    assert all(line.startswith("ERR") for line in lines), lines
