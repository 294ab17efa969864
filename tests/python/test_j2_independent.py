"""One orbit under two-body + J2 through the FMU against an independent Python integrator.

The reference is written here from paper 2, eq. 8, without any project code:
    f_J2 = 3 mu J2 Re^2 / (2 r^5) [ (5 z^2 / r^2 - 1) r - 2 z e3 ]
integrated with scipy's DOP853 for the chief and the deputy separately, started from the FMU's own
initial ECI states (outputs at t = 0).
"""

from __future__ import annotations

import math

import fmpy
import numpy as np
from scipy.integrate import solve_ivp

MU = 3.986e14       # [m^3/s^2]
RE = 6.378e6        # [m]
J2 = 1.083e-3       # [-]
TOL = 0.01          # [m], position after one orbit
AXES = ("x", "y", "z")


def accel(r: np.ndarray, j2: float = J2) -> np.ndarray:
    rn2 = r @ r
    rn = math.sqrt(rn2)
    a = -MU / (rn2 * rn) * r
    z = r[2]
    k = 3.0 * MU * j2 * RE**2 / (2.0 * rn**5)
    f = k * ((5.0 * z * z / rn2 - 1.0) * r - 2.0 * z * np.array([0.0, 0.0, 1.0]))
    return a + f


def propagate(r0, v0, t_end, j2=J2):
    def rhs(_t, y):
        return np.concatenate([y[3:], accel(y[:3], j2)])

    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([r0, v0]), method="DOP853",
                    rtol=1e-13, atol=1e-10)
    assert sol.success, sol.message
    return sol.y[:3, -1], sol.y[3:, -1]


def vec(res, name, row):
    return np.array([res[f"{name}_{c}"][row] for c in AXES])


def test_one_orbit_j2_matches_independent_dop853(plant_fmu):
    md = fmpy.read_model_description(plant_fmu)
    start = {v.name: v.start for v in md.modelVariables}
    # The FMU's defaults are the paper's constants and orbit the reference is written with.
    assert float(start["mu"]) == MU and float(start["R_e"]) == RE and float(start["J2"]) == J2
    a = float(start["chief_a"])
    assert a == 7.092e6 and float(start["chief_e"]) == 0.1
    period = 2.0 * math.pi * math.sqrt(a**3 / MU)

    names = [f"{q}_{c}" for q in ("r_c", "v_c", "r_d", "v_d") for c in AXES]
    res = fmpy.simulate_fmu(
        plant_fmu,
        start_values={"enable_lorentz": False, "enable_J2": True, "integrator": 0, "rk4_step": 0.1},
        stop_time=period,
        output_interval=period / 60.0,
        output=names,
    )
    assert res["time"][0] == 0.0 and math.isclose(res["time"][-1], period, rel_tol=0, abs_tol=1e-9)
    t_end = float(res["time"][-1])

    worst = 0.0
    for body in ("c", "d"):
        r0, v0 = vec(res, f"r_{body}", 0), vec(res, f"v_{body}", 0)
        r_ref, _ = propagate(r0, v0, t_end)
        r_fmu = vec(res, f"r_{body}", -1)
        err = float(np.linalg.norm(r_fmu - r_ref))
        # Sensitivity: J2 moves the spacecraft by far more than the tolerance in one orbit.
        r_kep, _ = propagate(r0, v0, t_end, j2=0.0)
        j2_effect = float(np.linalg.norm(r_ref - r_kep))
        print(f"r_{body}: |FMU - DOP853| after one orbit ({t_end:.3f} s) = {err:.3e} m; "
              f"J2 effect = {j2_effect:.3e} m")
        assert j2_effect > 100.0
        assert err <= TOL, f"r_{body} differs from the independent J2 propagation by {err} m"
        worst = max(worst, err)
    print(f"max position deviation: {worst:.3e} m")
