"""The closed loop (FormationPlant + HybridLqrController) under other masters than the Rust one.

a. `examples/fmpy_master.py` makes the same FMI calls as the Rust master (`examples/cosim/mod.rs`,
   `run`), so on the same communication grid both must give the same trajectory.
b. The SSP written by `examples/make_ssp.py` from the Rust run's parameters.json, run by
   independent fixed-step Jacobi engines (libcosim, ecos). There the plant's inputs over the step
   from t_k are the controller's outputs computed from the plant's outputs at t_{k-1} (one step
   late); on a grid that puts every impulse time on a communication point the RMS position error
   must still agree with the Rust master's to 1 %. fmpy's own SSP runner cannot run this system
   (see `test_ssp_fmpy_simulate_ssp`).

Scenario: paper2_sec42_hybrid4_elliptic, horizon shortened through a temporary copy of the file.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import pytest

import helpers

EXAMPLES = helpers.ROOT / "examples"
if str(EXAMPLES) not in sys.path:
    sys.path.insert(0, str(EXAMPLES))

import fmpy_master  # noqa: E402
import make_ssp  # noqa: E402

SCENARIO = helpers.ROOT / "scenarios" / "paper2_sec42_hybrid4_elliptic.toml"
MU = 3.986e14

# (a) same grid, both masters: 0.6 orbit holds the impulses at 0, T/4 and T/2.
ORBITS_A = 0.6
STEP_A = 1.0
TOL_RHO = 1e-6      # [m]
TOL_RHODOT = 1e-9   # [m/s]

# (b) impulses at k T/4 all on the grid: h = (T/4)/1486 ~ 0.99997 s, two orbits.
ORBITS_B = 2.0
STEPS_PER_QUARTER = 1486
RMS_RTOL = 0.01

E_POS = [f"e_pos_{a}" for a in "xyz"]
RHO = [f"rho_{a}" for a in "xyz"]
RHODOT = [f"rhodot_{a}" for a in "xyz"]


def chief_period() -> float:
    a = tomllib.loads(SCENARIO.read_text())["plant"]["chief_a"]
    return math.tau / math.sqrt(MU / (a * a * a))


def impulse_grid_step() -> float:
    return chief_period() / 4 / STEPS_PER_QUARTER


def scenario_copy(dir_: Path, orbits: float) -> Path:
    """The scenario file with `orbits` replaced (the Rust master has no --orbits flag)."""
    text, n = re.subn(r"(?m)^orbits\s*=.*$", f"orbits = {orbits!r}", SCENARIO.read_text())
    assert n == 1, "the scenario has no top-level `orbits = ...` line"
    path = Path(dir_) / SCENARIO.name
    path.write_text(text)
    assert tomllib.loads(text)["orbits"] == orbits
    return path


def rms_position(t, e) -> float:
    """RMS of |e_pos| over [t_0, t_N] by the trapezoid rule (as lorentz_formation::metrics)."""
    t, e = np.asarray(t, dtype=float), np.asarray(e, dtype=float)
    p = np.sum(e[:, :3] ** 2, axis=1)
    return math.sqrt(float(np.sum(0.5 * np.diff(t) * (p[:-1] + p[1:]))) / (t[-1] - t[0]))


@pytest.fixture(scope="session")
def fmus(fmu_dir) -> Path:
    """The folder holding both FMUs."""
    d = fmu_dir / "fmi2"
    for name in (fmpy_master.PLANT_FMU, fmpy_master.CONTROLLER_FMU):
        assert (d / name).is_file(), f"fmu_build did not produce {d / name}"
    return d


def run_rust(exe: Path, scenario: Path, fmus: Path, out: Path, comm_step: float) -> dict:
    helpers.run([str(exe), "--scenario", str(scenario), "--fmu-dir", str(fmus), "--out", str(out),
                 "--comm-step", repr(comm_step), "--quiet", "--no-plots", "--output-every", "0"], timeout=600)
    traj = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True, dtype=float)
    return {
        "traj": traj,
        "metrics": json.loads((out / "metrics.json").read_text()),
        "parameters": json.loads((out / "parameters.json").read_text()),
    }


# ---------------------------------------------------------------------------------------------
# (a) Rust master vs fmpy master, same grid
# ---------------------------------------------------------------------------------------------

def test_rust_and_fmpy_masters_agree(tmp_path, formation_exe, fmus):
    scenario = scenario_copy(tmp_path, ORBITS_A)
    rust = run_rust(formation_exe, scenario, fmus, tmp_path / "rust", STEP_A)
    py = fmpy_master.run(scenario, fmus, comm_step=STEP_A)
    fmpy_master.write_outputs(tmp_path / "fmpy", py)
    tr, m_rust, m_py = rust["traj"], rust["metrics"], py.metrics()

    # Same grid (the step is cut at the impulses T/4 and T/2) and the same impulses.
    assert m_rust["impulses"] == m_py["impulses"] == 3
    assert len(py.t) == len(tr), (len(py.t), len(tr))
    assert np.max(np.abs(py.t - tr["t"])) <= 5e-7  # the CSV prints t with 6 decimals
    assert py.stop == rust["parameters"]["stop_time"]
    assert py.plant_parameters == rust["parameters"]["plant"]

    rho_rust = np.column_stack([tr[n] for n in RHO])
    rhodot_rust = np.column_stack([tr[n] for n in RHODOT])
    d_rho = np.abs(py.rho - rho_rust)
    d_rhodot = np.abs(py.rhodot - rhodot_rust)
    identical = (tmp_path / "fmpy" / "trajectory.csv").read_bytes() == \
        (tmp_path / "rust" / "trajectory.csv").read_bytes()
    print(f"\n(a) {len(py.t)} points, final rho: fmpy {py.rho[-1]} m, Rust {rho_rust[-1]} m; "
          f"|d rho| final {d_rho[-1].max():.2e} m (max {d_rho.max():.2e}), "
          f"|d rhodot| final {d_rhodot[-1].max():.2e} m/s (max {d_rhodot.max():.2e}); "
          f"trajectory.csv byte-identical: {identical}; "
          f"RMS position {m_py['rms_position']!r} vs {m_rust['rms_position']!r} m; "
          f"fmpy master {py.wall:.2f} s ({1e6 * py.wall / py.steps:.0f} us/step)")
    assert d_rho[-1].max() <= TOL_RHO and d_rhodot[-1].max() <= TOL_RHODOT
    assert d_rho.max() <= TOL_RHO and d_rhodot.max() <= TOL_RHODOT
    # metrics.json is printed in full precision: the same run to rounding.
    for key in ("rms_position", "rms_velocity", "cost", "impulse_rms", "rms_charge"):
        assert m_py[key] == pytest.approx(m_rust[key], rel=1e-12, abs=0), key


# ---------------------------------------------------------------------------------------------
# (b) the SSP in Jacobi engines vs the Rust master, impulse grid
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def impulse_grid_run(tmp_path_factory, formation_exe, fmus):
    """The Rust master on the impulse grid, its SSP and the grid."""
    d = tmp_path_factory.mktemp("impulse_grid")
    h = impulse_grid_step()
    scenario = scenario_copy(d, ORBITS_B)
    rust = run_rust(formation_exe, scenario, fmus, d / "rust", h)
    tr = rust["traj"]
    n = int(round(ORBITS_B * 4 * STEPS_PER_QUARTER))
    # Never shortened: exactly n steps of h.
    assert len(tr) == n + 1 and np.max(np.abs(np.diff(tr["t"]) - h)) < 2e-6
    assert rust["metrics"]["impulses"] == 4 * ORBITS_B
    ssp = make_ssp.make_ssp(d / "rust" / "parameters.json", d / "formation.ssp", fmus)
    # metrics.json: the trapezoid RMS of e_x..e_z in full precision (the CSV's t has 6 decimals).
    rust["rms"] = rust["metrics"]["rms_position"]
    e_csv = np.column_stack([tr[k] for k in ("e_x", "e_y", "e_z")])
    assert rms_position(tr["t"], e_csv) == pytest.approx(rust["rms"], rel=1e-9)
    return {"rust": rust, "ssp": ssp, "h": h, "n": n, "stop": rust["parameters"]["stop_time"],
            "scenario": scenario, "dir": d}


def _rust_dv_total(run) -> float:
    """Sum of |dv| of the impulses the Rust master commanded (incl. the one at t = 0)."""
    m = run["rust"]["metrics"]
    return m["dv_per_orbit"] * m["horizon"] / chief_period()


def _check_engine(name: str, run, t, e, dv_total):
    rust_rms = run["rust"]["rms"]
    rms = rms_position(t, e)
    rel = rms / rust_rms - 1.0
    dv_rel = dv_total / _rust_dv_total(run) - 1.0
    print(f"\n(b) {name}: RMS position error {rms:.6f} m vs Rust {rust_rms:.6f} m "
          f"(relative difference {rel:+.3e}); plant dv_total {dv_total:.6e} m/s vs Rust "
          f"{_rust_dv_total(run):.6e} m/s ({dv_rel:+.2e})")
    assert len(t) == run["n"] + 1
    assert t[-1] == pytest.approx(run["stop"], abs=1e-6)
    assert abs(rel) <= RMS_RTOL, f"{name}: RMS {rms} m vs Rust {rust_rms} m ({rel:+.2%})"
    # The impulses reached the plant (an engine that ignores FMU errors would leave it idle).
    assert abs(dv_rel) <= RMS_RTOL
    return rms


def _libcosim_run(ssp: str, h: float, n: int, out: str):
    """libcosim on the SSP; writes t, e (N+1 rows) and dv_total to the .npz `out`.

    libcosim reads every output right after doStep, before the new inputs are set, so the
    controller's e_pos at t_{k+1} is that computed from the plant's outputs at t_k (for the
    elliptic reference e depends only on the measurement): e(t_k) is read at t_{k+1}, and one step
    past the horizon gives e(t_N)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ns = 1_000_000_000
    # The nearest nanosecond: the impulse times k T/4 stay within ~0.1 us of grid points
    # (libcosim itself would truncate a double baseStepSize).
    ex = CosimExecution.from_ssp_file(ssp, step_size=round(h * ns))
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    plant, ctrl = idx["plant"], idx["controller"]
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(ctrl)}
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    e_vr = [cv[k] for k in E_POS]
    ts, es, dv = [0.0], [], 0.0
    for k in range(n + 1):
        assert ex.step(1), f"libcosim step {k} failed"
        es.append(obs.last_real_values(ctrl, e_vr))
        if k < n:
            ts.append(ex.status().current_time / ns)
            dv = obs.last_real_values(plant, [pv["dv_total"]])[0]  # impulses at t < t_N
    status = ex.status()
    assert status.error_code == 0, status
    np.savez(out, t=np.array(ts), e=np.array(es), dv_total=dv)


