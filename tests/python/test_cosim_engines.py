"""The plant FMU in independent co-simulation engines from PyPI: DNV's libcosim (libcosimpy) and
ecos (ecospy). Open loop, constant charge set as the input's initial value, 10 s steps; the
outputs must equal the Rust core's at every communication point."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import RHO

Q_M = 1e-4          # [C/kg]
STEP = 10.0         # [s]
STOP = 1200.0       # [s]
N = int(round(STOP / STEP))
TOL = 1e-6          # [m]


def _compare(engine: str, times, rho, ref):
    times = np.asarray(times)
    rho = np.asarray(rho)
    np.testing.assert_allclose(times, ref["time"][1:], rtol=0, atol=1e-9)
    ref_rho = np.column_stack([ref[n][1:] for n in RHO])
    dev = float(np.max(np.abs(rho - ref_rho)))
    final = float(np.max(np.abs(rho[-1] - ref_rho[-1])))
    print(f"{engine} vs Rust core: final rho {rho[-1]} m, |dev| final = {final:.3e} m, "
          f"max over {len(times)} points = {dev:.3e} m")
    assert final <= TOL and dev <= TOL, f"{engine}: max |rho - rho_core| = {dev} m > {TOL} m"


def test_libcosim_open_loop_matches_core(plant_fmu, core):
    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ns = 1_000_000_000  # libcosim time unit: nanoseconds
    ex = CosimExecution.from_step_size(int(STEP * ns))
    slave = CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant")
    idx = ex.add_local_slave(slave)
    assert idx >= 0, "libcosim could not load the FMU"
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    observer = CosimObserver.create_last_value()
    assert ex.add_observer(observer)
    assert ex.real_initial_value(idx, vr["q_m"], Q_M)

    rho_vrs = [vr[n] for n in RHO]
    times, rho = [], []
    for _ in range(N):
        assert ex.step(1), "libcosim step failed"
        times.append(ex.status().current_time / ns)
        rho.append(observer.last_real_values(idx, rho_vrs))
    status = ex.status()
    assert status.error_code == 0 and status.state != CosimExecutionState.ERROR, status
    assert observer.last_real_values(idx, [vr["q_m"]]) == [Q_M]
    _compare("libcosim", times, rho, core(STEP, STOP, {"q_m": Q_M}))


def test_ecos_open_loop_matches_core(plant_fmu, core):
    from ecospy import EcosSimulation, EcosSimulationStructure

    ss = EcosSimulationStructure()
    ss.add_model("plant", plant_fmu)
    ss.add_parameter_set("initial", {"plant::q_m": Q_M})
    sim = EcosSimulation(structure=ss, step_size=STEP)
    try:
        assert sim.init(parameter_set="initial"), "ecos could not initialize the FMU"
        times, rho = [], []
        for _ in range(N):
            # step() rather than step_until(): ecos 0.7.2 stops one step short of the target.
            times.append(sim.step(1))
            rho.append([sim.get_real(f"plant::{n}") for n in RHO])
        assert sim.get_time() == pytest.approx(STOP, abs=1e-9)
        assert sim.get_real("plant::q_m") == Q_M
        _compare("ecos", times, rho, core(STEP, STOP, {"q_m": Q_M}))
        sim.terminate()
    finally:
        sim.free()
        ss.free()
