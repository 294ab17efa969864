"""The results of a sweep: runs.parquet, summary.json, summary.md, PNG histograms and ECDFs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

#: Metrics of metrics.json in the order of the table; max_position (3 values) becomes
#: max_position_x/_y/_z.
METRICS = ("cost", "rms_charge", "rms_lorentz", "impulse_rms", "rms_position", "rms_velocity",
           "max_position_x", "max_position_y", "max_position_z", "max_position_norm",
           "dv_per_orbit", "max_charge", "impulses", "horizon")
PERCENTILES = (50, 90, 99)
#: How many of the worst runs (largest RMS position error) the summary names.
WORST = 10
PLOTS = {
    "rms_position": ("RMS position error [m]", "rms_position.png"),
    "dv_per_orbit": ("Δv per orbit [m/s]", "dv_per_orbit.png"),
}


def flat_metrics(m: dict) -> dict:
    """metrics.json as flat columns (null, as serde_json writes a NaN, becomes NaN)."""
    out = {}
    for key, v in m.items():
        if key == "max_position" and isinstance(v, list):
            for axis, x in zip("xyz", v):
                out[f"max_position_{axis}"] = math.nan if x is None else float(x)
        elif key == "impulses":
            out[key] = v
        else:
            out[key] = math.nan if v is None else v
    return out


def table(rows: list[dict]):
    """The pyarrow table of runs.parquet."""
    import pyarrow as pa

    dispersed = sorted({name for r in rows for name in r["dispersed"]})
    flat = [flat_metrics(r["metrics"]) for r in rows]
    metric_names = list(METRICS) + sorted({k for f in flat for k in f} - set(METRICS))
    cols: dict[str, pa.Array] = {
        "run": pa.array([r["run"] for r in rows], pa.int64()),
        "seed": pa.array([r["seed"] for r in rows], _seed_type([r["seed"] for r in rows])),
        "status": pa.array([r["status"] for r in rows], pa.string()),
        "error": pa.array([r["error"] for r in rows], pa.string()),
        "wall_time": pa.array([r["wall_time"] for r in rows], pa.float64()),
        "cpu_time": pa.array([r.get("cpu_time") for r in rows], pa.float64()),
    }
    for name in dispersed:
        cols[name] = pa.array([_num(r["dispersed"].get(name)) for r in rows], pa.float64())
    for name in metric_names:
        typ = pa.int64() if name == "impulses" else pa.float64()
        cols[name] = pa.array([f.get(name) for f in flat], typ)
    return pa.table(cols), dispersed, metric_names


def _seed_type(seeds):
    import pyarrow as pa

    big = any(s is not None and s > 2**63 - 1 for s in seeds)
    return pa.uint64() if big else pa.int64()


def _num(v):
    if v is None:
        return None
    return float(v)


def stats(values: np.ndarray) -> dict:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"n": 0, "mean": None, "std": None, "min": None, "max": None,
                **{f"p{p}": None for p in PERCENTILES}}
    return {
        "n": int(v.size),
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else None,
        "min": float(v.min()),
        "max": float(v.max()),
        **{f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES},
    }


def write(out: Path, rows: list[dict], cfg: dict, wall: float) -> dict:
    """Writes runs.parquet, summary.json, summary.md and the plots into `out`; returns the summary."""
    import pyarrow.parquet as pq

    tbl, dispersed, metric_names = table(rows)
    tmp = out / "runs.parquet.tmp"
    pq.write_table(tbl, tmp)
    tmp.replace(out / "runs.parquet")

    ok = [i for i, r in enumerate(rows) if r["status"] == "ok"]
    cols = tbl.to_pydict()
    summary_metrics = {}
    for name in metric_names:
        vals = np.array([cols[name][i] for i in ok], dtype=float) if ok else np.array([])
        summary_metrics[name] = stats(vals)
    rms = [(cols["rms_position"][i], i) for i in ok if cols["rms_position"][i] is not None
           and math.isfinite(cols["rms_position"][i])]
    rms.sort(key=lambda t: -t[0])
    worst = [{"run": rows[i]["run"], "seed": rows[i]["seed"], "rms_position": v,
              "dv_per_orbit": cols["dv_per_orbit"][i],
              "dispersed": rows[i]["dispersed"]} for v, i in rms[:WORST]]
    failed = [{"run": r["run"], "seed": r["seed"], "error": r["error"]} for r in rows if r["status"] != "ok"]
    walls = [r["wall_time"] for r in rows if r["wall_time"] is not None]
    summary = {
        "scenario": cfg.get("scenario_name"),
        "dispersions_seed": cfg.get("dispersions_seed"),
        "settings": cfg.get("settings"),
        "runs": len(rows),
        "ok": len(ok),
        "failed": len(failed),
        "dispersed_parameters": dispersed,
        "metrics": summary_metrics,
        "worst_rms_position": worst,
        "failed_runs": failed,
        "sweep_wall_time": wall,
        "run_wall_time_mean": float(np.mean(walls)) if walls else None,
    }
    (out / "summary.json").write_text(json.dumps(_clean(summary), indent=2, allow_nan=False))
    (out / "summary.md").write_text(markdown(summary))
    plots(out, tbl, ok, f"{summary['scenario']}: {len(ok)} of {len(rows)} runs ok")
    return summary


def _clean(o):
    """NaN and infinities as null (strict JSON)."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def _g(v) -> str:
    return "–" if v is None else f"{v:.6g}"


