#!/usr/bin/env python3
"""Regenerates docs/RESULTS.md: runs every paper scenario through the FMUs with the Rust master
(target/release/lorentz-formation), for the three readings of paper 2 eq. 16 where the
reference is elliptic, and writes our measures beside the papers' tables, a per-reading summary
of the agreement with paper 2's Tables 1 and 2, a sensitivity study of the Table 1 cases over
choices the paper leaves unstated, and the plots of the nominal runs.

Run through scripts/results.sh (which builds the FMUs and the master first). Deterministic: the
document holds no wall times or dates."""

import json
import math
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy
import pandas

ROOT = Path(__file__).resolve().parent.parent
MASTER = ROOT / "target" / "release" / "lorentz-formation"
STAGE_LAW = ROOT / "target" / "release" / "examples" / "stage_law"
FMUS = ROOT / "target" / "fmu" / "fmi2"
OUT = ROOT / "target" / "results-doc"
DOC = ROOT / "docs" / "RESULTS.md"
FIG = ROOT / "docs" / "figures"

SCENARIOS = [
    "paper2_sec42_hybrid4_circular",
    "paper2_sec42_lorentz_elliptic",
    "paper2_sec42_hybrid4_elliptic",
    "paper2_sec43_offset_lorentz_elliptic",
    "paper2_sec43_offset_hybrid4_elliptic",
    "paper2_sec44_hybrid20_gramian",
    "paper1_equatorial_asymptotic_lqr",
    "paper1_polar_asymptotic_lqr",
    "paper1_fig7_polar_impulsive_rk1e6",
    "paper1_fig7_polar_impulsive_rk1e8",
    "paper1_fig7_polar_impulsive_rk1e10",
]

# Paper 2's tables, as the scenario files carry them: Table 1 (Sec. 4.2) and Table 2 (Sec. 4.4).
TABLES = {
    "Table 1": ["paper2_sec42_lorentz_elliptic", "paper2_sec42_hybrid4_elliptic"],
    "Table 2": ["paper2_sec44_hybrid20_gramian"],
}
TABLE1_CASES = ["paper2_sec42_hybrid4_circular", "paper2_sec42_hybrid4_elliptic",
                "paper2_sec42_lorentz_elliptic"]

MEASURES = [
    ("cost", "cost J (paper 2 eq. 18; paper 1 rows: the LQR cost of its own weights)", "-"),
    ("rms_charge", "RMS specific charge", "C/kg"),
    ("rms_lorentz", "RMS Lorentz acceleration", "N/kg"),
    ("impulse_rms", "impulse RMS sqrt(sum nu^2 / N)", "N s/kg"),
    ("rms_position", "RMS position error", "m"),
    ("rms_velocity", "RMS velocity error", "m/s"),
    ("max_x", "max abs e_H,1 (radial)", "m"),
    ("max_y", "max abs e_H,2 (along-track)", "m"),
    ("max_z", "max abs e_H,3 (cross-track)", "m"),
    ("max_position_norm", "max norm of e_H", "m"),
    ("dv_per_orbit", "mean sum abs(nu_k) per orbit", "m/s"),
    ("max_charge", "max abs specific charge", "C/kg"),
]

READINGS = {0: "osculating l, e", 1: "nominal l, e", 2: "as printed"}

# Centred dipole of the IGRF (nT, reference radius 6371.2 km): g10, g11, h11 per epoch, from the
# IGRF-14 coefficient file (DGRF values for 1975, 2000, 2015). 1975 is our default (the epoch of
# Wertz's Appendix H).
IGRF_DIPOLE = {
    1975: (-30100.0, -2013.0, 5675.0),
    2000: (-29619.4, -1728.2, 5186.1),
    2015: (-29441.46, -1501.77, 4795.99),
}
FIELD_FMUS = ("plant", "controller")


def check_igrf() -> None:
    """When ppigrf is installed, its IGRF-14 file must carry the dipole terms above."""
    try:
        import ppigrf
    except ImportError:
        return
    shc = Path(ppigrf.__file__).parent / "IGRF14.shc"
    rows = [l.split() for l in shc.read_text().splitlines() if not l.startswith("#")]
    epochs = [float(x) for x in rows[1]]
    coef = {(int(r[0]), int(r[1])): [float(x) for x in r[2:]] for r in rows[2:]}
    for year, (g10, g11, h11) in IGRF_DIPOLE.items():
        k = epochs.index(float(year))
        assert (coef[(1, 0)][k], coef[(1, 1)][k], coef[(1, -1)][k]) == (g10, g11, h11), year


