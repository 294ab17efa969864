#!/usr/bin/env python3
"""Formation co-simulation with fmpy as the FMI importer. FMI 2.0 (default): the same exchange as
the Rust master (`master/src/cosim/mod.rs`, function `run_with`), call for call, so both produce the same
trajectory. FMI 3.0 (`--fmi 3`, the FMUs of target/fmu/fmi3): the same exchange through
fmpy's FMU3Slave, or, with `--event-mode`, the event-mode protocol of the FMUs' FMI 3 interface
(early return at the impulses, event iterations; see `_event_mode_loop`).

    python examples/fmpy_master.py --scenario scenarios/paper2_sec42_hybrid4_elliptic.toml \
        --fmu-dir target/fmu/fmi2 --out results/fmpy --comm-step 1.0 --orbits 0.6
    python examples/fmpy_master.py --fmi 3 --comm-step 60              # FMI 3, as FMI 2
    python examples/fmpy_master.py --fmi 3 --event-mode --comm-step 60 # FMI 3 event mode

The exchange (closed loop; the controller has direct feedthrough):

* initialization: both FMUs are instantiated, set up (start 0, stop = orbits x chief period),
  given their scenario parameters and put in initialization mode; the plant's measured outputs
  are passed to the controller, the controller's reference (rho_ref, rhodot_ref) plus the
  scenario's deputy_offset becomes the plant's deputy_rho0_* / deputy_rhodot0_*; then the plant
  and the controller leave initialization mode, in that order;
* at every communication point t: plant outputs -> controller inputs, controller outputs ->
  plant inputs (q_m, dv, impulse_count); the step is min(h, stop - t), cut at the controller's
  next_impulse_time when that falls strictly inside it, so every impulse lands on a
  communication point; the plant steps, then the controller.

FMI 3.0 without event mode (both FMUs instantiated with eventModeUsed = earlyReturnAllowed =
false) is the same protocol, call for call, with fmi3Get/SetFloat64 and Int64 in place of
fmi2Get/SetReal and Integer, fmi3EnterInitializationMode(start 0, stop) in place of
fmi2SetupExperiment + fmi2EnterInitializationMode (the parameters are set while Instantiated),
and a check that doStep neither returned early nor asked to terminate.

FMI 3.0 with event mode (`--event-mode`, both FMUs instantiated with eventModeUsed = true and
earlyReturnAllowed = true), see `_event_mode_loop`:

* initialization as above; fmi3ExitInitializationMode puts both FMUs in Event Mode, where the
  master runs the event iteration at t = 0 and then calls fmi3EnterStepMode on both;
* event iteration at t: repeat { exchange; controller UpdateDiscreteStates; plant
  UpdateDiscreteStates } until neither reports discreteStatesNeedUpdate (the controller fires
  the due impulse, the plant applies the impulse as a state jump);
* step from t: exchange; the controller steps first with H = min(h, stop - t) and may return
  early at an impulse time (lastSuccessfulTime); the plant steps to the time the controller
  reached; if either asked for event handling: fmi3EnterEventMode on both, the event iteration,
  fmi3EnterStepMode on both. No event iteration at the horizon (as in FMI 2, an impulse due at
  the last point is never applied).

Every run records the times at which the controller's impulse_count changed (`impulse_times`)
and at which the plant's impulses_applied output incremented (`applied_times`: the point from
which the plant stepped, FMI 2 style, or the event iteration's time in event mode).

Writes OUT/trajectory.csv (same columns and number format as the Rust master), OUT/metrics.json,
OUT/parameters.json (the resolved plant parameters, as `make_ssp.py` reads them) and
OUT/impulses.csv (commanded impulse times and dv). `run()` is importable: it returns a
`RunResult` with numpy arrays.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import shutil
import sys
import time
import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

PLANT_FMU = "FormationPlant.fmu"
CONTROLLER_FMU = "HybridLqrController.fmu"
CSV_HEADER = "t,rho_x,rho_y,rho_z,rhodot_x,rhodot_y,rhodot_z,e_x,e_y,e_z,e_vx,e_vy,e_vz,q_m,f_ct"
SCENARIO_KEYS = {"name", "description", "orbits", "comm_step", "open_loop_q_m", "plant",
                 "controller", "deputy_offset", "paper"}
AXES = ("x", "y", "z")


def names(*bases: str) -> list[str]:
    """`names("rho", "v_c")` -> rho_x, rho_y, rho_z, v_c_x, v_c_y, v_c_z."""
    return [f"{b}_{a}" for b in bases for a in AXES]


# ---------------------------------------------------------------------------------------------
# Scenarios (the format of src/scenario.rs)
# ---------------------------------------------------------------------------------------------

def _check_value(where: str, v):
    if isinstance(v, (bool, int, float)):
        return v
    raise ValueError(f"{where}: value {v!r} is neither a boolean, an integer nor a real")


@dataclass
class Scenario:
    name: str
    description: str
    orbits: float
    comm_step: float
    open_loop_q_m: float = 0.0
    plant: dict = field(default_factory=dict)
    controller: dict | None = None
    deputy_offset: list = field(default_factory=lambda: [0.0] * 6)
    paper: dict = field(default_factory=dict)

    @classmethod
    def parse(cls, text: str, where: str = "scenario") -> "Scenario":
        d = tomllib.loads(text)
        unknown = set(d) - SCENARIO_KEYS
        if unknown:
            raise ValueError(f"{where}: unknown field(s) {sorted(unknown)}")
        for key in ("name", "description", "orbits", "comm_step"):
            if key not in d:
                raise ValueError(f"{where}: missing field `{key}`")
        sc = cls(
            name=str(d["name"]),
            description=str(d["description"]),
            orbits=float(d["orbits"]),
            comm_step=float(d["comm_step"]),
            open_loop_q_m=float(d.get("open_loop_q_m", 0.0)),
            plant={k: _check_value(f"{where}: plant.{k}", v) for k, v in d.get("plant", {}).items()},
            controller=None if "controller" not in d else
            {k: _check_value(f"{where}: controller.{k}", v) for k, v in d["controller"].items()},
            deputy_offset=[float(x) for x in d.get("deputy_offset", [0.0] * 6)],
            paper={k: float(v) for k, v in d.get("paper", {}).items()},
        )
        if len(sc.deputy_offset) != 6:
            raise ValueError(f"{where}: deputy_offset needs 6 values")
        if not (sc.orbits > 0.0 and math.isfinite(sc.orbits)):
            raise ValueError(f"{where}: orbits = {sc.orbits} must be positive")
        if not (sc.comm_step > 0.0 and math.isfinite(sc.comm_step)):
            raise ValueError(f"{where}: comm_step = {sc.comm_step} must be positive")
        return sc

    @classmethod
    def load(cls, path) -> "Scenario":
        path = Path(path)
        return cls.parse(path.read_text(), str(path))

    def apply_override(self, text: str):
        """`plant.NAME=VALUE` or `controller.NAME=VALUE`, VALUE as in the scenario file."""
        key, sep, value = text.partition("=")
        if not sep:
            raise ValueError(f"override {text}: expected FMU.NAME=VALUE")
        try:
            v = _check_value(f"override {text}", tomllib.loads(f"v = {value}")["v"])
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"override {text}: {e}") from None
        fmu, sep, name = key.partition(".")
        if sep and fmu == "plant":
            self.plant[name] = v
        elif sep and fmu == "controller":
            if self.controller is None:
                raise ValueError("override of a controller parameter in an open-loop scenario")
            self.controller[name] = v
        else:
            raise ValueError(f"override {text}: the name must start with plant. or controller.")

    def chief_period(self, plant_defaults: dict) -> float:
        """Keplerian period of the plant's chief_a (T = 2 pi / sqrt(mu / a^3), as in Rust)."""
        a = float(self.plant.get("chief_a", plant_defaults["chief_a"]))
        mu = float(self.plant.get("mu", plant_defaults["mu"]))
        return math.tau / math.sqrt(mu / (a * a * a))


