"""Monte Carlo sweeps of the installed package (`python -m lorentz_formation sweep`) on Dask
distributed: a 2-worker LocalCluster and a real `dask scheduler` with two `dask worker`s give the
same per-run metrics as serial runs of the same indices, bit for bit; a worker killed mid-sweep
loses nothing; --rerun reproduces a run exactly; failed runs are recorded; resume skips what is
done. Everything runs from the wheel's venv (the `pkg` fixture, conftest.py) in temporary folders.
1-orbit runs (~0.2 s each) keep the module short."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "paper2_sec42_hybrid4_elliptic.toml"
DISPERSIONS = """
[dispersions]
seed = 20261218
[dispersions.parameters]
"deputy_offset.x" = { dist = "normal", sigma = 16.67 }
"plant.B0" = { dist = "uniform", low = -0.05, high = 0.05, mode = "scale" }
"shared.greenwich_angle0" = { dist = "uniform", low = 0.0, high = 6.283185307179586, mode = "set" }
"""
#: Chief eccentricities the plant refuses: every run fails in the FMU.
HYPERBOLIC = """
[dispersions]
seed = 7
[dispersions.parameters]
"plant.chief_e" = { dist = "uniform", low = 1.0, high = 1.5, mode = "set" }
"""
RUNS = 8
KILL_RUNS = 16
ORBITS = ["--orbits", "1"]
METRIC_FILE = "metrics.json"


def scenario_with(text: str, path: Path) -> Path:
    """The base scenario without any [dispersions] tables of its own, plus `text`."""
    out, skip = [], False
    for line in BASE.read_text().splitlines():
        header = re.match(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?", line)
        if header:
            skip = header.group(1).strip('"').split(".")[0] == "dispersions"
        if not skip:
            out.append(line)
    path.write_text("\n".join(out) + "\n" + text)
    return path


def sweep(pkg, scenario, out, *extra, check=True, cwd=None):
    return pkg.run(["python", "-m", "lorentz_formation", "sweep", scenario, "--out", out, *ORBITS,
                    *map(str, extra)], cwd=cwd or out.parent, check=check)


def run_metrics(out: Path, k: int) -> dict:
    return json.loads((out / "runs" / f"run_{k}" / METRIC_FILE).read_text())


def rows(out: Path) -> list[dict]:
    return pq.read_table(out / "runs.parquet").to_pylist()


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("sweep")


@pytest.fixture(scope="module")
def mc_scenario(work) -> Path:
    return scenario_with(DISPERSIONS, work / "mc.toml")


@pytest.fixture(scope="module")
def serial(pkg, work, mc_scenario) -> dict[int, dict]:
    """Run K's metrics and parameters from the installed binary called directly, one at a time."""
    fmu_dir = json.loads(pkg.run(["python", "-m", "lorentz_formation", "info", "--json"], cwd=work).stdout)["fmu_dir"]
    ref = {}
    for k in range(KILL_RUNS):
        d = work / "serial" / f"run_{k}"
        pkg.run([pkg.binary, "--scenario", mc_scenario, "--fmu-dir", fmu_dir, "--run", k, *ORBITS,
                 "--out", d, "--no-trajectory", "--no-plots", "--quiet"], cwd=work)
        ref[k] = {"metrics": json.loads((d / METRIC_FILE).read_text()),
                  "parameters": json.loads((d / "parameters.json").read_text())}
    return ref


@pytest.fixture(scope="module")
def local_sweep(pkg, work, mc_scenario):
    out = work / "local"
    p = sweep(pkg, mc_scenario, out, "--runs", RUNS, "--workers", 2)
    return out, p


