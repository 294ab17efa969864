"""Session fixtures of the Python FMU tests: the FMUs built once, the Rust core reference, and the
Python package's wheel installed into its own venv (`pkg`)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import helpers


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Builds the FMUs once (`cargo run --release -p fmu_build`) into a private directory of this
    session, so that concurrent builds by other jobs cannot replace the files mid-test."""
    out = tmp_path_factory.mktemp("fmu")
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "run", "--release", "-p", "fmu_build", "--", "--out", str(out)])
    return out


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> str:
    """Path of the FMI 2.0 plant FMU."""
    path = fmu_dir / "fmi2" / "FormationPlant.fmu"
    assert path.is_file(), f"fmu_build did not produce {path}"
    return str(path)


@pytest.fixture(scope="session")
def core_exe(plant_fmu) -> Path:
    """Builds the core_propagate example once (after the FMU, from the same sources)."""
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "build", "--release", "--example", "core_propagate"])
    assert helpers.CORE_EXE.is_file()
    return helpers.CORE_EXE


@pytest.fixture(scope="session")
def formation_exe(fmu_dir, tmp_path_factory) -> Path:
    """The Rust master `lorentz-formation`, built once (after the FMUs, from the same sources) and
    copied to a private directory, so that concurrent builds cannot replace it between the runs."""
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "build", "--release", "-p", "lorentz_master", "--bin", "lorentz-formation"])
    built = helpers.TARGET_DIR / "release" / "lorentz-formation"
    assert built.is_file()
    exe = tmp_path_factory.mktemp("formation") / built.name
    shutil.copy2(built, exe)
    return exe


@pytest.fixture(scope="session")
def core(core_exe):
    """`helpers.core_propagate` once the example is built."""
    return helpers.core_propagate


class InstalledPackage:
    """The lorentz_formation wheel installed into its own venv, run as a user would: from a
    temporary working folder, with PATH holding only the venv and the system, and no variable
    pointing into the checkout."""

    def __init__(self, venv: Path, wheel: Path):
        self.venv, self.wheel = venv, wheel
        self.python = venv / "bin" / "python"
        self.binary = venv / "bin" / "lorentz-formation"
        drop = ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "LORENTZ_FORMATION_BIN",
                "LORENTZ_FORMATION_FMU_DIR", "CARGO_TARGET_DIR")
        self.env = {k: v for k, v in os.environ.items() if k not in drop}
        self.env["PATH"] = f"{venv / 'bin'}:/usr/bin:/bin"

    def run(self, args, cwd, check=True, timeout=600, **kw) -> subprocess.CompletedProcess:
        """`args` from the venv (`python ...` is the venv's python) in `cwd`."""
        args = [str(self.python) if a == "python" else str(a) for a in args]
        p = subprocess.run(args, cwd=cwd, env=self.env, capture_output=True, text=True,
                           timeout=timeout, **kw)
        if check and p.returncode != 0:
            raise AssertionError(f"{' '.join(args)} exited {p.returncode}\n--- stdout ---\n"
                                 f"{p.stdout[-4000:]}\n--- stderr ---\n{p.stderr[-4000:]}")
        return p


@pytest.fixture(scope="session")
def pkg() -> InstalledPackage:
    """scripts/build_wheel.sh's wheel installed into a fresh venv target/pkg-venv (its
    dependencies from PyPI, held to the versions of requirements.txt)."""
    out = helpers.run(["bash", "scripts/build_wheel.sh"], timeout=1800).stdout.strip().splitlines()
    wheel = Path(out[-1])
    assert wheel.is_file(), f"scripts/build_wheel.sh printed {out[-1]!r}, not a wheel"
    venv = helpers.TARGET_DIR / "pkg-venv"
    helpers.run([sys.executable, "-m", "venv", "--clear", str(venv)])
    helpers.run([str(venv / "bin" / "pip"), "install", "-q", "--disable-pip-version-check",
                 "-c", str(helpers.ROOT / "tests" / "python" / "requirements.txt"), str(wheel)],
                timeout=1200)
    return InstalledPackage(venv, wheel)