def markdown(s: dict) -> str:
    lines = [
        f"# Monte Carlo sweep: {s['scenario']}",
        "",
        f"{s['runs']} runs, {s['ok']} ok, {s['failed']} failed; dispersion seed {s['dispersions_seed']}; "
        f"settings {json.dumps({k: v for k, v in (s['settings'] or {}).items() if k != 'scenario_sha256'})}.",
        "",
        "Dispersed: " + (", ".join(f"`{d}`" for d in s["dispersed_parameters"]) or "none") + ".",
        "",
        "## Metrics over the ok runs (σ: sample standard deviation)",
        "",
        "| metric | n | mean | σ | min | p50 | p90 | p99 | max |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, st in s["metrics"].items():
        lines.append(f"| {name} | {st['n']} | {_g(st['mean'])} | {_g(st['std'])} | {_g(st['min'])} | "
                     f"{_g(st['p50'])} | {_g(st['p90'])} | {_g(st['p99'])} | {_g(st['max'])} |")
    lines += ["", "## Worst runs by RMS position error", "",
              "| run | seed | RMS position [m] | Δv per orbit [m/s] |", "| ---: | ---: | ---: | ---: |"]
    for w in s["worst_rms_position"]:
        lines.append(f"| {w['run']} | {w['seed']} | {_g(w['rms_position'])} | {_g(w['dv_per_orbit'])} |")
    lines += ["", "Rerun one: `python -m lorentz_formation sweep SCENARIO --out DIR --rerun K`.", ""]
    if s["failed_runs"]:
        lines += ["## Failed runs", "", "| run | seed | error |", "| ---: | ---: | --- |"]
        for f in s["failed_runs"]:
            err = (f["error"] or "").replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {f['run']} | {f['seed']} | {err} |")
        lines.append("")
    return "\n".join(lines)


def plots(out: Path, tbl, ok: list[int], title: str) -> None:
    """Histogram and empirical CDF of the RMS position error and of Δv per orbit (ok runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = tbl.to_pydict()
    for name, (label, fname) in PLOTS.items():
        if name not in cols:
            continue
        v = np.array([cols[name][i] for i in ok], dtype=float)
        v = v[np.isfinite(v)]
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
        if v.size:
            ax1.hist(v, bins=max(5, min(50, int(np.sqrt(v.size)) * 2)), color="tab:blue", alpha=0.8)
            xs = np.sort(v)
            ax2.step(xs, np.arange(1, xs.size + 1) / xs.size, where="post", color="tab:blue")
            for p in PERCENTILES:
                ax2.axvline(np.percentile(v, p), color="grey", lw=0.8, ls="--")
                ax2.text(np.percentile(v, p), 0.02, f" p{p}", color="grey", fontsize=8, rotation=90)
        ax1.set_xlabel(label)
        ax1.set_ylabel("runs")
        fig.suptitle(title)
        ax1.set_title("histogram")
        ax2.set_xlabel(label)
        ax2.set_ylabel("fraction of runs ≤ x")
        ax2.set_ylim(0, 1.02)
        ax2.set_title("empirical CDF")
        for ax in (ax1, ax2):
            ax.grid(alpha=0.3)
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
