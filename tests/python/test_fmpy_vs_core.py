"""The FMU run by fmpy reproduces the Rust core's own propagation (same grid, same inputs)."""

from __future__ import annotations

import fmpy
import numpy as np

from helpers import RHO, max_abs_dev

Q_M = 1e-4          # constant specific charge [C/kg]
STEP = 10.0         # communication step [s]
STOP = 12000.0      # about two orbits [s]
TOL = 1e-6          # [m]


def test_fmpy_open_loop_constant_charge_matches_core(plant_fmu, core):
    res = fmpy.simulate_fmu(
        plant_fmu,
        start_values={"q_m": Q_M},
        stop_time=STOP,
        step_size=STEP,
        output_interval=STEP,
        output=["q_m", *RHO],
    )
    ref = core(STEP, STOP, {"q_m": Q_M})
    n = int(round(STOP / STEP)) + 1
    # Identical communication grids, and the charge really was applied as the input.
    assert len(res) == n and len(ref) == n
    np.testing.assert_array_equal(res["time"], STEP * np.arange(n))
    np.testing.assert_array_equal(ref["time"], STEP * np.arange(n))
    np.testing.assert_array_equal(res["q_m"], Q_M)

    dev = max_abs_dev(res, ref, RHO)
    print(f"fmpy vs Rust core, rho over {n} points: max |dev| = {dev:.3e} m")
    assert dev <= TOL, f"max |rho_fmpy - rho_core| = {dev} m > {TOL} m"

    # The comparison is meaningful: the Lorentz force at this charge moves the deputy by far
    # more than the tolerance over the run (a run that ignored q_m would fail above).
    neutral = core(STEP, STOP, {"q_m": 0.0})
    effect = max_abs_dev(ref, neutral, RHO)
    print(f"Lorentz effect of q_m = {Q_M} C/kg on rho: {effect:.3e} m")
    assert effect > 1.0
