"""One closed-loop case: the master binary as a subprocess, its results in a folder.

A run of a sweep (`run_into`) writes into a temporary folder beside its final one and renames it
when complete, so a task killed midway leaves no half result (only a `.tmp-*` folder, which the
next sweep over the same folder removes). Each completed run folder holds:

- `status.json`: run index, status (`ok` or `failed`), the error message, exit status, seed,
  the binary's wall and CPU time, the command line;
- `parameters.json`, `metrics.json`: as written by the binary (`metrics.json` only when ok);
- `trajectory.parquet` with `--trajectories` (the binary's trajectory.csv converted by pyarrow);
- `stderr.txt` when the binary printed anything to stderr.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from . import resources

STATUS = "status.json"
ERROR_PREFIX = "formation: "


class RunInterrupted(RuntimeError):
    """The binary did not finish by itself (killed by a signal): not a result of the run; the
    task raises so that Dask retries it, and no run folder is written (a resume re-runs it)."""


@dataclass
class Options:
    """What every run of a case or a sweep passes to the binary besides its run index."""

    scenario: str
    sets: list[str] = field(default_factory=list)
    orbits: float | None = None
    comm_step: float | None = None
    trajectories: bool = False
    output_every: float | None = None

    def args(self) -> list[str]:
        a = ["--scenario", self.scenario]
        for s in self.sets:
            a += ["--set", s]
        if self.orbits is not None:
            a += ["--orbits", repr(float(self.orbits))]
        if self.comm_step is not None:
            a += ["--comm-step", repr(float(self.comm_step))]
        if self.trajectories:
            if self.output_every is not None:
                a += ["--output-every", repr(float(self.output_every))]
        else:
            a.append("--no-trajectory")
        return a

    def as_dict(self) -> dict:
        return {
            "sets": list(self.sets),
            "orbits": self.orbits,
            "comm_step": self.comm_step,
            "trajectories": self.trajectories,
            "output_every": self.output_every,
        }


def error_message(stderr: str, returncode: int) -> str:
    """The binary's `formation: <message>` (the last such line), else the exit status and the
    end of its stderr."""
    lines = [ln for ln in stderr.splitlines() if ln.startswith(ERROR_PREFIX)]
    if lines:
        msg = lines[-1][len(ERROR_PREFIX):].strip()
        # The FMUs' own error log lines ("[ERROR plant] ...") when the message does not carry them.
        logged = [ln.strip() for ln in stderr.splitlines() if ln.startswith("[ERROR")]
        extra = [ln for ln in logged if ln.split("] ", 1)[-1] not in msg]
        return msg + (" (" + "; ".join(extra) + ")" if extra else "")
    tail = stderr.strip().splitlines()[-3:]
    return f"exit status {returncode}" + (": " + " | ".join(tail) if tail else " (no message on stderr)")


def csv_to_parquet(csv: Path, parquet: Path) -> None:
    """The binary's trajectory.csv as a Parquet file (float64 columns, zstd)."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    table = pacsv.read_csv(csv)
    tmp = parquet.with_name(parquet.name + ".tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, parquet)


def load_json(path: Path):
    with open(path) as f:
        return json.load(f)


def run_into(k: int, opts: Options, runs_dir: str | os.PathLike) -> dict:
    """Run index `k` of a sweep into `runs_dir/run_k` (the Dask task; also `--rerun`).

    Returns the run's status record (also in `run_k/status.json`). A run whose completed folder
    exists is not run again: its record is returned. A failure of the run itself (non-zero exit
    status) is a result and is recorded; a binary killed by a signal raises `RunInterrupted`.
    """
    runs_dir = Path(runs_dir)
    final = runs_dir / f"run_{k}"
    if (final / STATUS).is_file():
        return load_json(final / STATUS)
    runs_dir.mkdir(parents=True, exist_ok=True)
    tmp = runs_dir / f".tmp-run_{k}-{uuid.uuid4().hex[:12]}"
    tmp.mkdir()
    try:
        record = _execute(k, opts, tmp)
        with open(tmp / STATUS, "w") as f:
            json.dump(record, f, indent=2)
        try:
            os.rename(tmp, final)
        except OSError:
            # Another attempt of the same run (a retry racing a presumed-dead worker) finished
            # first: keep its folder, which holds the same result.
            if (final / STATUS).is_file():
                shutil.rmtree(tmp, ignore_errors=True)
                return load_json(final / STATUS)
            raise
        return record
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _execute(k: int, opts: Options, out: Path) -> dict:
    exe = resources.binary()
    cmd = [str(exe), *opts.args(), "--fmu-dir", str(resources.fmu_dir()), "--out", str(out),
           "--run", str(k), "--quiet", "--no-plots"]
    t0, cpu0 = time.perf_counter(), _children_cpu()
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    # The binary's CPU time (a worker runs one task, so one child, at a time): wall well above it
    # means the run waited for a core.
    cpu = _children_cpu() - cpu0 if cpu0 is not None else None
    if p.returncode < 0:
        raise RunInterrupted(f"run {k}: {exe.name} was killed by signal {-p.returncode}")
    if p.stderr.strip():
        (out / "stderr.txt").write_text(p.stderr)
    params = load_json(out / "parameters.json") if (out / "parameters.json").is_file() else None
    ok = p.returncode == 0 and (out / "metrics.json").is_file()
    if p.returncode == 0 and not ok:
        error = f"{exe.name} exited 0 but wrote no metrics.json"
    else:
        error = None if ok else error_message(p.stderr, p.returncode)
    if ok and opts.trajectories:
        csv = out / "trajectory.csv"
        if not csv.is_file():
            ok, error = False, f"{exe.name} wrote no trajectory.csv"
        else:
            csv_to_parquet(csv, out / "trajectory.parquet")
            csv.unlink()
    return {
        "run": k,
        "status": "ok" if ok else "failed",
        "error": error,
        "returncode": p.returncode,
        "seed": params.get("seed") if params else None,
        "wall_time": wall,
        "cpu_time": cpu,
        "command": cmd,
    }


def _children_cpu() -> float | None:
    try:
        import resource
    except ImportError:  # not on Windows
        return None
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_case(opts: Options, out: Path, run: int | None = None, plots: bool = True,
             quiet: bool = False) -> int:
    """`python -m lorentz_formation run`: one case into `out`, the binary's output passed
    through; returns its exit status."""
    cmd = [str(resources.binary()), *opts.args(), "--fmu-dir", str(resources.fmu_dir()),
           "--out", str(out)]
    if run is not None:
        cmd += ["--run", str(run)]
    if not plots:
        cmd.append("--no-plots")
    if quiet:
        cmd.append("--quiet")
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL)
    if p.returncode == 0 and opts.trajectories and (out / "trajectory.csv").is_file():
        csv_to_parquet(out / "trajectory.csv", out / "trajectory.parquet")
    return p.returncode