def dipole(year: int) -> tuple[float, float, float]:
    """B0 [T], axis coelevation [rad] and east longitude [rad] of the axis direction (g11, h11, g10)."""
    g10, g11, h11 = IGRF_DIPOLE[year]
    b0 = math.sqrt(g10 * g10 + g11 * g11 + h11 * h11) * 1e-9
    return b0, math.atan2(math.hypot(g11, h11), g10), math.atan2(h11, g11)


def field_sets(**values: float) -> list[str]:
    return [f"{fmu}.{k}={v!r}" for k, v in values.items() for fmu in FIELD_FMUS]


def run(name: str, sets: list[str], tag: str, plots: bool = False) -> dict:
    out = OUT / (name + tag)
    cmd = [str(MASTER), "--quiet", "--scenario", str(ROOT / "scenarios" / f"{name}.toml"),
           "--fmu-dir", str(FMUS), "--out", str(out), "--output-every", "0"]
    if not plots:
        cmd.append("--no-plots")
    for s in sets:
        cmd += ["--set", s]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{name} {sets}: {done.stderr}")
    m = json.loads((out / "metrics.json").read_text())
    m["max_x"], m["max_y"], m["max_z"] = m.pop("max_position")
    m["dir"] = out
    return m


def try_run(name: str, sets: list[str], tag: str) -> tuple[dict | None, str]:
    """Like `run`, but a failed run returns (None, the master's last error line)."""
    out = OUT / (name + tag)
    cmd = [str(MASTER), "--quiet", "--no-plots", "--scenario", str(ROOT / "scenarios" / f"{name}.toml"),
           "--fmu-dir", str(FMUS), "--out", str(out), "--output-every", "0"]
    for s in sets:
        cmd += ["--set", s]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        errors = [l for l in done.stderr.splitlines() if "ERROR" in l or "Error" in l]
        return None, (errors[0] if errors else done.stderr.strip().splitlines()[-1])
    return json.loads((out / "metrics.json").read_text()), ""


def fig7_si_section(scen: dict) -> list[str]:
    """Paper 1 Fig. 7 with delta a in metres (me_scaling = 1): the design is stiff, so it needs
    the Radau IIA Riccati pass (riccati_method = 1); what the closed loop then does."""
    lines = ["## Paper 1 Fig. 7 with SI scaling", "",
             "The Fig. 7 scenarios again, with the state scaled in SI units (delta a in metres,",
             "`me_scaling = 1`) instead of delta a / a, the paper's weights unchanged. RK4 diverges on this",
             "design at any practical step (peak closed-loop rate about 2300 1/s); the Radau IIA Riccati",
             "pass (`riccati_method = 1`, 1 s) gives a finite design. The closed loop at the scenarios'",
             "1 s communication step:", "",
             "| scenario | R_k | paper dv per orbit [m/s] | ours, delta a / a [m/s] | ours, SI | outcome (SI) |",
             "|---|---|---|---|---|---|"]
    for name in [n for n in SCENARIOS if n.startswith("paper1_fig7")]:
        sc = scen[name]
        base, _ = try_run(name, [], "_fig7_relative_a")
        si, err = try_run(name, ["controller.me_scaling=1", "controller.riccati_method=1"], "_fig7_si")
        paper = sc.get("paper", {}).get("dv_per_orbit")
        dv = lambda m: fmt(m["dv_per_orbit"]) if m else "-"
        outcome = "ran: max |e_H| " + fmt(si["max_position_norm"]) + " m" if si else err.replace("|", "/")
        lines.append(f"| {name} | {fmt(sc['controller']['me_R_k'])} | {fmt(paper)} | {dv(base)} | {dv(si)} | {outcome} |")
    lines += ["", "With the paper's weights on SI-scaled states the law commands specific charges beyond",
              "0.03 C/kg within the first minutes (the plant warns) and throws the deputy out of the",
              "linearized regime; no delta-v per orbit exists to set beside the paper's. The weights of",
              "Fig. 7 belong to the delta a / a scaling.", ""]
    return lines