@pytest.fixture(scope="module")
def libcosim_result(impulse_grid_run):
    # In a child process: libcosim aborts the process (std::terminate) when an FMU call fails.
    out = impulse_grid_run["dir"] / "libcosim.npz"
    code = ("import sys; sys.path[:0] = [sys.argv[1]]; import test_closed_loop_masters as m; "
            "m._libcosim_run(sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5])")
    helpers.run([sys.executable, "-c", code, str(Path(__file__).parent), str(impulse_grid_run["ssp"]),
                 repr(impulse_grid_run["h"]), str(impulse_grid_run["n"]), str(out)], timeout=600)
    r = np.load(out)
    return {"t": r["t"], "e": r["e"], "dv_total": float(r["dv_total"])}


@pytest.fixture(scope="module")
def ecos_result(impulse_grid_run):
    """ecos on the SSP. ecos refreshes the outputs after setting the new inputs, so its e_pos at
    t_k is the error at t_k (the inputs the plant stepped with were still one step late)."""
    from ecospy import EcosSimulation

    run = impulse_grid_run
    sim = EcosSimulation(step_size=run["h"], ssp_path=str(run["ssp"]))
    try:
        assert sim.init(parameter_set=make_ssp.PARAMETER_SET), "ecos could not initialize the SSP"
        get = sim.get_real
        ts, es = [sim.get_time()], [[get(f"controller::{k}") for k in E_POS]]
        for _ in range(run["n"]):
            ts.append(sim.step(1))
            es.append([get(f"controller::{k}") for k in E_POS])
        dv = get("plant::dv_total")
        sim.terminate()
    finally:
        sim.free()
    return {"t": np.array(ts), "e": np.array(es), "dv_total": dv}