# ---------------------------------------------------------------------------------------------
# FMUs
# ---------------------------------------------------------------------------------------------

#: Log categories enabled: warnings and worse, as the Rust master's logger (fmpy's default
#: callbacks print what the FMU sends). Its custom callbacks are not used on purpose: fmpy's native
#: logger proxy keeps one global Python callback, so replacing it would leave any other fmpy user
#: in the process (e.g. fmpy.ssp) calling a freed callback.
LOG_CATEGORIES = ["logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal"]


#: FMI type names (fmpy's ModelVariable.type) of the FMI 2 and FMI 3 variables used here.
REAL_TYPES = ("Real", "Float64")
INTEGER_TYPES = ("Integer", "Int64")


class Slave:
    """One FMU instance (fmpy FMU2Slave or FMU3Slave) with its variables by name.

    `fmi` (2 or 3) must match the FMU's fmiVersion. FMI 3 only: `event_mode` instantiates with
    eventModeUsed = earlyReturnAllowed = true. `get_real`, `set_real`, `get_integer`,
    `set_integer` are the FMU's bound fmi2Get/SetReal/Integer or fmi3Get/SetFloat64/Int64."""

    def __init__(self, path: Path, instance_name: str, fmi: int = 2, event_mode: bool = False):
        self.path = Path(path)
        self.fmi = int(fmi)
        if self.fmi not in (2, 3):
            raise ValueError(f"fmi = {fmi}: FMI 2 or 3 only")
        if event_mode and self.fmi != 3:
            raise ValueError("event mode needs FMI 3")
        self.event_mode = bool(event_mode)
        self.md = read_model_description(str(self.path), validate=False)
        if self.md.fmiVersion.split(".")[0] != str(self.fmi):
            raise ValueError(f"{self.path}: fmiVersion {self.md.fmiVersion}, expected FMI {self.fmi}")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(self.path))
        cls = FMU2Slave if self.fmi == 2 else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier,
                       instanceName=instance_name)
        try:
            if self.fmi == 2:
                self.fmu.instantiate(visible=False, loggingOn=False)
            else:
                self.fmu.instantiate(visible=False, loggingOn=False, eventModeUsed=self.event_mode,
                                     earlyReturnAllowed=self.event_mode)
        except Exception:
            self.fmu.freeLibrary()
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            raise
        f = self.fmu
        if self.fmi == 2:
            self.get_real, self.set_real = f.getReal, f.setReal
            self.get_integer, self.set_integer = f.getInteger, f.setInteger
        else:
            self.get_real, self.set_real = f.getFloat64, f.setFloat64
            self.get_integer, self.set_integer = f.getInt64, f.setInt64
        known = {c.name for c in self.md.logCategories}
        cats = [c for c in LOG_CATEGORIES if c in known]
        if cats:
            self.fmu.setDebugLogging(True, cats)
        self.live = True

    def vr(self, name: str) -> int:
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise KeyError(f"{self.path.name}: no variable {name}") from None

    def vrs(self, names_: list[str]) -> list[int]:
        return [self.vr(n) for n in names_]

    def set(self, name: str, value):
        """Sets one variable from a scenario value, checking the type as the Rust master does."""
        var = self.vars.get(name)
        if var is None:
            raise KeyError(f"{self.path.name}: no variable {name}")
        vr = [var.valueReference]
        if var.type in REAL_TYPES:
            self.set_real(vr, [float(value)])
        elif var.type in INTEGER_TYPES and isinstance(value, int) and not isinstance(value, bool):
            self.set_integer(vr, [value])
        elif var.type == "Boolean" and isinstance(value, bool):
            self.fmu.setBoolean(vr, [value])
        else:
            raise TypeError(f"{name}: value {value!r} does not match the variable's type {var.type}")

    def init(self, stop: float, params: dict):
        if self.fmi == 2:
            self.fmu.setupExperiment(tolerance=None, startTime=0.0, stopTime=stop)
        for k in sorted(params):  # the Rust master's BTreeMap order
            self.set(k, params[k])
        if self.fmi == 2:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(tolerance=None, startTime=0.0, stopTime=stop)

    def defaults(self, *names_: str) -> dict:
        return {n: float(self.vars[n].start) for n in names_}

    def close(self, terminate: bool):
        if not self.live:
            return
        self.live = False
        try:
            if terminate:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzipdir, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# The master
