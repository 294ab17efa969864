"""Monte Carlo sweeps of the closed loop on Dask distributed.

One task per run index K: the worker calls the master binary with `--run K` (the scenario's
`[dispersions]` for K, which derive only from the dispersion seed and K) as a subprocess into
`<out>/runs/run_K` (see `case.run_into`). The client waits with `distributed.as_completed`,
shows a counter on stderr, and writes `runs.parquet`, `summary.json`, `summary.md` and the PNG
plots (see `report`). No scheduler of our own: a `LocalCluster` by default, or the cluster at
`--scheduler tcp://HOST:PORT`.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import sys
import time
import tomllib
import uuid
from dataclasses import dataclass
from pathlib import Path

from . import __version__, report, resources
from .case import STATUS, Options, load_json, run_into

CONFIG = "sweep.json"
SCENARIO_COPY = "scenario.toml"
#: Retries of a task that raised (a binary killed by a signal, an I/O error); a worker that
#: dies is handled by the scheduler, which reschedules its tasks (distributed.scheduler.allowed-failures).
RETRIES = 2


class SweepError(RuntimeError):
    """A sweep that cannot start (bad folder, contradicting settings)."""


@dataclass
class Sweep:
    out: Path
    scenario: Path  # the scenario as given (a copy goes into out/scenario.toml)
    opts: Options  # options as given on the command line (scenario replaced by the copy)

    @property
    def runs_dir(self) -> Path:
        return self.out / "runs"


def dispersion_table(scenario: Path) -> dict:
    """The scenario's [dispersions] table (Python needs only its seed and runs)."""
    with open(scenario, "rb") as f:
        data = tomllib.load(f)
    return data.get("dispersions") or {}


def scenario_name(scenario: Path) -> str:
    with open(scenario, "rb") as f:
        data = tomllib.load(f)
    return str(data.get("name") or scenario.stem)


def _settings(opts: Options, scenario_text: bytes) -> dict:
    import hashlib

    return {**opts.as_dict(), "scenario_sha256": hashlib.sha256(scenario_text).hexdigest()}


