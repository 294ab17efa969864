"""Shared helpers of the Python FMU tests: the Rust core reference run and small utilities.

The reference is `examples/core_propagate.rs`: the plant model driven through the same
`ModelSlave<PlantModel>` the FMI 2.0 layer wraps (same variable table, same code path, no C ABI).
"""

from __future__ import annotations

import functools
import io
import os
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TARGET_DIR = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET_DIR.is_absolute():
    TARGET_DIR = ROOT / TARGET_DIR
CORE_EXE = TARGET_DIR / "release" / "examples" / "core_propagate"

#: Outputs the core example prints by default (after the time column).
DEFAULT_OUTPUTS = (
    "rho_x", "rho_y", "rho_z",
    "rhodot_x", "rhodot_y", "rhodot_z",
    "r_c_x", "r_c_y", "r_c_z",
    "v_c_x", "v_c_y", "v_c_z",
)

RHO = ("rho_x", "rho_y", "rho_z")


def run(cmd: list[str], timeout: float = 900.0) -> subprocess.CompletedProcess:
    """Runs a command in the project root; raises with its output when it fails."""
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(
            f"{' '.join(map(str, cmd))} failed with exit code {p.returncode}\n"
            f"--- stdout ---\n{p.stdout[-4000:]}\n--- stderr ---\n{p.stderr[-4000:]}"
        )
    return p


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return str(value)


@functools.lru_cache(maxsize=None)
def _core_cached(step: float, stop: float, sets: tuple, outputs: tuple) -> np.ndarray:
    cmd = [str(CORE_EXE), "--step", repr(float(step)), "--stop", repr(float(stop))]
    for name, value in sets:
        cmd += ["--set", f"{name}={_fmt(value)}"]
    cmd += ["--outputs", ",".join(outputs)]
    out = run(cmd, timeout=300).stdout
    data = np.genfromtxt(io.StringIO(out), delimiter=",", names=True, dtype=float)
    assert data.dtype.names == ("time", *outputs), data.dtype.names
    return data


def core_propagate(step: float, stop: float, sets: dict | None = None,
                   outputs: tuple[str, ...] = DEFAULT_OUTPUTS) -> np.ndarray:
    """Rust core run on the grid t_k = k*step, k = 0..round(stop/step); `sets` maps FMU
    variable names to values. Returns a structured array with fields time, *outputs.
    (The example must have been built: see the `core_exe` fixture.)"""
    key = tuple(sorted((sets or {}).items()))
    return _core_cached(float(step), float(stop), key, tuple(outputs))


def max_abs_dev(a: np.ndarray, b: np.ndarray, names) -> float:
    """Largest |a[name] - b[name]| over the given fields and all rows."""
    return max(float(np.max(np.abs(np.asarray(a[n]) - np.asarray(b[n])))) for n in names)