def test_ssp_libcosim(impulse_grid_run, libcosim_result):
    r = libcosim_result
    _check_engine("libcosim", impulse_grid_run, r["t"], r["e"], r["dv_total"])


def test_ssp_ecos(impulse_grid_run, ecos_result):
    r = ecos_result
    _check_engine("ecos", impulse_grid_run, r["t"], r["e"], r["dv_total"])


def test_ssp_engines_agree(libcosim_result, ecos_result):
    """Same Jacobi exchange in both engines: the same errors (libcosim's steps are whole ns)."""
    d = float(np.max(np.abs(libcosim_result["e"] - ecos_result["e"])))
    print(f"\n(b) libcosim vs ecos: max |d e_pos| = {d:.2e} m")
    assert d <= 1e-6


def test_fmpy_master_on_impulse_grid(impulse_grid_run, fmus):
    """The fmpy master (no delay, like the Rust one) on the impulse grid: the same RMS."""
    run = impulse_grid_run
    py = fmpy_master.run(run["scenario"], fmus, comm_step=run["h"])
    assert py.steps == run["n"]
    rms = rms_position(py.t, py.e)
    print(f"\n(b) fmpy master: RMS position error {rms!r} m vs Rust {run['rust']['rms']!r} m; "
          f"{py.wall:.2f} s ({1e6 * py.wall / py.steps:.0f} us/step)")
    assert rms == pytest.approx(run["rust"]["rms"], rel=1e-9)


def test_ssp_fmpy_simulate_ssp(impulse_grid_run, tmp_path, monkeypatch):
    from fmpy.ssp.simulation import simulate_ssp

    run = impulse_grid_run
    # fmpy extracts the SSP and the FMUs with tempfile.mkdtemp and, on an error, leaves them.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    res = simulate_ssp(str(run["ssp"]), stop_time=run["stop"] - 0.5 * run["h"], step_size=run["h"],
                       parameter_set=make_ssp.fmpy_parameter_set(run["ssp"]))
    # If it ever runs: fmpy records the values after each step at the step's start time.
    t = np.r_[0.0, res["time"] + run["h"]]
    e = np.vstack([np.zeros(3), np.column_stack([res[f"controller.{k}"] for k in E_POS])])
    _check_engine("fmpy.ssp", run, t, e, float(res["plant.dv_total"][-1]))


if __name__ == "__main__":  # pragma: no cover - manual use: python test_closed_loop_masters.py
    sys.exit(pytest.main([__file__, "-q", "-s"]))
