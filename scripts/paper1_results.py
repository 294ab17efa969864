#!/usr/bin/env python3
"""Regenerates docs/RESULTS_PAPER1.md and docs/figures/paper1_*.png: paper 1 (Sobiesiak & Damaren
2015, controllability of Lorentz-augmented formations) through the `analysis` example
(master/examples/analysis.rs): ν0 and the Gramian eigenvalues at a = 6945.033 km (Figs. 3–4), their
change with the Gramian interval, the Fig. 2 grid, |B̂(t)| (Fig. 5) and the Floquet multipliers
of the asymptotic LQR beside Table 2.

Run from anywhere: `.venv/bin/python scripts/paper1_results.py` (builds the example first;
`--no-build` skips that). Only numpy-free standard library is used."""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXE = ROOT / "target" / "release" / "examples" / "analysis"
OUT = ROOT / "target" / "paper1-doc"
DOC = ROOT / "docs" / "RESULTS_PAPER1.md"
FIG = ROOT / "docs" / "figures"
A_FIG34 = 6945033.0
EL = ["a", "i", "Ω", "q1", "q2", "λ"]


def run(*args: str) -> str:
    cmd = [str(EXE), *args]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: {done.stderr}")
    return done.stdout


def load(path: Path):
    return json.loads(path.read_text())


def e(x: float, d: int = 3) -> str:
    """Compact scientific notation for the tables."""
    if x is None:
        return "–"
    if x == 0:
        return "0"
    return f"{x:.{d}e}".replace("e-0", "e-").replace("e+0", "e").replace("e+", "e")


def vec(v, d: int = 3) -> str:
    return ", ".join(f"{l} {e(x, d)}" for l, x in zip(EL, v))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build first")
    args = ap.parse_args()
    if not args.no_build:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "lorentz_master", "--example", "analysis"], cwd=ROOT, check=True)
    OUT.mkdir(parents=True, exist_ok=True)
    FIG.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()

    # ν0 and eigenvalues at a = 6945.033 km, both scalings, e = 0.001 (the Fig. 2 eccentricity).
    orbits = {}
    for case, i in (("equatorial", 1), ("polar", 90)):
        for scaling in ("relative-a", "si"):
            path = OUT / f"orbit_{case}_{scaling}.json"
            run("--scaling", scaling, "orbit", "--a", str(A_FIG34), "--i", str(i), "--json", str(path))
            orbits[case, scaling] = load(path)

    # Eigenvectors against the Gramian interval (Figs. 3–4), circular orbit as in the paper.
    intervals = {}
    for case in ("equatorial", "polar"):
        d = OUT / "interval"
        run("interval", "--case", case, "--out", str(d))
        intervals[case] = load(d / f"interval_{case}.json")
        with open(d / f"interval_{case}.csv") as f:
            intervals[case]["rows"] = list(csv.DictReader(f))
        shutil.copy(d / f"interval_{case}.png", FIG / f"paper1_interval_{case}.png")

    # Fig. 2 grid, both scalings (the relative-a one is plotted).
    grids = {}
    for scaling in ("relative-a", "si"):
        d = OUT / f"grid_{scaling}"
        run("--scaling", scaling, "grid", "--out", str(d))
        with open(d / "grid.csv") as f:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
        grids[scaling] = {"rows": rows, **load(d / "grid.json")}
    for name in ("a", "i"):
        shutil.copy(OUT / "grid_relative-a" / f"grid_nu0_{name}.png", FIG / f"paper1_grid_nu0_{name}.png")

    # |B̂(t)| (Fig. 5).
    bhats = {}
    for case in ("equatorial", "polar"):
        d = OUT / "bhat"
        run("bhat", "--case", case, "--out", str(d))
        bhats[case] = load(d / f"bhat_{case}.json")
        shutil.copy(d / f"bhat_{case}.png", FIG / f"paper1_bhat_{case}.png")

    # Floquet multipliers (Table 2), relative-a; the SI design for comparison.
    floq = load(Path(run_floquet("relative-a")))
    floq_si = load(Path(run_floquet("si")))
    sens = {}
    for label, extra in SENSITIVITY:
        sens[label] = load(Path(run_floquet("relative-a", label, extra)))
    wall = time.perf_counter() - started

    DOC.write_text(render(orbits, intervals, grids, bhats, floq, floq_si, sens, wall))
    print(f"wrote {DOC} ({wall:.1f} s)")


