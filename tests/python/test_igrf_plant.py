"""The plant FMU with IGRF-14 and an absolute epoch (field_model = 1, start_epoch_jd), through
fmpy (FMI 2.0 co-simulation):

* its trajectory equals the Rust core's (`examples/core_propagate.rs`, the same model without the
  C ABI) on the same grid, and differs from the dipole plant's by far more than the tolerance;
* its field output B_* at the deputy equals an independent evaluation: ppigrf 2.1.0 (IAGA V-MOD's
  pure-Python IGRF, its own coefficient file and Legendre code) in geocentric spherical
  components at the deputy's Earth-fixed position, turned into ECI by the IAU 2000 Earth rotation
  angle of pyerfa (`erfa.era00`, the SOFA C library).

Dates: the plant takes the IGRF coefficients of the start epoch's decimal year (2026.0 at
2026-01-01T00:00:00 UTC, weight 0.2 between the 2025.0 model and 2030.0) and holds them over the
run. ppigrf interpolates linearly in elapsed time between 1 January datetimes instead (see
test_igrf.py), so it is handed the datetime with the same weight, 2025-01-01 + 0.2 (2030-01-01 -
2025-01-01) = 2026-01-01T04:48; the calendar decimal year itself is tested in test_epoch.py.
"""

from __future__ import annotations

import datetime as dt

import erfa
import fmpy
import numpy as np
import ppigrf
import pytest

from helpers import RHO, max_abs_dev

JD_2026 = 2461041.5            # 2026-01-01T00:00:00 UTC
Q_M = 1e-3                     # constant specific charge [C/kg]
STEP = 10.0                    # communication step [s]
STOP = 12000.0                 # about two orbits [s]
TOL = 1e-6                     # [m]
REL_TOL = 1e-6                 # field, relative to |B|
IGRF = {"field_model": 1, "start_epoch_jd": JD_2026}
R_C = ("r_c_x", "r_c_y", "r_c_z")
R_D = ("r_d_x", "r_d_y", "r_d_z")
B = ("B_x", "B_y", "B_z")


def test_fmpy_igrf_plant_matches_core(plant_fmu, core):
    sets = {**IGRF, "q_m": Q_M}
    res = fmpy.simulate_fmu(plant_fmu, start_values=sets, stop_time=STOP, step_size=STEP,
                            output_interval=STEP, output=[*RHO, *R_C])
    ref = core(STEP, STOP, sets, outputs=(*RHO, *R_C))
    n = int(round(STOP / STEP)) + 1
    assert len(res) == n and len(ref) == n
    dev = max_abs_dev(res, ref, (*RHO, *R_C))
    print(f"\nIGRF-14 plant, fmpy vs Rust core over {n} points: max |dev| = {dev:.3e} m")
    assert dev <= TOL, dev
    # Meaningful: the IGRF field moves the deputy far from the dipole plant's path.
    dipole = core(STEP, STOP, {"q_m": Q_M}, outputs=(*RHO, *R_C))
    effect = max_abs_dev(ref, dipole, RHO)
    print(f"IGRF-14 (2026) vs the default DGRF 1975 dipole at q_m = {Q_M} C/kg: {effect:.3e} m")
    assert effect > 1.0


def ppigrf_eci(r_eci_m: np.ndarray, t: float, degree: int) -> np.ndarray:
    """IGRF-14 [nT] at an ECI position t seconds after 2026-01-01T00:00 UTC, from ppigrf and ERFA."""
    theta = erfa.era00(JD_2026, t / 86400.0)
    c, s = np.cos(theta), np.sin(theta)
    x, y, z = c * r_eci_m[0] + s * r_eci_m[1], -s * r_eci_m[0] + c * r_eci_m[1], r_eci_m[2]
    r = np.sqrt(x * x + y * y + z * z)
    colat, lon = np.arccos(z / r), np.arctan2(y, x)
    date = dt.datetime(2025, 1, 1) + 0.2 * (dt.datetime(2030, 1, 1) - dt.datetime(2025, 1, 1))
    br, bt, bp = (v.item() for v in ppigrf.igrf_gc(r / 1e3, np.degrees(colat), np.degrees(lon), date,
                                                  max_degree=degree))
    st, ct, sp, cp = np.sin(colat), np.cos(colat), np.sin(lon), np.cos(lon)
    b_ef = np.array([br * st * cp + bt * ct * cp - bp * sp,
                     br * st * sp + bt * ct * sp + bp * cp,
                     br * ct - bt * st])
    return np.array([c * b_ef[0] - s * b_ef[1], s * b_ef[0] + c * b_ef[1], b_ef[2]])


@pytest.mark.parametrize("degree,chief", [(13, {}), (13, {"chief_i": 1.2, "chief_M0": 2.0}),
                                          (1, {"chief_i": 0.7})])
def test_field_output_matches_ppigrf_rotated_by_erfa_era(plant_fmu, degree, chief):
    sets = {**IGRF, "igrf_degree": degree, **chief}
    res = fmpy.simulate_fmu(plant_fmu, start_values=sets, stop_time=6000.0, step_size=600.0,
                            output_interval=600.0, output=[*R_D, *B])
    worst = 0.0
    for row in res:
        ours = 1e9 * np.array([row[n] for n in B])
        ref = ppigrf_eci(np.array([row[n] for n in R_D]), float(row["time"]), degree)
        rel = np.max(np.abs(ours - ref)) / np.linalg.norm(ref)
        if row["time"] == 0.0:
            print(f"\ndegree {degree} {chief}: B(t=0) = {ours} nT, ppigrf {ref} nT, rel {rel:.2e}")
        worst = max(worst, rel)
    print(f"degree {degree} {chief}: max |dB_i|/|B| over {len(res)} points = {worst:.3e}")
    assert worst <= REL_TOL