def test_local_cluster_sweep_equals_serial_runs(local_sweep, serial):
    out, p = local_sweep
    assert f"{RUNS}/{RUNS} runs (0 failed)" in p.stderr  # the progress counter
    table = rows(out)
    assert [r["run"] for r in table] == list(range(RUNS))
    dispersed = ("deputy_offset.x", "plant.B0", "shared.greenwich_angle0")
    for k, r in enumerate(table):
        ref = serial[k]
        assert run_metrics(out, k) == ref["metrics"], f"run {k}"
        assert r["status"] == "ok" and r["error"] is None
        assert r["seed"] == ref["parameters"]["seed"]
        m = ref["metrics"]
        for name in ("cost", "rms_position", "dv_per_orbit", "max_position_norm"):
            assert r[name] == m[name]
        assert [r["max_position_x"], r["max_position_y"], r["max_position_z"]] == m["max_position"]
        for name in dispersed:
            assert r[name] == ref["parameters"]["dispersed"][name]
    for name in dispersed:  # the runs differ by their dispersed values
        assert len({r[name] for r in table}) == RUNS

    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == RUNS and s["ok"] == RUNS and s["failed"] == 0
    rms = sorted(r["rms_position"] for r in table)
    st = s["metrics"]["rms_position"]
    assert st["mean"] == pytest.approx(sum(rms) / RUNS, rel=1e-12)
    assert st["min"] == rms[0] and st["max"] == rms[-1] and st["p50"] == pytest.approx((rms[3] + rms[4]) / 2)
    assert st["p50"] <= st["p90"] <= st["p99"] <= st["max"]
    worst = s["worst_rms_position"]
    assert worst[0]["rms_position"] == rms[-1]
    assert worst[0]["seed"] == table[worst[0]["run"]]["seed"]
    md = (out / "summary.md").read_text()
    assert "| rms_position |" in md and f"| {worst[0]['run']} |" in md
    for png in ("rms_position.png", "dv_per_orbit.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((out / "runs").glob(".tmp-*"))


def test_rerun_reproduces_bit_for_bit(pkg, local_sweep, tmp_path):
    out, _ = local_sweep
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", "unused-name", "--out", out, "--rerun", 5],
                cwd=tmp_path)
    assert "reproduces the sweep's run 5 bit for bit" in p.stdout
    assert json.loads((out / "reruns" / "run_5" / METRIC_FILE).read_text()) == run_metrics(out, 5)
    # One ulp off in the sweep's record is a difference.
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    f = copy / "runs" / "run_5" / METRIC_FILE
    m = json.loads(f.read_text())
    m["rms_position"] = math.nextafter(m["rms_position"], math.inf)
    f.write_text(json.dumps(m))
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", "unused-name", "--out", copy, "--rerun", 5],
                cwd=tmp_path, check=False)
    assert p.returncode == 1 and "rms_position" in p.stderr
    # Other settings than the sweep's are refused.
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", "unused-name", "--out", out, "--rerun", 5,
                 "--orbits", "2"], cwd=tmp_path, check=False)
    assert p.returncode == 2 and "orbits" in p.stderr


def test_resume_skips_completed_runs(pkg, local_sweep, mc_scenario, serial, tmp_path):
    out = tmp_path / "resumed"
    shutil.copytree(local_sweep[0], out)
    shutil.rmtree(out / "runs" / "run_3")
    (out / "runs" / ".tmp-run_3-deadbeef").mkdir()  # a task killed before its rename
    kept = {k: (out / "runs" / f"run_{k}" / "status.json").stat().st_mtime_ns for k in range(RUNS) if k != 3}
    p = sweep(pkg, mc_scenario, out, "--runs", RUNS + 2, "--workers", 2, "--resume")
    assert f"{RUNS - 1}/{RUNS + 2} runs" in p.stderr  # 7 of 10 done at the start
    for k, t in kept.items():
        assert (out / "runs" / f"run_{k}" / "status.json").stat().st_mtime_ns == t, f"run {k} was run again"
    for k in (3, RUNS, RUNS + 1):
        assert run_metrics(out, k) == serial[k]["metrics"]
    assert len(rows(out)) == RUNS + 2 and not list((out / "runs").glob(".tmp-*"))
    p = sweep(pkg, mc_scenario, out, "--runs", RUNS, "--orbits", "2", check=False)
    assert p.returncode == 2 and "other settings" in p.stderr