#: Floquet sensitivity runs: label, extra arguments (global options before, floquet options after).
SENSITIVITY = [
    ("Greenwich 90°", (["--greenwich0", "90"], [])),
    ("Greenwich 180°", (["--greenwich0", "180"], [])),
    ("Greenwich 270°", (["--greenwich0", "270"], [])),
    ("IGRF 2000 dipole", (["--dipole-epoch", "2000"], [])),
    ("Q × 0.3", ([], ["--q-scale", "0.3"])),
    ("Q × 3", ([], ["--q-scale", "3"])),
]


def run_floquet(scaling: str, label: str = "", extra=([], [])) -> str:
    d = OUT / ("floquet_" + scaling + ("_" + "".join(c for c in label if c.isalnum()) if label else ""))
    run("--scaling", scaling, *extra[0], "floquet", "--out", str(d), "--repeat", "5" if not label else "1", *extra[1])
    return str(d / "floquet.json")


def render(orbits, intervals, grids, bhats, floq, floq_si, sens, wall) -> str:
    L: list[str] = []
    w = L.append
    w("# Paper 1 results: controllability of Lorentz-augmented formations")
    w("")
    w("Generated by `scripts/paper1_results.py` from `cargo run --release --example analysis -- <subcommand>`"
      " (master/examples/analysis.rs); do not edit by hand. Paper: Sobiesiak & Damaren, JGCD 2015"
      " (/work/shared/papers/sobiesiak-damaren-2015-controllability-lorentz-formations.md).")
    w("")
    w("Setup: mean-element model of src/control/mean_element_model.rs (J2 secular drift, Jacobian Ã from"
      " eqs. 2–4, Gauss's equations eq. 5 with ∂ε/∂z = 1, B̃(t) = B(z̄_r(t))(v_rel × b) along the reference with"
      " its J2 drift); tilted dipole DGRF 1975 (B0 = 30 696 nT, axis coelevation 168.7°, east longitude 109.5°),"
      " Greenwich angle 0 at t = 0, ω_E = 7.2921159e-5 rad/s; μ = 3.986e14 m³/s², R_e = 6378 km,"
      " J2 = 1.083e-3. Gramian (eq. 16) by RK4 of Ẇ = AW + WAᵀ + BBᵀ with h = 10 s over the synodic period"
      " (the smallest k with kT within 0.05 sidereal day of a whole number of days: 15 orbits for the paper's"
      " LEO cases). Near-equatorial orbits use i = 1 deg (paper Sec. IV.A.2): Gauss's equations divide by"
      " sin i and are singular at i = 0. State scaling: **relative-a** x = [δa/a, δi, δΩ, δq1, δq2, δλ]"
      " (default) or **si** (δa in m); angles in rad.")
    w("")

    # ---- ν0 at 6945.033 km
    w("## ν0 at a = 6945.033 km (Figs. 3–4)")
    w("")
    w("Orbit a = 6945.033 km, e = 0.001, Ω = ω = λ = 0, Gramian over the synodic period"
      f" ({orbits['polar', 'relative-a']['orbits']} orbits).")
    w("")
    w("| orbit | scaling | Gramian eigenvalues (ascending) | λ_min/λ_max | ν0 | ∠(ν0, ∇C) [rad] |")
    w("|---|---|---|---|---|---|")
    for case in ("equatorial", "polar"):
        for scaling in ("relative-a", "si"):
            o = orbits[case, scaling]
            w(f"| {case} (i = {o['i_deg']:g}°) | {scaling} | {' '.join(e(x, 2) for x in o['eigenvalues'])} |"
              f" {e(o['ratio'], 2)} | {vec(o['nu0'])} | {e(o['angle_nu0_jacobi'], 1)} |")
    w("")
    eq, po = orbits["equatorial", "relative-a"], orbits["polar", "relative-a"]
    w(f"With the relative-a scaling ν0 is δa-dominated: |ν0_a| = {eq['nu0'][0]:.5f} (|ν0_i| = {e(abs(eq['nu0'][1]))})"
      f" near the equator and |ν0_a| = {po['nu0'][0]:.4f}, |ν0_i| = {po['nu0'][1]:.4f} for the polar orbit, as the"
      " paper describes (Fig. 3a: ν0_a and ν0_i the two dominant components). With the si scaling (δa in m)"
      f" the same direction reads ν0 ≈ δi: |ν0_i| = {abs(orbits['equatorial', 'si']['nu0'][1]):.4f} (equatorial),"
      f" {abs(orbits['polar', 'si']['nu0'][1]):.6f} (polar), because one metre of δa is 1/a of the relative-a"
      " unit. The paper's description therefore corresponds to a relative (dimensionless) δa.")
    w("")
    w("The smallest eigenvalue is zero to round-off in both scalings (λ_min/λ_max ≈ 1e-16 or below, sign"
      " included: it is numerical noise), i.e. the Gramian is singular. The reason is exact: for a field that"
      " co-rotates rigidly with the Earth the Lorentz force is normal to v_rel = v − ω_E × r, so the energy in the"
      " Earth-fixed frame C = −μ/(2a) − ω_E √(μa(1−e²)) cos i (a Jacobi integral; J2 leaves the mean a, e, i"
      " unchanged) cannot be changed by any charge history. ν0 is its gradient ∇C at the reference at t1,"
      " D⁻¹∇C in the scaled coordinates; the angle column shows our numerical ν0 equals it to round-off. In"
      " relative-a units ν0_i/ν0_a = 2(ω_E/n) sin i / (1 − (ω_E/n) cos i) (e → 0), which grows with a (n falls)"
      " and with i: this is the whole trend of the paper's Fig. 2. The q1, q2 components of ν0 are"
      " ∝ e cos i and rotate with ω̇, so ν0 of an eccentric non-polar orbit is time-invariant only approximately.")
    w("")
    w("### Eigenvectors against the Gramian interval")
    w("")
    w("Circular orbit (e = 0) at a = 6945.033 km as in the paper's Figs. 3–4; Gramian interval t1 = 1..30 orbits"
      " (relative-a). The table gives, for each eigenvector (eigenvalues ascending, ν0 smallest), the largest"
      " angle over t1 = 1..30 orbits to the same eigenvector at the synodic interval:")
    w("")
    w("| orbit | ν0 | ν1 | ν2 | ν3 | ν4 | ν5 |")
    w("|---|---|---|---|---|---|---|")
    for case in ("equatorial", "polar"):
        iv = intervals[case]
        w(f"| {case} | " + " | ".join(e(x, 1) for x in iv["max_angle_to_synodic"]) + " |")
    w("")
    for case in ("equatorial", "polar"):
        rows = intervals[case]["rows"]
        na = [abs(float(r["nu0_a"])) for r in rows]
        ni = [abs(float(r["nu0_i"])) for r in rows]
        w(f"- {case}: |ν0_a| = {min(na):.6f}..{max(na):.6f}, |ν0_i| = {min(ni):.6f}..{max(ni):.6f} over"
          " t1 = 1..30 orbits.")
    w("")
    eqa = intervals["equatorial"]["max_angle_to_synodic"]
    fixed = [f"ν{k}" for k in range(6) if eqa[k] < 0.2]
    moving = [f"ν{k}" for k in range(6) if eqa[k] >= 0.2]
    w("ν0 is invariant with the interval in both cases (round-off), so the Kalman decomposition with a"
      f" constant T is justified, as the paper argues. Equatorial: {', '.join(fixed)} stay within 0.2 rad,"
      f" {', '.join(moving)} vary (paper: ν0, ν3, ν4, ν5 invariant, ν1, ν2 vary — the same count, with a different"
      " ordering of the controllable eigenvalues: our two varying ones are the nearly degenerate δq1/δq2 pair)."
      " Polar: all controllable eigenvectors vary, as in the paper's Figs. 3b–3c.")
    w("")
    w("![ν_k vs interval, equatorial](figures/paper1_interval_equatorial.png)")
    w("")
    w("![ν_k vs interval, polar](figures/paper1_interval_polar.png)")
    w("")

    # ---- Fig. 2 grid
    g = grids["relative-a"]
    rows = g["rows"]
    w("## ν0 over semi-major axis and inclination (Fig. 2)")
    w("")
    w(f"Grid {g['na']} × {g['ni']}: a = 6639.2..12000 km, i = 1 (for 0), 10, …, 90 deg, e = 0.001, Gramian over each"
      f" orbit's own synodic period (capped at {g['max_orbits']} orbits), relative-a. Wall time"
      f" **{g['wall_s']:.2f} s** ({1e3 * g['wall_s'] / len(rows):.0f} ms per orbit) on the shared 2-core machine.")
    w("")
    a_vals = sorted({r["a_km"] for r in rows})
    i_vals = sorted({r["i_deg"] for r in rows})
    pick_a = [a_vals[0], a_vals[len(a_vals) // 2], a_vals[-1]]
    w("| i [deg] | " + " | ".join(f"\\|ν0_a\\|, \\|ν0_i\\| at a = {a:.0f} km" for a in pick_a) + " |")
    w("|---|" + "---|" * len(pick_a))
    for i in i_vals:
        cells = []
        for a in pick_a:
            r = next(r for r in rows if r["a_km"] == a and r["i_deg"] == i)
            cells.append(f"{abs(r['nu0_a']):.4f}, {abs(r['nu0_i']):.4f}")
        w(f"| {i:g} | " + " | ".join(cells) + " |")
    w("")
    dom = all(abs(r["nu0_a"]) > abs(r["nu0_i"]) for r in rows)
    other = max(max(abs(r[k]) for k in ("nu0_Omega", "nu0_q1", "nu0_q2", "nu0_lambda")) for r in rows)
    angmax = max(r["angle_nu0_jacobi"] for r in rows)
    lo = min(abs(r["nu0_a"]) for r in rows)
    r_hi = max(rows, key=lambda r: abs(r["nu0_i"]))
    hi_i = abs(r_hi["nu0_i"])
    w(f"What the grid shows: ν0_a is the dominant component at every grid point ({'yes' if dom else 'NO'});"
      f" |ν0_a| ≥ {lo:.3f} everywhere and ≈ 1 near the equator at all a; |ν0_i| grows with both a and i, up to"
      f" {hi_i:.3f} at a = {r_hi['a_km']:.0f} km, i = {r_hi['i_deg']:g} deg; most of the growth with i has happened"
      " by i ≈ 60 deg (∝ sin i, flat towards 90°). The other four components stay below"
      f" {e(other, 1)} (paper: O(1e-3) or smaller). This is the paper's Fig. 2 trend (ν0 ≈ δa at low a"
      " and i, a growing δi share at large a and i, with ν0_a still dominant). The largest angle between ν0"
      f" and ∇C over the grid is {e(angmax, 1)} rad.")
    w("")
    gs = grids["si"]["rows"]
    si_i = max(1 - abs(r["nu0_i"]) for r in gs if r["i_deg"] >= 10)
    si_a = max(abs(r["nu0_a"]) for r in gs)
    si_q = max(abs(r["nu0_q1"]) for r in gs)
    w(f"With the si scaling the same grid gives 1 − |ν0_i| ≤ {e(si_i, 1)} for all i ≥ 10 deg (ν0 ≈ δi),"
      f" |ν0_a| ≤ {e(si_a, 1)} everywhere, and a q1 share up to {si_q:.3f} (at i = 1 deg); the paper's Fig. 2"
      " is not reproduced with δa in metres.")
    w("")
    w("Eigenvalue ratio λ_min/λ_max over the grid (|·|, largest): relative-a"
      f" {e(max(abs(r['eig_ratio']) for r in rows), 1)}, si {e(max(abs(r['eig_ratio']) for r in gs), 1)}.")
    w("")
    w("![|ν0_a| vs a](figures/paper1_grid_nu0_a.png)")
    w("")
    w("![|ν0_i| vs a](figures/paper1_grid_nu0_i.png)")
    w("")

    # ---- B̂
    w("## Transformed input B̂(t) (Fig. 5)")
    w("")
    w("Table 1 cases (a = 6892 km, e = 0.001), relative-a, T from the synodic Gramian; B̂_k is the component"
      " along ν_k, sampled every 60 s over the synodic period.")
    w("")
    w("| case | mean \\|B̂_0\\| | smallest mean \\|B̂_k\\|, k ≥ 1 | ratio | fraction of samples with \\|B̂_0\\| smallest |")
    w("|---|---|---|---|---|")
    for case in ("equatorial", "polar"):
        b = bhats[case]
        w(f"| {case} | {e(b['mean_abs'][0])} | {e(min(b['mean_abs'][1:]))} | {e(b['ratio_b0_to_min_other'], 2)} |"
          f" {b['fraction_b0_smallest']:.4f} |")
    w("")
    w("Equatorial: B̂_0 is several orders of magnitude below the other components, as in the paper's Fig. 5a; it is"
      " not zero because ν0's small q1, q2 components (∝ e cos i) rotate with ω̇ while T is fixed. Polar: our B̂_0 is"
      " round-off (ν0 = ∇C exactly, cos i = 0), whereas the paper's Fig. 5b shows a B̂_0 only about an order of"
      " magnitude below the others, with moments where others are smaller — a difference we cannot trace from"
      " the text (their ν0 would have to be less exact than ∇C, e.g. from a different Gramian integration).")
    w("")
    w("![B̂ equatorial](figures/paper1_bhat_equatorial.png)")
    w("")
    w("![B̂ polar](figures/paper1_bhat_polar.png)")
    w("")

    # ---- Floquet
    w("## Closed-loop Floquet multipliers (Table 2)")
    w("")
    w("Asymptotic LQR (eqs. 19–21) of the Table 1 cases, Q = q·1 on the scaled controllable state (equatorial"
      " q = 5e7, R = 1e3; polar q = 9.6e6, R = 3.5e3), P_ss from eq. 20 (src/control/care.rs), monodromy of"
      " eq. 24 over the synodic period by RK4 with step min(10 s, 2/peak rate), where the peak rate is the largest"
      " b̂_cᵀP_ss b̂_c/R over the period (RK4 is stable for rate × step < 2.785; the equatorial design's peak rate"
      f" is {floq['equatorial']['peak_rate']:.3f} 1/s, so 10 s steps"
      + (" diverge" if floq["equatorial"]["peak_rate"] * 10 > 2.785 else " would do")
      + "). Relative-a scaling.")
    w("")
    w("| | " + " | ".join(f"\\|λ{k + 1}\\|" for k in range(6)) + " |")
    w("|---|" + "---|" * 6)
    for case in ("equatorial", "polar"):
        c = floq[case]
        w(f"| {case}, ours | " + " | ".join(e(x, 4) for x in c["multipliers_abs"]) + " |")
        w(f"| {case}, Table 2 | " + " | ".join(e(x, 4) for x in c["table2"]) + " |")
        w(f"| {case}, ours/paper | " + " | ".join(e(x / p, 2) for x, p in zip(c["multipliers_abs"], c["table2"])) + " |")
    w("")
    for case in ("equatorial", "polar"):
        c = floq[case]
        dt = c["design_time_s"]
        w(f"- {case}: design time (Gramian + T + B̂_ss average + CARE) min {dt['min'] * 1e3:.1f} ms, median"
          f" {dt['median'] * 1e3:.1f} ms over {dt['runs']} runs (target < 200 ms); monodromy {c['floquet_time_s'] * 1e3:.0f} ms"
          f" with step {c['floquet_step_s']:.2f} s; CARE residual {e(c['care_residual'], 1)};"
          f" 1 − |λ6| = {e(1 - c['multipliers_abs'][5], 2)}.")
    w("")
    fe, fp = floq["equatorial"]["multipliers_abs"], floq["polar"]["multipliers_abs"]
    row_u = max(abs(x) for x in floq["equatorial"]["A_hat"][5][:5])
    w("Structure as in Table 2: five multipliers inside the unit circle, one on it (the uncontrollable mode);"
      " the equatorial multipliers come in two equal-magnitude (complex) pairs as in the paper, with the"
      f" pairs at {fe[1]:.4f} and {fe[3]:.4f} against the paper's 0.0507 and 0.1150 (ours converge faster, a"
      f" factor {fe[1] / 5.0672e-2:.2f}–{fe[3] / 0.1150:.2f}). Polar: |λ4| = {e(fp[3], 3)} against 1.9112e-4, |λ5| ="
      f" {e(fp[4], 3)} against 3.2301e-2. The smallest one or two multipliers (≈1e-15 and below, the paper's 1e-17,"
      " 1e-18 too) are round-off of the monodromy matrix and carry no information. Our unit multiplier is"
      f" 1 − {e(1 - fe[5], 1)} for the equatorial case (the slow rotation of ν0's q-components couples the"
      " uncontrollable state to the controlled ones: Â has a ν0-row up to "
      f"{e(row_u, 1)} 1/s) and 1 to"
      " round-off for the polar one; the paper has the reverse (1.00000 and 0.99994).")
    w("")
    se = floq_si["equatorial"]
    sp = floq_si["polar"]
    w("For comparison, the si scaling (δa in m) with the same weights gives a much stiffer loop: peak rate"
      f" {se['peak_rate']:.1f} 1/s (equatorial) and {sp['peak_rate']:.0f} 1/s (polar) against"
      f" {floq['equatorial']['peak_rate']:.2f} and {floq['polar']['peak_rate']:.4f} 1/s in relative-a; the equatorial si"
      " multipliers are "
      + (", ".join(e(x, 3) for x in se["multipliers_abs"]) if se["multipliers_abs"] else "not computed")
      + "; the polar si monodromy "
      + ("is " + ", ".join(e(x, 3) for x in sp["multipliers_abs"]) if sp["multipliers_abs"]
         else "is skipped (it would need ~1e8 RK4 steps)")
      + ". Table 2 is not reproduced with δa in metres either.")
    w("")

    # ---- sensitivity
    w("### Sensitivity of the multipliers to unstated choices")
    w("")
    w("The same relative-a design with one choice changed (the Gramian, T and ν0 do not depend on the field"
      " orientation; B̂(t), B̂_ss and P_ss do):")
    w("")
    w("| variant | equatorial \\|λ2..λ6\\| | polar \\|λ3..λ6\\| |")
    w("|---|---|---|")
    rows_s = [("paper settings (DGRF 1975, Greenwich 0°)", floq)] + list(sens.items())
    for label, f in rows_s:
        w(f"| {label} | " + ", ".join(e(x, 3) for x in f["equatorial"]["multipliers_abs"][1:]) + " | "
          + ", ".join(e(x, 3) for x in f["polar"]["multipliers_abs"][2:]) + " |")
    w("| Table 2 | " + ", ".join(e(x, 4) for x in floq["equatorial"]["table2"][1:]) + " | "
      + ", ".join(e(x, 4) for x in floq["polar"]["table2"][2:]) + " |")
    w("")
    eq_field = [f["equatorial"]["multipliers_abs"][3] for lab, f in rows_s if not lab.startswith("Q")]
    q3 = sens["Q × 3"]["equatorial"]["multipliers_abs"]
    bracket = (fe[1] <= 5.0672e-2 <= q3[1]) and (fe[3] <= 0.1150 <= q3[3])
    w(f"The Greenwich angle and the dipole epoch move the larger equatorial pair only within"
      f" {min(eq_field):.4f}..{max(eq_field):.4f} (paper 0.1150): they do not explain the factor "
      f"{0.1150 / fe[3]:.1f} alone. The"
      " weight is far more influential, and its meaning depends on the unstated state units: Q × 3 on our scaled"
      f" state moves the equatorial pairs to {sens['Q × 3']['equatorial']['multipliers_abs'][1]:.3f} and"
      f" {sens['Q × 3']['equatorial']['multipliers_abs'][3]:.3f}"
      + (" (Q × 1 and Q × 3 bracket the paper's 0.0507 and 0.1150)" if bracket else "")
      + ". Table 2's"
      " controllable multipliers are thus reproducible in structure and order of magnitude, not in digits,"
      " without the paper's state units.")
    w("")

    # ---- discussion
    w("## Discussion: agreement and differences")
    w("")
    w("- **Reproduced**: the Gramian is singular for every orbit (one zero eigenvalue); ν0 is δa-dominated with a"
      " δi share that grows with a and i (Fig. 2), and invariant with the Gramian interval (Figs. 3–4); B̂_0 is orders"
      " of magnitude below the other components (Fig. 5a); the asymptotic LQR stabilizes the controllable part and"
      " the uncontrollable mode sits on the unit circle (Table 2's structure, with equal-magnitude pairs in the"
      " equatorial case; polar |λ4| within a few per cent). We add the physical reason for ν0: the Jacobi integral of"
      " a charge in a co-rotating field, which makes the Gramian exactly singular.")
    w("- **State scaling** (not stated in the paper): the paper's description of ν0 holds with δa/a, not with δa in"
      " metres (where ν0 ≈ δi). Any length unit of order a (δa/a, δa in Earth radii) gives nearly the same ν0; δa in"
      " km would again give ν0 ≈ δi for inclined orbits (∂C/∂a ≈ 4e3 per km against ∂C/∂i ≈ 3.8e6 sin i per rad)."
      " The weights Q = q·1, the stiffness of the loop and the Floquet magnitudes depend on the scaling even more"
      f" (si: peak closed-loop rate {floq_si['equatorial']['peak_rate'] / floq['equatorial']['peak_rate']:.0f} and"
      f" {floq_si['polar']['peak_rate'] / floq['polar']['peak_rate']:.1e} times higher, equatorial and polar, and"
      " different multipliers).")
    w("- **Field model, epoch and Greenwich angle** (unstated): DGRF 1975 dipole, Greenwich angle 0 at t = 0. ν0 does"
      " not depend on them (∇C involves only ω_E); the controllable multipliers change by tens of per cent with"
      " them (table above), which is not enough to explain the equatorial differences alone.")
    w("- **i = 1 deg vs 0**: the equatorial case uses i = 1 deg (the paper's Sec. IV.A.2 value; Gauss's equations are"
      " singular at 0). At i = 1 deg ν0_i ≈ 2.5e-3, so the 'ν0 = δa' statement holds to that level.")
    w("- **Gramian interval**: ν0 does not depend on it (Figs. 3–4 table), but T_c, B̂_ss and P_ss do. 15 orbits ="
      " 0.991 sidereal day for a = 6892 km, not an exact common period of orbit and field (nor of the J2-rotating"
      " q1, q2), so the 'monodromy' is that of a nearly periodic system.")
    w("- **Unit multiplier**: block triangularity of eq. 24 needs ν0 to be an exact invariant direction of Ã. With"
      " e = 0.001 and i ≠ 90° ν0 has q1, q2 components ∝ e cos i that rotate at ω̇, so Â has a small ν0-row"
      " coupling and B̂_0 ≠ 0; this gives our equatorial 1 − |λ6| ≈ 7e-5, whereas for the polar orbit (cos i = 0) the"
      " unit multiplier is exact. The paper reports the opposite pattern (1.00000 equatorial, 0.99994 polar), which we"
      " cannot explain from the text; likewise its polar Fig. 5b B̂_0 (only ~10× below the others) against our"
      " round-off-level B̂_0.")
    w("- **Numerics**: the smallest Floquet multipliers (≲ 1e-15, the paper's 1e-17, 1e-18) and the zero Gramian"
      " eigenvalue are round-off and should not be compared digit by digit. The monodromy needs an RK4 step inside the"
      " stability limit of the closed loop's fast rate (10 s diverges for the equatorial design). P_ss agrees with"
      " scipy's CARE solver to ~1e-14 and has a CARE residual ~1e-16 (tests/python/test_paper1_analysis.py).")
    w("")
    w("## Nonlinear closed loop through the FMUs")
    w("")
    w("The nonlinear closed-loop runs of paper 1 through the FMUs (scenarios `paper1_*`: the")
    w("asymptotic LQR for the equatorial and polar cases, and the Fig. 7 continuous/impulsive runs)")
    w("are tabulated with plots in [RESULTS.md](RESULTS.md), regenerated by `scripts/results.sh`,")
    w("with the discussion of their differences from the paper at its end.")
    w("")
    w(f"_Generated in {wall:.1f} s._")
    w("")
    return "\n".join(L)


if __name__ == "__main__":
    main()
