"""Session fixtures of the Python FMU tests: the FMUs built once and the Rust core reference."""

from __future__ import annotations

import shutil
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
def core(core_exe):
    """`helpers.core_propagate` once the example is built."""
    return helpers.core_propagate