def test_failed_runs_are_recorded(pkg, tmp_path):
    sc = scenario_with(HYPERBOLIC, tmp_path / "hyperbolic.toml")
    out = tmp_path / "failing"
    p = sweep(pkg, sc, out, "--runs", 3, "--workers", 2)
    assert "3 failed" in p.stdout
    table = rows(out)
    assert [r["status"] for r in table] == ["failed"] * 3
    for r in table:
        assert r["error"] and "chief_e" in r["error"], r["error"]
        assert r["seed"] is not None
        assert r["rms_position"] is None or math.isnan(r["rms_position"])
        # The dispersed value that failed is on record, and it is the one the error names.
        e = r["plant.chief_e"]
        assert 1.0 <= e < 1.5 and repr(e)[:8] in r["error"], (e, r["error"])
    s = json.loads((out / "summary.json").read_text())
    assert s["failed"] == 3 and s["ok"] == 0 and len(s["failed_runs"]) == 3
    assert "chief_e" in (out / "summary.md").read_text()
    # A failed run is a result: its rerun gives the same failure.
    p = pkg.run(["python", "-m", "lorentz_formation", "sweep", sc, "--out", out, "--rerun", 1], cwd=tmp_path)
    assert "bit for bit" in p.stdout


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """`dask scheduler` and `dask worker`s from the package's venv on 127.0.0.1, each in its own
    process group (a worker is killed with its nanny and its running binary)."""

    def __init__(self, pkg, cwd: Path, workers: int):
        self.pkg, self.cwd, self.procs = pkg, cwd, []
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        dask = str(pkg.venv / "bin" / "dask")
        self.scheduler = self._start([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                      "--no-dashboard"], "scheduler")
        self.workers = [self._start([dask, "worker", self.address, "--nthreads", "1", "--nworkers", "1",
                                     "--host", "127.0.0.1", "--no-dashboard"], f"worker{i}")
                        for i in range(workers)]
        pkg.run(["python", "-c", "import sys; from distributed import Client; "
                 f"c = Client({self.address!r}, timeout=60); c.wait_for_workers({workers}, timeout=60); c.close()"],
                cwd=cwd, timeout=120)

    def _start(self, cmd, name):
        log = open(self.cwd / f"{name}.log", "w")
        p = subprocess.Popen(cmd, cwd=self.cwd, env=self.pkg.env, stdout=log, stderr=subprocess.STDOUT,
                             start_new_session=True)
        self.procs.append(p)
        return p

    def kill(self, p) -> None:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)

    def close(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=20)


def test_external_cluster_and_a_killed_worker(pkg, mc_scenario, local_sweep, serial, tmp_path):
    cluster = Cluster(pkg, tmp_path, workers=2)
    try:
        out = tmp_path / "external"
        sweep(pkg, mc_scenario, out, "--runs", RUNS, "--scheduler", cluster.address)
        local = rows(local_sweep[0])
        for a, b in zip(rows(out), local, strict=True):
            for timing in ("wall_time", "cpu_time"):
                a.pop(timing), b.pop(timing)
            assert a == b
        for k in range(RUNS):
            assert run_metrics(out, k) == run_metrics(local_sweep[0], k)

        # Kill one worker (nanny, worker process and its running binary) once results arrive.
        out = tmp_path / "killed"
        cmd = [str(pkg.python), "-m", "lorentz_formation", "sweep", str(mc_scenario), "--out", str(out),
               *ORBITS, "--runs", str(KILL_RUNS), "--scheduler", cluster.address]
        p = subprocess.Popen(cmd, cwd=tmp_path, env=pkg.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        done_at_kill = None
        deadline = time.monotonic() + 120
        while p.poll() is None and time.monotonic() < deadline:
            done = len(list((out / "runs").glob("run_*"))) if (out / "runs").is_dir() else 0
            if done >= 1:
                cluster.kill(cluster.workers[0])
                done_at_kill = done
                break
            time.sleep(0.01)
        stdout, stderr = p.communicate(timeout=300)
        assert p.returncode == 0, stderr
        assert done_at_kill is not None and done_at_kill < KILL_RUNS - 2, (done_at_kill, stderr)
        assert cluster.workers[0].poll() is not None
        table = rows(out)
        assert [r["status"] for r in table] == ["ok"] * KILL_RUNS, table
        for k in range(KILL_RUNS):
            assert run_metrics(out, k) == serial[k]["metrics"], f"run {k}"
        assert not list((out / "runs").glob(".tmp-*"))  # the killed task's folder is cleared
    finally:
        cluster.close()
