#!/usr/bin/env python3
"""fmpy's share of an fmpy-driven closed-loop step against the FMUs' own (a benchmark, not a test).

    .venv/bin/python benches/fmpy_overhead.py [--fmu-dir target/fmu/fmi2] [--steps 20000] [--repeat 5]

The paper 2 Sec. 4.2 case (scenarios/paper2_sec42_hybrid4_elliptic.toml), initialized as
examples/fmpy_master.py does (deputy on the controller's reference), then the same exchange every
0.1 s step, three ways, alternating, each from a fresh pair of instances:

* fmpy:    FMU2Slave.getReal / setReal / getInteger / setInteger / doStep (fmpy's wrappers: a ctypes
           array built per call, the status checked in Python);
* ctypes:  the same C functions called straight from the shared libraries with arrays built once
           (Python's call overhead only);
* FMUs:    the FMUs' own time: the same exchange from Rust through the C ABI (libloading), from
           `cargo bench --bench fmi_get_set`'s per-step figure when given (--fmu-us), else omitted.

Per step: get 18 plant outputs, set 18 controller inputs, get 12 controller outputs and its
impulse counter, set the plant's q_m, dv and impulse counter, doStep both. Prints µs per step
(median and range of --repeat runs) and fmpy's overhead = fmpy − FMUs.
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))
import fmpy_master as fm  # noqa: E402


def setup(fmu_dir: Path, sc: fm.Scenario):
    """Both FMUs initialized and placed as fmpy_master.run does; returns the slaves and the vrs."""
    plant = fm.Slave(fmu_dir / fm.PLANT_FMU, "plant")
    ctrl = fm.Slave(fmu_dir / fm.CONTROLLER_FMU, "controller")
    stop = sc.orbits * sc.chief_period(plant.defaults("chief_a", "mu"))
    plant.init(stop, sc.plant)
    ctrl.init(stop, sc.controller)
    io = {
        "plant_out": plant.vrs(fm.names("rho", "rhodot", "r_c", "v_c", "r_d", "v_d")),
        "ctrl_in": ctrl.vrs(fm.names("rho", "rhodot", "r_c", "v_c", "r_d", "v_d")),
        "ctrl_out": ctrl.vrs(["q_m", "next_impulse_time", "J"] + fm.names("dv", "e_pos", "e_vel")),
        "ctrl_count": [ctrl.vr("impulse_count")],
        "plant_q": [plant.vr("q_m")],
        "plant_dv": plant.vrs(fm.names("dv")),
        "plant_count": [plant.vr("impulse_count")],
    }
    meas = plant.get_real(io["plant_out"])
    ctrl.set_real(io["ctrl_in"], meas)
    r = ctrl.get_real(ctrl.vrs(fm.names("rho_ref", "rhodot_ref")))
    for k, axis in enumerate(fm.AXES):
        plant.set(f"deputy_rho0_{axis}", r[k] + sc.deputy_offset[k])
        plant.set(f"deputy_rhodot0_{axis}", r[3 + k] + sc.deputy_offset[3 + k])
    plant.fmu.exitInitializationMode()
    ctrl.fmu.exitInitializationMode()
    return plant, ctrl, io


def loop_fmpy(plant, ctrl, io, n: int, h: float) -> float:
    P, C = plant.fmu, ctrl.fmu
    t = 0.0
    start = time.perf_counter()
    for _ in range(n):
        m = P.getReal(io["plant_out"])
        C.setReal(io["ctrl_in"], m)
        out = C.getReal(io["ctrl_out"])
        count = C.getInteger(io["ctrl_count"])
        P.setReal(io["plant_q"], [out[0]])
        P.setReal(io["plant_dv"], out[3:6])
        P.setInteger(io["plant_count"], count)
        P.doStep(t, h)
        C.doStep(t, h)
        t += h
    return time.perf_counter() - start


def loop_ctypes(plant, ctrl, io, n: int, h: float) -> float:
    P, C = plant.fmu, ctrl.fmu
    pc, cc = P.component, C.component
    Re = ctypes.c_double * 18
    arr = lambda vrs: (ctypes.c_uint * len(vrs))(*vrs)  # noqa: E731
    p_out, c_in, c_out = arr(io["plant_out"]), arr(io["ctrl_in"]), arr(io["ctrl_out"])
    c_cnt, p_q, p_dv, p_cnt = arr(io["ctrl_count"]), arr(io["plant_q"]), arr(io["plant_dv"]), arr(io["plant_count"])
    m, out, cnt = Re(), (ctypes.c_double * 12)(), (ctypes.c_int * 1)()
    q = (ctypes.c_double * 1)()
    dv = (ctypes.c_double * 3)()
    pg, cs, cg, ci = P.dll.fmi2GetReal, C.dll.fmi2SetReal, C.dll.fmi2GetReal, C.dll.fmi2GetInteger
    ps, pi, pstep, cstep = P.dll.fmi2SetReal, P.dll.fmi2SetInteger, P.dll.fmi2DoStep, C.dll.fmi2DoStep
    for f in (pstep, cstep):
        f.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    t = 0.0
    bad = 0
    start = time.perf_counter()
    for _ in range(n):
        bad |= pg(pc, p_out, 18, m)
        bad |= cs(cc, c_in, 18, m)
        bad |= cg(cc, c_out, 12, out)
        bad |= ci(cc, c_cnt, 1, cnt)
        q[0] = out[0]
        dv[0], dv[1], dv[2] = out[3], out[4], out[5]
        bad |= ps(pc, p_q, 1, q)
        bad |= ps(pc, p_dv, 3, dv)
        bad |= pi(pc, p_cnt, 1, cnt)
        bad |= pstep(pc, t, h, 1)
        bad |= cstep(cc, t, h, 1)
        t += h
    elapsed = time.perf_counter() - start
    if bad:
        sys.exit("an FMI call returned a status other than fmi2OK")
    return elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "target" / "fmu" / "fmi2")
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "paper2_sec42_hybrid4_elliptic.toml")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--fmu-us", type=float, default=None,
                    help="the FMUs' own µs per step (cargo bench --bench fmi_get_set)")
    a = ap.parse_args()
    sc = fm.Scenario.load(a.scenario)
    h = 0.1
    times = {"fmpy": [], "ctypes": []}
    for _ in range(a.repeat):
        for name, loop in (("fmpy", loop_fmpy), ("ctypes", loop_ctypes)):
            plant, ctrl, io = setup(a.fmu_dir, sc)
            try:
                times[name].append(loop(plant, ctrl, io, a.steps, h) / a.steps * 1e6)
            finally:
                plant.close(terminate=True)
                ctrl.close(terminate=True)
    print(f"fmpy-driven closed loop, {a.steps} steps of {h} s, {a.repeat} runs (µs per step, median and range)")
    med = {}
    for name, v in times.items():
        med[name] = statistics.median(v)
        print(f"  {name:<8} {med[name]:8.2f}  ({min(v):.2f}–{max(v):.2f})")
    if a.fmu_us is not None:
        f = a.fmu_us
        print(f"  FMUs     {f:8.2f}  (the C ABI loop from Rust)")
        print(f"  the FMUs' share of an fmpy step: {f / med['fmpy']:.1%}; fmpy's own overhead "
              f"{med['fmpy'] - f:.2f} µs ({(med['fmpy'] - f) / med['fmpy']:.1%}); of it Python's bare "
              f"ctypes calls {med['ctypes'] - f:.2f} µs")


if __name__ == "__main__":
    main()