# ---------------------------------------------------------------------------------------------

@dataclass
class RunResult:
    """One sample per communication point (the last at the horizon)."""
    t: np.ndarray            # (N,) times [s]
    hill: np.ndarray         # (N, 6) rho_H [m], rhodot_H [m/s] at each point
    e: np.ndarray            # (N, 6) tracking error e_H before any impulse at the point
    q_m: np.ndarray          # (N,) specific charge held over the step from the point [C/kg]
    f_ct: np.ndarray         # (N,) |f_L| for that charge at the point [N/kg]
    impulses: np.ndarray     # (K, 3) impulses commanded [m/s] (K >= 0)
    cost: float              # the controller's J at the horizon
    stop: float              # horizon [s]
    steps: int               # communication steps taken
    period: float            # chief period [s]
    comm_step: float         # h [s]
    plant_parameters: dict   # the plant parameters used, with the deputy's initial state as placed
    controller_parameters: dict | None
    scenario: Scenario
    wall: float = 0.0        # wall time of the run [s]
    impulse_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #                          (K,) times at which the controller's impulse_count changed [s]
    applied_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #                          times at which the plant's impulses_applied incremented [s] (the
    #                          step's start point, or the event iteration's time in event mode)
    fmi: int = 2             # FMI version of the FMUs
    event_mode: bool = False # FMI 3 event mode (early return at the impulses)
    early_returns: int = 0   # event mode: controller doStep calls that returned early
    early_return_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #                          event mode: their lastSuccessfulTime [s]
    events: list = field(default_factory=list)
    #                          event mode: one (t, rounds, nextEventTimeDefined, nextEventTime,
    #                          plant valuesOfContinuousStatesChanged) per event iteration, the
    #                          next event as the controller's last UpdateDiscreteStates returned it,
    #                          the plant's flag true if any of its UpdateDiscreteStates set it
    applied_in_step_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #                          event mode: start points of the doStep calls in which the plant
    #                          applied an impulse (the contract: none, it applies them in its
    #                          event iteration)

    @property
    def rho(self) -> np.ndarray:
        return self.hill[:, :3]

    @property
    def rhodot(self) -> np.ndarray:
        return self.hill[:, 3:]

    def metrics(self) -> dict | None:
        """Paper 2's measures (as lorentz_formation::metrics::compute), closed loop only."""
        if self.controller_parameters is None:
            return None
        return compute_metrics(self.t, self.e, self.q_m, self.f_ct, self.impulses, self.cost,
                               self.period)


