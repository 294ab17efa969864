#!/usr/bin/env python3
"""Throughput of Monte Carlo sweeps (not a test): runs per minute of 10-orbit closed-loop cases
at a 0.1 s communication step, serial and on a 2-worker Dask LocalCluster, the speed-up, and the
per-run engine overhead.

    scripts/build_wheel.sh && target/pkg-venv/bin/python benches/sweep.py   # the installed wheel
    .venv/bin/python benches/sweep.py                                         # a checkout's build
    .venv/bin/python benches/sweep.py --runs 16 --serial-runs 4 --json /tmp/sweep_bench.json

With the package not installed, it runs python/src against target/release/lorentz-formation and
target/fmu/fmi2 (`cargo build --release -p lorentz_master && cargo run --release -p fmu_build`).

The runs are those of `python -m lorentz_formation sweep` (`lorentz_formation.case.run_into`: the
binary as a subprocess with --run K, --no-trajectory, into its own folder): serial, one after the
other in this process; Dask, on a LocalCluster of --workers single-threaded worker processes,
started and warmed (one task on each worker) before the clock runs. Figures:

* runs/min: runs / wall time (Dask: first submit to last result, cluster start excluded; its
  start is printed apart);
* binary time: the mean wall time of the binary's subprocess per run (as the tasks measured it),
  and its CPU time: wall / CPU above 1 means the run waited for a core (other load);
* engine overhead per run: Dask wall x workers / runs - the mean binary time of the same runs
  (scheduling, serialisation, the task's own file work, idle workers at the end).

The machine has 2 cores: the speed-up is at most 2 there, and any other load on the machine
(uptime's load average is printed) comes off it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The default: the packaged Monte Carlo scenario (initial offset, field, Greenwich angle,
#: actuator and start-phase dispersions around paper 2 Sec. 4.2), 10 orbits at 0.1 s.
SCENARIO = "montecarlo_sec42_hybrid4_elliptic"


def import_package():
    """lorentz_formation as installed, else python/src with the checkout's build outputs."""
    try:
        import lorentz_formation
        lorentz_formation.binary(), lorentz_formation.fmu_dir()
        return lorentz_formation, "installed package"
    except Exception:
        pass
    sys.path.insert(0, str(ROOT / "python" / "src"))
    os.environ.setdefault("LORENTZ_FORMATION_BIN", str(ROOT / "target" / "release" / "lorentz-formation"))
    os.environ.setdefault("LORENTZ_FORMATION_FMU_DIR", str(ROOT / "target" / "fmu" / "fmi2"))
    # Dask's worker processes import the package too.
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "python" / "src"),
                                                             os.environ.get("PYTHONPATH")]))
    for name in [m for m in sys.modules if m == "lorentz_formation" or m.startswith("lorentz_formation.")]:
        del sys.modules[name]
    import lorentz_formation

    lorentz_formation.binary(), lorentz_formation.fmu_dir()
    return lorentz_formation, "checkout (python/src, target/release/lorentz-formation, target/fmu/fmi2)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=SCENARIO,
                    help=f"a scenario file with [dispersions], or a packaged scenario's name (default {SCENARIO})")
    ap.add_argument("--orbits", type=float, default=10.0)
    ap.add_argument("--comm-step", type=float, default=0.1)
    ap.add_argument("--runs", type=int, default=12, help="runs on Dask (default 12)")
    ap.add_argument("--serial-runs", type=int, default=4, help="runs one after the other (default 4)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args()

    lf, source = import_package()
    from distributed import Client, LocalCluster, wait

    from lorentz_formation.case import Options, load_json, run_into
    from lorentz_formation.sweep import execute, prepare

    work = Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    try:
        try:
            scenario = lf.scenario(args.scenario)
        except Exception:
            scenario = ROOT / "scenarios" / f"{args.scenario}.toml"  # a checkout's (not packaged here)
        opts = Options(scenario=str(scenario), orbits=args.orbits, comm_step=args.comm_step)
        print(f"package: {source}; binary {lf.binary()}; scenario {scenario}")
        print(f"{args.orbits:g} orbits at {args.comm_step:g} s; load average {os.getloadavg()[0]:.2f} "
              f"on {os.cpu_count()} cores")

        # Serial: the runs one after the other (indices past the Dask ones, same cost).
        serial_dir = work / "serial"
        t0 = time.perf_counter()
        recs = [run_into(args.runs + k, opts, serial_dir) for k in range(args.serial_runs)]
        serial_wall = time.perf_counter() - t0
        bad = [r for r in recs if r["status"] != "ok"]
        if bad:
            raise SystemExit(f"serial run {bad[0]['run']} failed: {bad[0]['error']}")
        serial_bin = statistics.mean(r["wall_time"] for r in recs)
        serial_cpu = statistics.mean(r["cpu_time"] for r in recs)

        # Dask: a warmed LocalCluster, then the sweep's own execute() on it.
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        client.wait_for_workers(args.workers)
        start_time = time.perf_counter() - t0
        try:
            warm = [client.submit(lambda: __import__("lorentz_formation.case").__name__, pure=False,
                                  workers=[w]) for w in client.scheduler_info()["workers"]]
            wait(warm)
            sw = prepare(scenario, work / "dask", opts, resume=False)
            t0 = time.perf_counter()
            errors = execute(sw, args.runs, progress=False, client=client)
            dask_wall = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        if errors:
            raise SystemExit(f"Dask task failed: {next(iter(errors.values()))['error']}")
        dask_recs = [load_json(sw.runs_dir / f"run_{k}" / "status.json") for k in range(args.runs)]
        bad = [r for r in dask_recs if r["status"] != "ok"]
        if bad:
            raise SystemExit(f"run {bad[0]['run']} failed: {bad[0]['error']}")
        dask_bin = statistics.mean(r["wall_time"] for r in dask_recs)
        dask_cpu = statistics.mean(r["cpu_time"] for r in dask_recs)

        serial_rate = 60 * args.serial_runs / serial_wall
        dask_rate = 60 * args.runs / dask_wall
        overhead = dask_wall * args.workers / args.runs - dask_bin
        figures = {
            "orbits": args.orbits, "comm_step": args.comm_step, "workers": args.workers,
            "serial_runs": args.serial_runs, "dask_runs": args.runs,
            "serial_runs_per_min": serial_rate, "dask_runs_per_min": dask_rate,
            "speedup": dask_rate / serial_rate,
            "serial_binary_s": serial_bin, "serial_per_run_s": serial_wall / args.serial_runs,
            "serial_binary_cpu_s": serial_cpu, "dask_binary_cpu_s": dask_cpu,
            "dask_binary_s": dask_bin, "dask_wall_s": dask_wall,
            "engine_overhead_per_run_s": overhead, "cluster_start_s": start_time,
            "load_average": os.getloadavg()[0],
        }
        print(f"serial        {serial_rate:7.1f} runs/min  ({args.serial_runs} runs, {serial_wall / args.serial_runs:.3f} s "
              f"per run, binary {serial_bin:.3f} s)")
        print(f"Dask x{args.workers}       {dask_rate:7.1f} runs/min  ({args.runs} runs in {dask_wall:.2f} s, "
              f"binary {dask_bin:.3f} s per run; cluster start {start_time:.2f} s, not counted)")
        print(f"speed-up      {dask_rate / serial_rate:7.2f}")
        print(f"engine overhead per run  {overhead * 1e3:.1f} ms  (Dask wall x workers / runs - binary time; "
              f"{100 * overhead / dask_bin:.1f} % of a run)")
        print(f"binary wall / CPU time: serial {serial_bin / serial_cpu:.2f}, Dask {dask_bin / dask_cpu:.2f} "
              "(above 1: the runs waited for a core, i.e. other load on the machine)")
        if args.json:
            args.json.write_text(json.dumps(figures, indent=2))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
