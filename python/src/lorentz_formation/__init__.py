"""Lorentz-augmented spacecraft formation flight: the FMI 2.0 FMUs, the Rust closed-loop master
`lorentz-formation`, and Monte Carlo sweeps of the closed loop on Dask distributed.

`python -m lorentz_formation run SCENARIO` runs one case; `python -m lorentz_formation sweep
SCENARIO --runs N` a Monte Carlo sweep (see python/README.md).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lorentz-formation")
except PackageNotFoundError:  # run from a checkout (PYTHONPATH=python/src)
    __version__ = "0+checkout"

from .resources import binary, fmu_dir, packaged_scenarios, scenario  # noqa: E402

__all__ = ["__version__", "binary", "fmu_dir", "packaged_scenarios", "scenario"]