def compute_metrics(t, e, q_m, f_ct, impulses, cost, period) -> dict:
    """Error RMS by the trapezoid rule, charge and Lorentz RMS by the rectangle rule."""
    t, e, q_m, f_ct = map(np.asarray, (t, e, q_m, f_ct))
    impulses = np.asarray(impulses, dtype=float).reshape(-1, 3)
    if len(t) < 2:
        return {"cost": cost}
    h = np.diff(t)
    span = t[-1] - t[0]
    p = np.sum(e[:, :3] ** 2, axis=1)
    v = np.sum(e[:, 3:] ** 2, axis=1)
    trap = lambda y: float(np.sum(0.5 * h * (y[:-1] + y[1:])))  # noqa: E731
    sq = np.sum(impulses ** 2, axis=1)
    return {
        "cost": float(cost),
        "rms_charge": math.sqrt(float(np.sum(h * q_m[:-1] ** 2)) / span),
        "rms_lorentz": math.sqrt(float(np.sum(h * f_ct[:-1] ** 2)) / span),
        "impulse_rms": math.sqrt(float(np.mean(sq))) if len(sq) else 0.0,
        "rms_position": math.sqrt(trap(p) / span),
        "rms_velocity": math.sqrt(trap(v) / span),
        "max_position": [float(np.max(np.abs(e[:, k]))) for k in range(3)],
        "dv_per_orbit": float(np.sum(np.sqrt(sq))) / (span / period) + 0.0,
        "max_charge": float(np.max(np.abs(q_m))),
        "impulses": int(len(sq)),
        "horizon": float(span),
    }