def prepare(scenario: Path, out: Path, opts: Options, resume: bool) -> Sweep:
    """Creates or checks the sweep folder: `sweep.json` (the settings) and `scenario.toml` (the
    scenario's copy the workers run). An existing sweep is resumed only with the same settings."""
    text = scenario.read_bytes()
    settings = _settings(opts, text)
    cfg_path = out / CONFIG
    if cfg_path.is_file():
        old = load_json(cfg_path)
        diff = {k: (old.get("settings", {}).get(k), v) for k, v in settings.items()
                if old.get("settings", {}).get(k) != v}
        if diff:
            lines = "; ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in diff.items())
            raise SweepError(
                f"{out} holds a sweep with other settings ({lines}); resume it with its settings, "
                "or choose another --out"
            )
    elif resume:
        raise SweepError(f"--resume: {out} holds no sweep ({CONFIG} missing)")
    elif out.exists() and any(out.iterdir()):
        raise SweepError(f"{out} exists and is not a sweep folder ({CONFIG} missing); choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    if not cfg_path.is_file():  # first, so that the folder is a sweep folder from here on
        cfg = {
            "scenario": str(scenario),
            "scenario_name": scenario_name(scenario),
            "dispersions_seed": dispersion_table(scenario).get("seed"),
            "settings": settings,
            "package_version": __version__,
        }
        cfg_path.write_text(json.dumps(cfg, indent=2))
    (out / "runs").mkdir(exist_ok=True)
    copy = out / SCENARIO_COPY
    if not copy.is_file():
        copy.write_bytes(text)
    remove_leftovers(out / "runs")
    worker_opts = Options(**{**opts.__dict__, "scenario": str(copy.resolve())})
    return Sweep(out=out.resolve(), scenario=scenario, opts=worker_opts)


def remove_leftovers(runs_dir: Path) -> None:
    """Removes the temporary folders of tasks killed before their rename (called when no task of
    this sweep runs: before the sweep and after its last result)."""
    for tmp in runs_dir.glob(".tmp-run_*"):
        shutil.rmtree(tmp, ignore_errors=True)


def completed(sw: Sweep, n: int) -> set[int]:
    return {k for k in range(n) if (sw.runs_dir / f"run_{k}" / STATUS).is_file()}


class Progress:
    """A counter on stderr: done/total, failed, rate, ETA (a line per 10 % when not a tty)."""

    def __init__(self, total: int, skipped: int, stream=sys.stderr):
        self.total, self.done, self.failed, self.stream = total, skipped, 0, stream
        self.start, self.new = time.perf_counter(), 0
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.next_line = 0
        self.show(force=True)

    def add(self, failed: bool) -> None:
        self.done += 1
        self.new += 1
        self.failed += int(failed)
        self.show()

    def show(self, force: bool = False) -> None:
        el = time.perf_counter() - self.start
        rate = self.new / el if el > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "-"
        msg = (f"sweep: {self.done}/{self.total} runs ({self.failed} failed), "
               f"{rate * 60:.0f} runs/min, eta {eta}")
        if self.tty:
            self.stream.write("\r" + msg + ("\n" if self.done >= self.total else ""))
            self.stream.flush()
        elif force or self.done >= self.next_line or self.done >= self.total:
            self.stream.write(msg + "\n")
            self.stream.flush()
            self.next_line = self.done + max(1, self.total // 10)


def client_for(scheduler: str | None, workers: int | None):
    """A `distributed.Client`: to the scheduler at `scheduler`, else on a new LocalCluster of
    one single-threaded worker process per core (or `workers`)."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def execute(sw: Sweep, n: int, scheduler: str | None = None, workers: int | None = None,
            progress: bool = True, client=None) -> dict[int, dict]:
    """Runs the missing runs of 0..n-1 on Dask (on `client` when given, else on a client of
    `client_for`); returns the error records of tasks that raised after their retries (their
    runs have no folder, a resume re-runs them)."""
    from distributed import as_completed

    todo = [k for k in range(n) if k not in completed(sw, n)]
    bar = Progress(n, n - len(todo), stream=sys.stderr if progress else io.StringIO())
    errors: dict[int, dict] = {}
    if not todo:
        return errors
    own = client is None
    if own:
        client, cluster = client_for(scheduler, workers)
    try:
        token = uuid.uuid4().hex[:8]
        futures = {
            client.submit(run_into, k, sw.opts, str(sw.runs_dir), key=f"lorentz-run-{token}-{k}",
                          retries=RETRIES, pure=False): k
            for k in todo
        }
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                rec = fut.result()
                failed = rec["status"] != "ok"
            except Exception as e:  # the task raised after its retries
                errors[k] = {"run": k, "status": "failed", "error": f"task error: {type(e).__name__}: {e}",
                             "seed": None, "wall_time": None}
                failed = True
            bar.add(failed)
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return errors


def collect(sw: Sweep, n: int, errors: dict[int, dict]) -> list[dict]:
    """One row per run: index, seed, status, error, wall time, dispersed parameters, metrics."""
    sweep_seed = load_json(sw.out / CONFIG).get("dispersions_seed")
    rows = []
    for k in range(n):
        d = sw.runs_dir / f"run_{k}"
        if (d / STATUS).is_file():
            st = load_json(d / STATUS)
            params = load_json(d / "parameters.json") if (d / "parameters.json").is_file() else {}
            metrics = load_json(d / "metrics.json") if (d / "metrics.json").is_file() else {}
        else:
            st = errors.get(k) or {"run": k, "status": "failed", "error": "no result", "seed": None,
                                   "wall_time": None}
            params, metrics = {}, {}
        seed = st.get("seed")
        if seed is None:
            seed = params.get("seed", sweep_seed)
        rows.append({
            "run": k,
            "seed": seed,
            "status": st["status"],
            "error": st.get("error"),
            "wall_time": st.get("wall_time"),
            "cpu_time": st.get("cpu_time"),
            "dispersed": params.get("dispersed") or {},
            "metrics": metrics,
        })
    return rows


def run_sweep(scenario: Path, out: Path, n: int, opts: Options, scheduler: str | None = None,
              workers: int | None = None, resume: bool = False, progress: bool = True) -> dict:
    """The whole sweep: prepare the folder, run on Dask, write runs.parquet, the summary and the
    plots. Returns the summary."""
    if n < 1:
        raise SweepError(f"--runs must be at least 1 (got {n})")
    # Fail before starting a cluster when the binary or the FMUs are missing here.
    resources.binary()
    resources.fmu_dir()
    sw = prepare(scenario, out, opts, resume)
    t0 = time.perf_counter()
    errors = execute(sw, n, scheduler, workers, progress)
    wall = time.perf_counter() - t0
    remove_leftovers(sw.runs_dir)
    rows = collect(sw, n, errors)
    cfg = load_json(sw.out / CONFIG)
    return report.write(sw.out, rows, cfg, wall)


def rerun(out: Path, k: int, scenario: Path | None, opts: Options | None) -> tuple[dict, list[str]]:
    """`--rerun K`: run K alone, serially, with the sweep's settings, into `out/reruns/run_K`,
    and compares its metrics with the sweep's run K exactly. Returns (record, differences);
    differences is empty when equal, or holds one note when the sweep has no run K."""
    cfg_path = out / CONFIG
    if cfg_path.is_file():
        cfg = load_json(cfg_path)
        settings = cfg["settings"]
        if opts is not None:
            given = {k2: v for k2, v in opts.as_dict().items() if v not in (None, [], False)}
            clash = {k2: (settings.get(k2), v) for k2, v in given.items() if settings.get(k2) != v}
            if clash:
                raise SweepError(
                    f"--rerun takes the sweep's settings from {cfg_path}; given ones differ: "
                    + "; ".join(f"{a}: {b!r} in the sweep, {c!r} given" for a, (b, c) in clash.items())
                )
        sc = out / SCENARIO_COPY
        ropts = Options(scenario=str(sc.resolve()), **{k2: settings[k2] for k2 in
                        ("sets", "orbits", "comm_step", "trajectories", "output_every")})
    else:
        if scenario is None or opts is None:
            raise SweepError(f"--rerun: {out} holds no sweep ({CONFIG} missing) and no scenario was given")
        ropts = Options(**{**opts.__dict__, "scenario": str(scenario)})
    dest = out / "reruns"
    if (dest / f"run_{k}").exists():
        shutil.rmtree(dest / f"run_{k}")
    rec = run_into(k, ropts, dest)
    mine = dest / f"run_{k}"
    theirs = out / "runs" / f"run_{k}"
    if not (theirs / STATUS).is_file():
        return rec, [f"the sweep in {out} has no completed run {k} to compare with"]
    return rec, compare(theirs, mine)


def compare(a: Path, b: Path) -> list[str]:
    """Differences between two run folders: status, error, and every metric exactly (floats by
    equality of their parsed JSON values, which serde_json writes round-trip exact)."""
    sa, sb = load_json(a / STATUS), load_json(b / STATUS)
    diffs = []
    for key in ("status", "error", "seed"):
        if sa.get(key) != sb.get(key):
            diffs.append(f"{key}: {sa.get(key)!r} in {a}, {sb.get(key)!r} in {b}")
    ma = load_json(a / "metrics.json") if (a / "metrics.json").is_file() else None
    mb = load_json(b / "metrics.json") if (b / "metrics.json").is_file() else None
    if (ma is None) != (mb is None):
        diffs.append(f"metrics.json in only one of {a}, {b}")
    elif ma is not None:
        for key in sorted(set(ma) | set(mb)):
            if ma.get(key) != mb.get(key):
                diffs.append(f"{key}: {ma.get(key)!r} (sweep) != {mb.get(key)!r} (rerun)")
    pa = load_json(a / "parameters.json") if (a / "parameters.json").is_file() else None
    pb = load_json(b / "parameters.json") if (b / "parameters.json").is_file() else None
    if pa is not None and pb is not None and pa.get("dispersed") != pb.get("dispersed"):
        diffs.append(f"dispersed parameters: {pa.get('dispersed')} (sweep) != {pb.get('dispersed')} (rerun)")
    return diffs
