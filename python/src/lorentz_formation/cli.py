"""Command line: `python -m lorentz_formation {run,sweep,info}`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import __version__, resources
from .case import Options, load_json, run_case
from .resources import ResourceError
from .sweep import SweepError, dispersion_table, rerun, run_sweep, scenario_name


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO",
                   help="a scenario file, or the name of a packaged scenario (see `info`)")
    p.add_argument("--out", type=Path, metavar="DIR", help="output folder")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="FMU.NAME=VALUE",
                   help="override a parameter (FMU: plant or controller; repeatable)")
    p.add_argument("--orbits", type=float, metavar="X", help="horizon in orbits (default: the scenario's)")
    p.add_argument("--comm-step", type=float, metavar="S", help="communication step [s] (default: the scenario's)")
    p.add_argument("--output-every", type=float, metavar="S",
                   help="trajectory decimation [s] (the binary's default 10; 0: every communication point)")


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lorentz_formation", description=__doc__)
    ap.add_argument("--version", action="version", version=f"lorentz-formation {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one closed-loop case")
    _common(r)
    r.add_argument("--run", type=int, metavar="K", help="apply the scenario's [dispersions] for run index K")
    r.add_argument("--no-trajectory", action="store_true", help="write no trajectory")
    r.add_argument("--no-plots", action="store_true", help="write no PNG plots")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    s = sub.add_parser("sweep", help="a Monte Carlo sweep on Dask distributed")
    _common(s)
    s.add_argument("--runs", type=int, metavar="N", help="number of runs (default: [dispersions].runs)")
    s.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler (default: a LocalCluster on this machine)")
    s.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the LocalCluster (default: one per core)")
    s.add_argument("--trajectories", action="store_true",
                   help="keep each run's trajectory (runs/run_K/trajectory.parquet)")
    s.add_argument("--rerun", type=int, metavar="K",
                   help="run K alone (serially, no Dask) with the sweep's settings and compare its metrics")
    s.add_argument("--resume", action="store_true",
                   help="resume the sweep in --out (also the default when it exists): skip completed runs")
    s.add_argument("--no-progress", action="store_true", help="no progress counter on stderr")

    i = sub.add_parser("info", help="where the binary, the FMUs and the packaged scenarios are")
    i.add_argument("--json", action="store_true", help="as JSON")
    return ap


def _options(a, trajectories: bool) -> Options:
    return Options(scenario="", sets=list(a.sets), orbits=a.orbits, comm_step=a.comm_step,
                   trajectories=trajectories, output_every=a.output_every)


def main(argv: list[str] | None = None) -> int:
    a = parser().parse_args(argv)
    try:
        if a.command == "info":
            return _info(a.json)
        if a.command == "run":
            return _run(a)
        return _sweep(a)
    except (ResourceError, SweepError, OSError, ValueError) as e:
        print(f"lorentz_formation: {e}", file=sys.stderr)
        return 2


def _info(as_json: bool) -> int:
    if as_json:
        print(json.dumps({
            "version": __version__,
            "binary": str(resources.binary()),
            "fmu_dir": str(resources.fmu_dir()),
            "scenario_dir": str(resources.scenario_dir()),
            "scenarios": resources.packaged_scenarios(),
        }, indent=2))
        return 0
    print(f"version    {__version__}")
    for label, get in (("binary", resources.binary), ("fmu dir", resources.fmu_dir),
                       ("scenarios", resources.scenario_dir)):
        try:
            print(f"{label:<10} {get()}")
        except ResourceError as e:
            print(f"{label:<10} MISSING: {e}")
    for name in resources.packaged_scenarios():
        print(f"  {name}")
    return 0


def _run(a) -> int:
    sc = resources.scenario(a.scenario)
    opts = _options(a, trajectories=not a.no_trajectory)
    opts.scenario = str(sc)
    out = a.out or Path("results") / scenario_name(sc)
    return run_case(opts, out, run=a.run, plots=not a.no_plots, quiet=a.quiet)


def _sweep(a) -> int:
    out = a.out
    if a.rerun is not None:
        if a.rerun < 0:
            raise SweepError(f"--rerun must be a run index >= 0 (got {a.rerun})")
        try:
            sc = resources.scenario(a.scenario)
        except ResourceError:
            if out is None:
                raise
            sc = None  # the sweep folder's copy is what runs
        out = out or Path("results") / f"{scenario_name(sc)}_mc"
        opts = _options(a, trajectories=a.trajectories)
        rec, diffs = rerun(out, a.rerun, sc, opts)
        d = out / "reruns" / f"run_{a.rerun}"
        print(f"run {a.rerun}: {rec['status']}" + (f" ({rec['error']})" if rec.get("error") else "")
              + f", seed {rec.get('seed')}, {rec['wall_time']:.3f} s, in {d}")
        if (d / "metrics.json").is_file():
            for k, v in load_json(d / "metrics.json").items():
                print(f"  {k:<18} {json.dumps(v)}")
        if not diffs:
            print(f"run {a.rerun} reproduces the sweep's run {a.rerun} bit for bit "
                  f"({out / 'runs' / f'run_{a.rerun}'})")
            return 0
        if len(diffs) == 1 and diffs[0].startswith("the sweep in"):
            print(diffs[0])
            return 0
        print(f"run {a.rerun} differs from the sweep's:", file=sys.stderr)
        for line in diffs:
            print(f"  {line}", file=sys.stderr)
        return 1

    sc = resources.scenario(a.scenario)
    disp = dispersion_table(sc)
    if not disp:
        raise SweepError(f"{sc} has no [dispersions] table: every run would be the nominal case")
    n = a.runs if a.runs is not None else disp.get("runs")
    if n is None:
        raise SweepError("give --runs N (the scenario's [dispersions] has no runs)")
    if a.scheduler and a.workers:
        print("lorentz_formation: --workers is for the LocalCluster; ignored with --scheduler",
              file=sys.stderr)
    out = out or Path("results") / f"{scenario_name(sc)}_mc"
    opts = _options(a, trajectories=a.trajectories)
    opts.scenario = str(sc)
    summary = run_sweep(sc, out, int(n), opts, scheduler=a.scheduler,
                        workers=None if a.scheduler else a.workers, resume=a.resume,
                        progress=not a.no_progress)
    rp = summary["metrics"].get("rms_position", {})
    print(f"{summary['runs']} runs: {summary['ok']} ok, {summary['failed']} failed; "
          f"RMS position error mean {rp.get('mean')}, p99 {rp.get('p99')} m; results in {out}")
    return 0