def run(scenario_path, fmu_dir, comm_step=None, orbits=None, overrides=(), progress=None,
        fmi: int = 2, event_mode: bool = False) -> RunResult:
    """Runs a scenario file with the FMUs in `fmu_dir` (FormationPlant.fmu and, closed loop,
    HybridLqrController.fmu). `comm_step`, `orbits` override the scenario's; `overrides` are
    `plant.NAME=VALUE` / `controller.NAME=VALUE` strings; `progress(t, stop)` is called after each
    step. `fmi`: the FMUs' FMI version (2 or 3); `event_mode` (FMI 3, closed loop): the event-mode
    protocol (see the module docstring), otherwise the FMI 2 protocol."""
    sc = copy.deepcopy(scenario_path) if isinstance(scenario_path, Scenario) else Scenario.load(scenario_path)
    for o in overrides:
        sc.apply_override(o)
    if orbits is not None:
        if not (orbits > 0.0 and math.isfinite(orbits)):
            raise ValueError(f"orbits = {orbits} must be positive")
        sc.orbits = float(orbits)
    h = float(sc.comm_step if comm_step is None else comm_step)
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"comm_step = {h} must be positive")
    fmi = int(fmi)
    if fmi not in (2, 3):
        raise ValueError(f"fmi = {fmi}: FMI 2 or 3 only")
    if event_mode and fmi != 3:
        raise ValueError("event mode needs the FMI 3 FMUs (fmi=3)")
    if event_mode and sc.controller is None:
        raise ValueError("event mode needs a closed-loop scenario (the controller's impulses are the events)")
    fmu_dir = Path(fmu_dir)
    started = time.perf_counter()

    plant = Slave(fmu_dir / PLANT_FMU, "plant", fmi, event_mode)
    ctrl = None
    try:
        period = sc.chief_period(plant.defaults("chief_a", "mu"))
        stop = sc.orbits * period
        plant.init(stop, sc.plant)
        P = plant.fmu
        plant_out = plant.vrs(names("rho", "rhodot", "r_c", "v_c", "r_d", "v_d"))
        f_l = plant.vrs(names("f_L"))
        plant_in = plant.vrs(["q_m"] + names("dv"))
        plant_count = [plant.vr("impulse_count")]
        plant_applied = [plant.vr("impulses_applied")]

        if sc.controller is not None:
            ctrl = Slave(fmu_dir / CONTROLLER_FMU, "controller", fmi, event_mode)
            ctrl.init(stop, sc.controller)
            C = ctrl.fmu
            ctrl_in = ctrl.vrs(names("rho", "rhodot", "r_c", "v_c", "r_d", "v_d"))
            ctrl_out = ctrl.vrs(["q_m", "next_impulse_time", "J"] + names("dv", "e_pos", "e_vel"))
            ctrl_count = [ctrl.vr("impulse_count")]
            ref_vr = ctrl.vrs(names("rho_ref", "rhodot_ref"))

        # Place the deputy on the controller's reference plus the scenario's offset (Sec. 4.1).
        plant_parameters = dict(sc.plant)
        if ctrl is not None:
            meas = plant.get_real(plant_out)
            ctrl.set_real(ctrl_in, meas)
            r = ctrl.get_real(ref_vr)
            for k, axis in enumerate(AXES):
                for name, v in ((f"deputy_rho0_{axis}", r[k] + sc.deputy_offset[k]),
                                (f"deputy_rhodot0_{axis}", r[3 + k] + sc.deputy_offset[3 + k])):
                    plant.set(name, v)
                    plant_parameters[name] = v
        else:
            plant.set_real([plant.vr("q_m")], [sc.open_loop_q_m])
            plant_parameters["q_m"] = sc.open_loop_q_m
        P.exitInitializationMode()
        if ctrl is not None:
            C.exitInitializationMode()

        io = {"plant_out": plant_out, "f_l": f_l, "plant_in": plant_in, "plant_count": plant_count,
              "plant_applied": plant_applied}
        if ctrl is not None:
            io.update(ctrl_in=ctrl_in, ctrl_out=ctrl_out, ctrl_count=ctrl_count)
        loop = _event_mode_loop if event_mode else _sampled_loop
        rec = loop(plant, ctrl, io, sc, h, stop, progress)
        P.terminate()
        if ctrl is not None:
            C.terminate()
    finally:
        # Terminated above on success; after an error the instances are only freed.
        plant.close(terminate=False)
        if ctrl is not None:
            ctrl.close(terminate=False)

    return RunResult(
        t=np.asarray(rec["ts"]), hill=np.asarray(rec["hill"], dtype=float).reshape(-1, 6),
        e=np.asarray(rec["errs"], dtype=float).reshape(-1, 6), q_m=np.asarray(rec["qs"]),
        f_ct=np.asarray(rec["fs"]),
        impulses=np.asarray(rec["impulses"], dtype=float).reshape(-1, 3), cost=rec["cost"],
        stop=stop, steps=rec["steps"], period=period, comm_step=h,
        plant_parameters=plant_parameters,
        controller_parameters=None if sc.controller is None else dict(sc.controller),
        scenario=sc, wall=time.perf_counter() - started,
        impulse_times=np.asarray(rec["impulse_times"], dtype=float),
        applied_times=np.asarray(rec["applied_times"], dtype=float), fmi=fmi,
        event_mode=bool(event_mode), early_returns=len(rec.get("early_return_times", ())),
        early_return_times=np.asarray(rec.get("early_return_times", ()), dtype=float),
        applied_in_step_times=np.asarray(rec.get("applied_in_step_times", ()), dtype=float),
        events=rec.get("events", []))


def _check_fmi3_step(who: str, t: float, h: float, result):
    """Without event mode an FMI 3 doStep must neither return early nor ask to terminate."""
    event, terminate, early, last = result
    if terminate or early:
        raise RuntimeError(f"{who}: fmi3DoStep(t={t!r}, h={h!r}) without event mode returned "
                           f"eventHandlingNeeded={event}, terminateSimulation={terminate}, "
                           f"earlyReturn={early}, lastSuccessfulTime={last!r}")


