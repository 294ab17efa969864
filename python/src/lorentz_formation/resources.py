"""Where the installed package keeps its parts: the master binary, the FMUs, the scenarios.

The wheel installs the Rust master `lorentz-formation` as a script (maturin's `bin` bindings:
`<venv>/bin/lorentz-formation`), and carries the two FMI 2.0 FMUs and the scenario files as
package data (`lorentz_formation/fmus/*.fmu`, `lorentz_formation/scenarios/*.toml`).

Two environment variables point elsewhere, e.g. at a checkout's build outputs during
development: ``LORENTZ_FORMATION_BIN`` (the binary) and ``LORENTZ_FORMATION_FMU_DIR`` (a folder
holding FormationPlant.fmu and HybridLqrController.fmu).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import sysconfig
from importlib import resources
from pathlib import Path

#: The master binary's name (the `[[bin]]` of the Rust crate master/).
BINARY = "lorentz-formation"
#: The FMUs the master loads from its --fmu-dir.
FMUS = ("FormationPlant.fmu", "HybridLqrController.fmu")
BIN_ENV = "LORENTZ_FORMATION_BIN"
FMU_ENV = "LORENTZ_FORMATION_FMU_DIR"


class ResourceError(RuntimeError):
    """A part of the package is missing (a broken install, or a wrong override)."""


def _script_dirs() -> list[Path]:
    """The scripts folders a wheel's binaries can be installed into, for this interpreter."""
    dirs: list[Path] = []
    for scheme in (None, f"{os.name}_user"):
        try:
            p = sysconfig.get_path("scripts") if scheme is None else sysconfig.get_path("scripts", scheme)
        except KeyError:
            continue
        if p and Path(p) not in dirs:
            dirs.append(Path(p))
    # A venv's interpreter sits in its scripts folder even when sysconfig says otherwise.
    exe_dir = Path(sys.executable).parent
    if exe_dir not in dirs:
        dirs.append(exe_dir)
    return dirs


def binary() -> Path:
    """The path of the `lorentz-formation` master binary.

    Order: ``$LORENTZ_FORMATION_BIN``; the interpreter's scripts folder (where pip put the
    wheel's binary); ``PATH``.
    """
    override = os.environ.get(BIN_ENV)
    if override:
        p = Path(override)
        if not (p.is_file() and os.access(p, os.X_OK)):
            raise ResourceError(f"{BIN_ENV}={override} is not an executable file")
        return p.resolve()
    exe = BINARY + (".exe" if os.name == "nt" else "")
    for d in _script_dirs():
        p = d / exe
        if p.is_file() and os.access(p, os.X_OK):
            return p
    found = shutil.which(BINARY)
    if found:
        return Path(found)
    raise ResourceError(
        f"the master binary {BINARY!r} was not found in {', '.join(map(str, _script_dirs()))} nor on PATH; "
        f"install the lorentz-formation wheel (pip install lorentz_formation-*.whl), "
        f"or set {BIN_ENV} to a built binary (cargo build --release -p lorentz_master)"
    )


def _package_dir(name: str) -> Path:
    """A data folder of the installed package as a file system path."""
    t = resources.files("lorentz_formation").joinpath(name)
    if not isinstance(t, Path):
        raise ResourceError(
            f"lorentz_formation/{name} is not on the file system ({t!r}); install the wheel with pip "
            "(the master needs real files)"
        )
    return t


def fmu_dir() -> Path:
    """The folder holding FormationPlant.fmu and HybridLqrController.fmu (checked)."""
    override = os.environ.get(FMU_ENV)
    d = Path(override).resolve() if override else _package_dir("fmus")
    missing = [f for f in FMUS if not (d / f).is_file()]
    if missing:
        where = f"{FMU_ENV}={override}" if override else f"the installed package ({d})"
        raise ResourceError(
            f"{', '.join(missing)} missing in {where}; build the wheel with scripts/build_wheel.sh "
            "(it packs the FMUs), or point " + FMU_ENV + " at target/fmu/fmi2 of a checkout"
        )
    return d


def scenario_dir() -> Path:
    """The folder of the packaged scenario files."""
    return _package_dir("scenarios")


def packaged_scenarios() -> list[str]:
    """Names of the packaged scenarios (file names without .toml)."""
    d = scenario_dir()
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def scenario(name_or_path: str | os.PathLike) -> Path:
    """A scenario file: an existing path, or the name of a packaged scenario (with or without .toml)."""
    p = Path(name_or_path)
    if p.is_file():
        return p.resolve()
    stem = p.name[:-5] if p.name.endswith(".toml") else p.name
    if p.parent == Path(".") or str(p.parent) == "":
        packaged = scenario_dir() / f"{stem}.toml"
        if packaged.is_file():
            return packaged
    names = packaged_scenarios()
    raise ResourceError(
        f"scenario {str(name_or_path)!r} is neither a file nor a packaged scenario; packaged: "
        + (", ".join(names) if names else "(none: the package data is missing)")
    )


def sha256(path: Path) -> str:
    """Hex SHA-256 of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