def run_core(sc: dict, mode: str) -> dict:
    """The closed loop on the core (examples/stage_law.rs), ZOH or the law at every RK4 stage.
    Its parameters are the defaults of ControllerParams and PlantParams (paper 2 Sec. 4.2) but
    for the reference, reading, impulses and alpha0 taken from the scenario; the caller checks
    that its ZOH run reproduces the FMU run."""
    c = sc["controller"]
    cmd = [str(STAGE_LAW), "--mode", mode, "--reference", str(c["reference"]),
           "--impulses-per-orbit", str(c["impulses_per_orbit"]), "--orbits", repr(float(sc["orbits"]))]
    if "alpha0" in c:
        cmd += ["--alpha0", repr(float(c["alpha0"]))]
    if c["reference"] == 1:
        cmd += ["--eq16-reading", str(c["eq16_reading"])]
    assert sc["comm_step"] == 0.1 and not any(sc["deputy_offset"]), "stage_law runs h = 0.1 s from the reference"
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"stage_law {cmd}: {done.stderr}")
    out = json.loads(done.stdout)
    m = out["metrics"]
    m["cost_printed"] = m["cost"] + out["half_impulse_terms"]
    return m


def fmt(v) -> str:
    if v is None:
        return "-"
    if v == 0:
        return "0"
    return f"{v:.3g}" if 1e-2 <= abs(v) < 1e4 else f"{v:.3e}"


def quad(w: list[float], x: list[float]) -> float:
    return sum(wi * xi * xi for wi, xi in zip(w, x))


def cost_split(sc: dict, m: dict) -> dict:
    """Eq. 18 rebuilt from the trajectory CSV and the metrics: J = ½ e_fᵀ S e_f
    + ½ ∫ (eᵀ Q_ct e + R_ct q²) dt + ½ Σ_k (e_kᵀ Q_ds e_k + ν_kᵀ R_ds ν_k), with e_k the error
    before the impulse (the CSV's e at t_k) and Σ ν_kᵀ R_ds ν_k = R_ds N impulse_rms² (R_ds is a
    multiple of the identity). Checked against the controller's J (which uses the post-impulse
    error on the step after t_k; the difference is below 1e-6 of J). Returns ½ Σ_k (...) as J has
    it, and J as printed (no ½ on the impulse sum: J plus that amount again)."""
    c = sc["controller"]
    q_ct = [c["Q_ct_pos"]] * 3 + [c["Q_ct_vel"]] * 3
    q_ds = [c["Q_ds_pos"]] * 3 + [c["Q_ds_vel"]] * 3
    s_w = [c["S_pos"]] * 3 + [c["S_vel"]] * 3
    data = pandas.read_csv(m["dir"] / "trajectory.csv").to_numpy()
    t, e, q = data[:, 0], data[:, 7:13], data[:, 13]
    h = numpy.diff(t)
    state = e**2 @ numpy.array(q_ct)
    cont = float(numpy.sum(0.25 * h * (state[:-1] + state[1:]) + 0.5 * h * c["R_ct"] * q[:-1] ** 2))
    n_imp = m["impulses"]
    period = m["horizon"] / sc["orbits"]
    per_orbit = c["impulses_per_orbit"]
    times = [c["first_impulse"] + k * period / per_orbit for k in range(n_imp)] if n_imp else []
    state_imp = 0.0
    for tk in times:
        j = int(numpy.searchsorted(t, tk - 1e-5))
        assert abs(t[j] - tk) < 1e-5, f"no communication point at t_k = {tk}"
        state_imp += quad(q_ds, e[j])
    imp = state_imp + c["R_ds"] * n_imp * m["impulse_rms"] ** 2
    rebuilt = 0.5 * quad(s_w, e[-1]) + cont + 0.5 * imp
    assert abs(rebuilt - m["cost"]) < 1e-6 * m["cost"], (rebuilt, m["cost"])
    return {"half_impulses": 0.5 * imp, "cost_printed": m["cost"] + 0.5 * imp, "rebuilt": rebuilt}


def dev(runs: list[tuple[dict, dict]]) -> tuple[float, float, int]:
    """Mean and max |ours/paper − 1| over the measures the paper gives (non-zero values)."""
    d = [abs(m[k] / p - 1) for m, paper in runs for k, p in paper.items() if p]
    return sum(d) / len(d), max(d), len(d)