def _sampled_loop(plant, ctrl, io, sc, h, stop, progress) -> dict:
    """The FMI 2 protocol (also FMI 3 without event mode): every impulse on a communication
    point, the step cut at the controller's next_impulse_time."""
    P = plant.fmu
    fmi3 = plant.fmi == 3
    plant_out, f_l, plant_in = io["plant_out"], io["f_l"], io["plant_in"]
    plant_count, plant_applied = io["plant_count"], io["plant_applied"]
    # Bound methods as locals: the loop is pure Python.
    p_get, p_set, p_seti, p_geti, p_step = (plant.get_real, plant.set_real, plant.set_integer,
                                            plant.get_integer, P.doStep)
    ts, hill, errs, qs, fs, impulses = [], [], [], [], [], []
    impulse_times, applied_times = [], []
    zero_e = [0.0] * 6
    last_count = 0
    last_applied = p_geti(plant_applied)[0]
    t = 0.0
    steps = 0
    cost = 0.0
    eps = 1e-9 * max(stop, 1.0)
    inf = math.inf
    if ctrl is not None:
        C = ctrl.fmu
        ctrl_in, ctrl_out, ctrl_count = io["ctrl_in"], io["ctrl_out"], io["ctrl_count"]
        c_get, c_set, c_geti, c_step = ctrl.get_real, ctrl.set_real, ctrl.get_integer, C.doStep
    while True:
        meas = p_get(plant_out)
        next_event = inf
        if ctrl is not None:
            c_set(ctrl_in, meas)
            out = c_get(ctrl_out)
            count = c_geti(ctrl_count)[0]
            q = out[0]
            next_event = out[1]
            cost = out[2]
            p_set(plant_in, out[0:1] + out[3:6])
            p_seti(plant_count, [count])
            # An impulse commanded at the last point (the horizon) is never applied.
            if count != last_count and t < stop - eps:
                impulses.append(out[3:6])
                impulse_times.append(t)
                last_count = count
            errs.append(out[6:12])
        else:
            q = sc.open_loop_q_m
            errs.append(zero_e)
        f = p_get(f_l)
        ts.append(t)
        qs.append(q)
        fs.append(math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]))
        hill.append(meas[:6])
        if t >= stop - eps:
            break
        step = min(h, stop - t)
        if next_event > t + eps and next_event < t + step - eps:
            step = next_event - t
        r = p_step(t, step, True)
        if fmi3:
            _check_fmi3_step("plant", t, step, r)
        if ctrl is not None:
            r = c_step(t, step, True)
            if fmi3:
                _check_fmi3_step("controller", t, step, r)
        applied = p_geti(plant_applied)[0]
        if applied != last_applied:  # the plant applies an impulse at the start of the step
            applied_times.append(t)
            last_applied = applied
        t += step
        if abs(t - stop) < eps:
            t = stop
        steps += 1
        if progress is not None:
            progress(t, stop)
    return {"ts": ts, "hill": hill, "errs": errs, "qs": qs, "fs": fs, "impulses": impulses,
            "cost": cost, "steps": steps, "impulse_times": impulse_times,
            "applied_times": applied_times}


#: Bound on the rounds of one event iteration (the spec needs two: fire, then apply).
MAX_EVENT_ROUNDS = 100