def readings_section(all_runs: dict, scen: dict) -> list[str]:
    lines = [
        "## Eq. 16 readings against paper 2's tables",
        "",
        "Deviation |ours/paper - 1| over every measure the paper gives for the elliptic-reference",
        "cases (Table 1: the Lorentz-only and 4-impulse elliptic columns, 6 measures each, the",
        "Lorentz-only impulse measure 0 left out; Table 2: its 6 measures).",
        "",
        "| table | measures | " + " | ".join(f"mean, {READINGS[r]} ({r})" for r in READINGS)
        + " | " + " | ".join(f"max, {READINGS[r]} ({r})" for r in READINGS) + " |",
        "|" + "---|" * (2 + 2 * len(READINGS)),
    ]
    for table, names in {**TABLES, "Tables 1 and 2": sum(TABLES.values(), [])}.items():
        stats = {r: dev([(all_runs[n][r], scen[n].get("paper", {})) for n in names]) for r in READINGS}
        count = stats[0][2]
        lines.append(f"| {table} | {count} | " + " | ".join(f"{stats[r][0]:.3f}" for r in READINGS)
                     + " | " + " | ".join(f"{stats[r][1]:.3f}" for r in READINGS) + " |")
    lines += ["", "Per case, the headline measures (lengths in m, Δv in m/s per orbit):", "",
              "| case | measure | " + " | ".join(f"{READINGS[r]} ({r})" for r in READINGS) + " | paper |",
              "|" + "---|" * (3 + len(READINGS))]
    for names in TABLES.values():
        for n in names:
            paper = scen[n].get("paper", {})
            for key in ("rms_position", "cost", "max_x", "max_y", "max_z", "dv_per_orbit"):
                if key in paper:
                    lines.append(f"| {n} | {key} | " + " | ".join(fmt(all_runs[n][r][key]) for r in READINGS)
                                 + f" | {fmt(paper[key])} |")
    return lines + [""]


def sensitivity_section(scen: dict) -> list[str]:
    pi = math.pi
    variants = [("as in the scenario file (DGRF 1975, Greenwich 0, alpha0 = pi/2)", [])]
    for year in (2000, 2015):
        b0, col, lon = dipole(year)
        variants.append((f"(a) IGRF {year} dipole: B0 = {b0 * 1e9:.0f} nT, coelevation "
                         f"{math.degrees(col):.2f} deg, east longitude {math.degrees(lon):.2f} deg",
                         field_sets(B0=b0, dipole_coelevation=col, dipole_longitude=lon)))
    for label, g in (("pi/2", pi / 2), ("pi", pi), ("3pi/2", 3 * pi / 2)):
        variants.append((f"(b) Greenwich angle at t = 0: {label}", field_sets(greenwich_angle0=g)))
    b0, col, lon = dipole(1975)
    assert abs(b0 - 3.0696e-5) < 1e-9 and abs(math.degrees(col) - 168.7) < 0.05 \
        and abs(math.degrees(lon) - 109.5) < 0.05, "1975 dipole against the FMU defaults"
    lines = [
        "## Sensitivity of the Table 1 cases to choices paper 2 leaves unstated",
        "",
        "One choice varied at a time from the scenario file, field parameters set on both FMUs.",
        "Ratios are ours / paper 2 Table 1. J is eq. 18 with ½ on the impulse sum (our reading, the",
        "one under which eq. 19b is the Riccati jump); \"J as printed\" adds the other half of the",
        "impulse terms, ½ Σ (e_kᵀ Q_ds e_k + ν_kᵀ R_ds ν_k), rebuilt from the trajectory CSV (choice",
        "(d); it leaves every trajectory unchanged). Impulse measure: sqrt(Σ ν_k² / N). Choice (e)",
        "closes the loop on the Rust core (`examples/stage_law.rs`: `plant::Plant`,",
        "`ControlLaw::command`) with the charge of eq. 20a recomputed from the state at each of the",
        "four RK4 stages instead of held over the 0.1 s step; the same loop with the hold reproduces",
        "the FMU run of the first row to 1e-6 (checked by the script), and J there is accrued at the",
        "communication points as in the FMU.",
        "",
        "| case | variant | RMS position [m] | /paper | RMS charge /paper | J | /paper | J as printed (d) | /paper | impulse measure /paper | Δv per orbit [m/s] |",
        "|" + "---|" * 11,
    ]
    for name in TABLE1_CASES:
        sc = scen[name]
        paper = sc["paper"]
        cases = list(variants)
        if sc["controller"]["reference"] == 0:
            cases.append(("(c) alpha0 = 0", ["controller.alpha0=0.0"]))
        ratio = lambda v, key: fmt(v / paper[key]) if paper.get(key) else "-"

        def row(label: str, m: dict) -> str:
            return (f"| {name} | {label} | {fmt(m['rms_position'])} | {ratio(m['rms_position'], 'rms_position')}"
                    f" | {ratio(m['rms_charge'], 'rms_charge')} | {fmt(m['cost'])} | {ratio(m['cost'], 'cost')}"
                    f" | {fmt(m['cost_printed'])} | {ratio(m['cost_printed'], 'cost')}"
                    f" | {ratio(m['impulse_rms'], 'impulse_rms')} | {fmt(m['dv_per_orbit'])} |")

        for k, (label, sets) in enumerate(cases):
            m = run(name, sets, f"_sens_{k}")
            m["cost_printed"] = cost_split(sc, m)["cost_printed"]
            if k == 0:
                base = m
            lines.append(row(label, m))
        zoh = run_core(sc, "zoh")
        for key in ("rms_position", "rms_charge", "cost", "cost_printed", "impulse_rms"):
            assert abs(zoh[key] - base[key]) <= 1e-6 * abs(base[key]), (name, key, zoh[key], base[key])
        lines.append(row("(e) eq. 20a evaluated at every RK4 stage (core loop, no FMU)", run_core(sc, "stage")))
    return lines + [""]