def _event_mode_loop(plant, ctrl, io, sc, h, stop, progress) -> dict:
    """FMI 3 event mode: both FMUs are in Event Mode after fmi3ExitInitializationMode.

    At each communication point t the sample (rho, e) is taken before the event iteration (as in
    FMI 2: e before any impulse at the point), q_m and |f_L| after the exchange that starts the
    step (the charge held over it)."""
    P, C = plant.fmu, ctrl.fmu
    plant_out, f_l, plant_in = io["plant_out"], io["f_l"], io["plant_in"]
    plant_count, plant_applied = io["plant_count"], io["plant_applied"]
    ctrl_in, ctrl_out, ctrl_count = io["ctrl_in"], io["ctrl_out"], io["ctrl_count"]
    p_get, p_set, p_seti, p_geti = plant.get_real, plant.set_real, plant.set_integer, plant.get_integer
    c_get, c_set, c_geti = ctrl.get_real, ctrl.set_real, ctrl.get_integer
    p_step, c_step = P.doStep, C.doStep
    ts, hill, errs, qs, fs, impulses = [], [], [], [], [], []
    impulse_times, applied_times, applied_in_step_times, events = [], [], [], []
    st = {"last_count": 0, "last_applied": p_geti(plant_applied)[0]}
    eps = 1e-9 * max(stop, 1.0)

    def exchange(t):
        """Plant outputs -> controller inputs, controller outputs -> plant inputs."""
        meas = p_get(plant_out)
        c_set(ctrl_in, meas)
        out = c_get(ctrl_out)
        count = c_geti(ctrl_count)[0]
        p_set(plant_in, out[0:1] + out[3:6])
        p_seti(plant_count, [count])
        if count != st["last_count"]:
            impulses.append(out[3:6])
            impulse_times.append(t)
            st["last_count"] = count
        return out

    def check_applied(t, in_step: bool):
        applied = p_geti(plant_applied)[0]
        if applied != st["last_applied"]:
            applied_times.append(t)
            if in_step:
                applied_in_step_times.append(t)
            st["last_applied"] = applied

    def event_iteration(t):
        jumped = False
        for rounds in range(1, MAX_EVENT_ROUNDS + 1):
            exchange(t)
            c = C.updateDiscreteStates()
            p = P.updateDiscreteStates()
            jumped = jumped or bool(p[3])
            if c[1] or p[1]:
                raise RuntimeError(f"t = {t!r}: fmi3UpdateDiscreteStates asked to terminate "
                                   f"(controller {c}, plant {p})")
            if not (c[0] or p[0]):
                events.append((t, rounds, bool(c[4]), float(c[5]), jumped))
                check_applied(t, False)
                return
        raise RuntimeError(f"t = {t!r}: event iteration did not converge in {MAX_EVENT_ROUNDS} rounds "
                           f"(controller {c}, plant {p})")

    t = 0.0
    steps = 0
    early_return_times = []
    cost = 0.0
    pending = True  # the event iteration at t = 0, in the Event Mode the initialization left
    while True:
        # Sample at the point, before any event there.
        meas = p_get(plant_out)
        c_set(ctrl_in, meas)
        out = c_get(ctrl_out)
        ts.append(t)
        hill.append(meas[:6])
        errs.append(out[6:12])
        at_stop = t >= stop - eps
        if pending and not at_stop:
            if t > 0.0:
                P.enterEventMode()
                C.enterEventMode()
            event_iteration(t)
            P.enterStepMode()
            C.enterStepMode()
        elif t == 0.0:  # (no event at the start: cannot happen with stop > 0)
            P.enterStepMode()
            C.enterStepMode()
        out = exchange(t)
        cost = out[2]
        f = p_get(f_l)
        qs.append(out[0])
        fs.append(math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]))
        if at_stop:
            break
        H = min(h, stop - t)
        c_event, c_term, c_early, c_last = c_step(t, H, True)
        if c_term:
            raise RuntimeError(f"controller: fmi3DoStep(t={t!r}, h={H!r}) asked to terminate")
        if c_early:
            if not (t < c_last < t + H):
                raise RuntimeError(f"controller: fmi3DoStep(t={t!r}, h={H!r}) returned early at "
                                   f"lastSuccessfulTime={c_last!r}, outside the step")
            early_return_times.append(c_last)
            t_next = c_last
        else:
            t_next = t + H
        p_event, p_term, p_early, p_last = p_step(t, t_next - t, True)
        if p_term or p_early:
            raise RuntimeError(f"plant: fmi3DoStep(t={t!r}, h={t_next - t!r}) returned "
                               f"terminateSimulation={p_term}, earlyReturn={p_early}, "
                               f"lastSuccessfulTime={p_last!r}")
        check_applied(t, True)  # (the plant should apply impulses in its event iteration only)
        pending = bool(c_event or p_event)
        t = t_next
        if abs(t - stop) < eps:
            t = stop
        steps += 1
        if progress is not None:
            progress(t, stop)
    return {"ts": ts, "hill": hill, "errs": errs, "qs": qs, "fs": fs, "impulses": impulses,
            "cost": cost, "steps": steps, "impulse_times": impulse_times,
            "applied_times": applied_times, "early_return_times": early_return_times,
            "applied_in_step_times": applied_in_step_times, "events": events}


# ---------------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------------

def rust_e(v: float) -> str:
    """Rust's `{:e}` for f64: the shortest digits that round-trip, e.g. 1e3, -4.930380657631324e-32,
    0e0, -0e0, NaN, inf (the format of the Rust master's trajectory.csv)."""
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    sign = "-" if math.copysign(1.0, v) < 0 else ""
    if v == 0.0:
        return f"{sign}0e0"
    _, digits, exp = Decimal(repr(abs(v))).as_tuple()  # repr: the shortest round-trip digits
    digits = list(digits)
    while len(digits) > 1 and digits[-1] == 0:
        digits.pop()
        exp += 1
    head, tail = str(digits[0]), "".join(map(str, digits[1:]))
    return f"{sign}{head}{'.' + tail if tail else ''}e{len(digits) - 1 + exp}"