def main() -> None:
    check_igrf()
    FIG.mkdir(parents=True, exist_ok=True)
    scen = {n: tomllib.loads((ROOT / "scenarios" / f"{n}.toml").read_text()) for n in SCENARIOS}
    lines = [
        "# Results against the papers",
        "",
        "Regenerated by `scripts/results.sh` (do not edit by hand). Every run goes through the two",
        "FMUs (FormationPlant.fmu, HybridLqrController.fmu) with the Rust master, RK4 at 0.1 s in the",
        "plant, communication step 0.1 s, 10 orbits, J2 and the Lorentz force on in the plant, tilted",
        "dipole DGRF 1975 (B0 = 30 696 nT, axis coelevation 168.7 deg, east longitude 109.5 deg),",
        "Greenwich angle 0 at t = 0. The measures follow the definitions under paper 2's Table 1",
        "(RMS over the 10-orbit horizon) and its Table 2. J includes 1/2 on the impulse terms, the",
        "reading under which eq. 19b is the Riccati jump of eq. 18.",
        "",
        "Eq. 16 is evaluated in three readings (`eq16_reading`): (0) l and e of the *osculating*",
        "orbit of the measured chief state, angle re-normalized; (1) l and e of the chief's *nominal*",
        "(initial) elements, angle re-normalized; (2) *as printed*: eq. 16's cos θ and sin θ with the",
        "nominal l, e fed to eq. 14-15 unchanged. r_c, v_c, h_c are measured in all three. Columns:",
        "ours with each reading, the paper's value, and ours / paper per reading. The plots are of the",
        "reading the scenario file sets.",
        "",
    ]
    all_runs = {}
    for name in SCENARIOS:
        sc = scen[name]
        paper = sc.get("paper", {})
        ctrl = sc["controller"]
        elliptic = ctrl.get("formulation", 0) == 0 and ctrl.get("reference", 1) == 1
        nominal = ctrl.get("eq16_reading", 1) if elliptic else None
        if elliptic:
            runs = {r: run(name, [f"controller.eq16_reading={r}"], f"_eq16_{r}", plots=r == nominal)
                    for r in READINGS}
        else:
            runs = {None: run(name, [], "", plots=True)}
        all_runs[name] = runs
        main_run = runs[nominal]
        for png in ("position_error.png", "specific_charge.png"):
            shutil.copy(main_run["dir"] / png, FIG / f"{name}_{png}")
        lines += [f"## {name}", "", sc["description"] + ".", ""]
        if elliptic:
            head = ("| measure | unit | " + " | ".join(f"ours, {READINGS[r]} ({r})" for r in runs)
                    + " | paper | " + " | ".join(f"({r}) / paper" for r in runs) + " |")
        else:
            head = "| measure | unit | ours | paper | ours/paper |"
        lines += [head, "|" + "---|" * (head.count("|") - 1)]
        for key, label, unit in MEASURES:
            p = paper.get(key)
            ratios = " | ".join(fmt(runs[r][key] / p) if p else "-" for r in runs)
            lines.append(f"| {label} | {unit} | " + " | ".join(fmt(runs[r][key]) for r in runs)
                         + f" | {fmt(p)} | {ratios} |")
        which = f" (reading {nominal}, the scenario file's)" if elliptic else ""
        lines += ["", f"Impulses: {main_run['impulses']}.", "",
                  f"![position error{which}](figures/{name}_position_error.png)", "",
                  f"![specific charge{which}](figures/{name}_specific_charge.png)", ""]
    lines += readings_section(all_runs, scen)
    lines += sensitivity_section(scen)
    lines += fig7_si_section(scen)
    lines += [(ROOT / "docs" / "results_discussion.md").read_text()]
    DOC.write_text("\n".join(lines))
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