def write_csv(path, r: RunResult):
    with open(path, "w") as f:
        f.write(CSV_HEADER + "\n")
        for k in range(len(r.t)):
            row = [f"{r.t[k]:.6f}"]
            row += [rust_e(float(v)) for v in (*r.hill[k], *r.e[k], r.q_m[k], r.f_ct[k])]
            f.write(",".join(row) + "\n")


def write_outputs(out_dir, r: RunResult):
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(out_dir / "trajectory.csv", r)
    params = {"plant": r.plant_parameters, "controller": r.controller_parameters,
              "comm_step": r.comm_step, "stop_time": r.stop}
    (out_dir / "parameters.json").write_text(json.dumps(params, indent=2, sort_keys=True))
    with open(out_dir / "impulses.csv", "w") as f:
        f.write("t,dv_x,dv_y,dv_z\n")
        for t, dv in zip(r.impulse_times, r.impulses):
            f.write(",".join([repr(float(t))] + [rust_e(float(v)) for v in dv]) + "\n")
    m = r.metrics()
    if m is not None:
        (out_dir / "metrics.json").write_text(json.dumps(m, indent=2))


def progress_printer():
    """A progress callback (t, stop) that prints the percentage done to stderr when it changes."""
    last = [-1]

    def progress(t, stop):
        pct = int(100 * t / stop)
        if pct != last[0]:
            last[0] = pct
            print(f"\r{pct:3d} %", end="", file=sys.stderr, flush=True)

    return progress


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Lorentz formation co-simulation through FMI 2.0 or 3.0 (fmpy master)")
    ap.add_argument("--scenario", default="scenarios/paper2_sec42_hybrid4_elliptic.toml")
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                    help="FMI version of the FMUs (default 2)")
    ap.add_argument("--event-mode", action="store_true",
                    help="FMI 3 only: event mode with early return at the impulses "
                         "(default: the FMI 2 protocol, steps cut at next_impulse_time)")
    ap.add_argument("--fmu-dir",
                    help="folder holding FormationPlant.fmu and HybridLqrController.fmu "
                         "(default target/fmu/fmi2 or target/fmu/fmi3)")
    ap.add_argument("--out", help="output folder (default results/<scenario name>_fmpy)")
    ap.add_argument("--comm-step", type=float, help="override the scenario's communication step [s]")
    ap.add_argument("--orbits", type=float, help="override the scenario's horizon [orbits]")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="FMU.NAME=VALUE",
                    help="override a parameter: plant.NAME=VALUE or controller.NAME=VALUE (repeatable)")
    ap.add_argument("--quiet", action="store_true", help="no progress output")
    args = ap.parse_args(argv)
    if args.event_mode and args.fmi != 3:
        ap.error("--event-mode needs --fmi 3")
    fmu_dir = args.fmu_dir or f"target/fmu/fmi{args.fmi}"

    sc = Scenario.load(args.scenario)
    progress = progress_printer()
    try:
        r = run(sc, fmu_dir, args.comm_step, args.orbits, args.overrides,
                None if args.quiet else progress, fmi=args.fmi, event_mode=args.event_mode)
    except Exception as e:
        print(f"\nfmpy_master: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        print("\r", end="", file=sys.stderr)
    suffix = "" if args.fmi == 2 else ("_fmi3_events" if args.event_mode else "_fmi3")
    out_dir = Path(args.out) if args.out else Path("results") / f"{sc.name}_fmpy{suffix}"
    write_outputs(out_dir, r)
    print(f"scenario        {sc.name}: {sc.description}")
    mode = "" if args.fmi == 2 else (", event mode" if args.event_mode else ", no event mode")
    print(f"FMI             {args.fmi}.0{mode}")
    print(f"horizon         {r.stop:.1f} s ({r.scenario.orbits} orbits), communication step {r.comm_step} s, "
          f"{r.steps} steps")
    if args.event_mode:
        print(f"events          {len(r.events)} event iterations, {r.early_returns} early returns")
    print(f"wall time       {r.wall:.3f} s ({1e6 * r.wall / max(r.steps, 1):.1f} us per step)")
    x = r.hill[-1]
    print(f"final rho_H     [{x[0]:.3f}, {x[1]:.3f}, {x[2]:.3f}] m")
    m = r.metrics()
    if m is not None:
        for key in ("cost", "rms_charge", "rms_lorentz", "impulse_rms", "rms_position",
                    "rms_velocity", "dv_per_orbit", "max_charge"):
            paper = sc.paper.get(key)
            print(f"{key:<16}{m[key]:>12.3e} {'' if paper is None else f'{paper:>12.3e}'}")
        print(f"impulses        {m['impulses']}")
    print(f"results         {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
