"""Paper 1 (Sobiesiak & Damaren 2015) asymptotic LQR, checked independently of the Rust CARE
solver: `analysis floquet` designs both Table 1 cases and writes A_c, G = B_ss B_ssᵀ (eq. 21), Q,
P_ss, the Gramian eigenvalues, ν0 and the closed-loop Floquet multipliers; here scipy solves
eq. 20 again and the Floquet structure of Table 2 is checked.

The example is built once per session (`cargo build --release -p lorentz_master --example analysis`)."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
import scipy.linalg

import helpers

ANALYSIS_EXE = helpers.TARGET_DIR / "release" / "examples" / "analysis"
CASES = ("equatorial", "polar")


@pytest.fixture(scope="session")
def analysis_exe():
    cargo = shutil.which("cargo") or "cargo"
    helpers.run([cargo, "build", "--release", "-p", "lorentz_master", "--example", "analysis"])
    assert ANALYSIS_EXE.is_file()
    return ANALYSIS_EXE


def _floquet(exe, out, scaling: str) -> dict:
    p = subprocess.run([str(exe), "--scaling", scaling, "floquet", "--out", str(out), "--repeat", "1"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads((out / "floquet.json").read_text())


@pytest.fixture(scope="session")
def floquet_relative_a(analysis_exe, tmp_path_factory) -> dict:
    return _floquet(analysis_exe, tmp_path_factory.mktemp("paper1_rel"), "relative-a")


def _matrices(case: dict):
    a = np.array(case["A_c"])
    g = np.array(case["G"])
    q = np.array(case["Q"])
    p = np.array(case["P_ss"])
    return a, g, q, p


def _sqrt_psd(g: np.ndarray) -> np.ndarray:
    """Symmetric square root B = V sqrt(Λ) Vᵀ of the positive semidefinite G (B Bᵀ = G)."""
    g = 0.5 * (g + g.T)
    w, v = np.linalg.eigh(g)
    assert w.min() > -1e-12 * w.max(), f"G is not positive semidefinite: {w}"
    return (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T


@pytest.mark.parametrize("name", CASES)
def test_p_ss_matches_scipy_care(floquet_relative_a, name):
    """(a) P_ss solves 0 = PA + AᵀP − PGP + Q (eq. 20) as scipy's Schur solver does, with
    B = G^(1/2) and R = 1 (the balanced factor keeps the Hamiltonian well scaled)."""
    a, g, q, p = _matrices(floquet_relative_a[name])
    b = _sqrt_psd(g)
    assert np.allclose(b @ b.T, g, rtol=0, atol=1e-12 * np.abs(g).max())
    p_ref = scipy.linalg.solve_continuous_are(a, b, q, np.eye(b.shape[1]))
    rel = np.linalg.norm(p - p_ref) / np.linalg.norm(p_ref)
    assert rel < 1e-8, f"{name}: |P - P_scipy| / |P_scipy| = {rel:.3e}"
    assert np.linalg.eigvals(a - g @ p).real.max() < 0, "P_ss is not stabilizing"


@pytest.mark.parametrize("name", CASES)
def test_care_residual(floquet_relative_a, name):
    """(b) The CARE residual of our P, relative as in src/control/care.rs::residual."""
    a, g, q, p = _matrices(floquet_relative_a[name])
    pa, pgp = p @ a, p @ g @ p
    res = np.linalg.norm(pa + pa.T - pgp + q) / (2 * np.linalg.norm(pa) + np.linalg.norm(pgp) + np.linalg.norm(q))
    assert res < 1e-9, f"{name}: residual {res:.3e}"
    assert abs(res - floquet_relative_a[name]["care_residual"]) < 1e-12


@pytest.mark.parametrize("name", CASES)
def test_floquet_structure(floquet_relative_a, name):
    """(c) Table 2's structure: one multiplier on the unit circle (the uncontrollable mode, within
    1e-3), the other five inside it."""
    m = np.array(floquet_relative_a[name]["multipliers_abs"])
    assert m.shape == (6,) and np.all(np.isfinite(m))
    k = int(np.argmin(np.abs(m - 1.0)))
    assert abs(m[k] - 1.0) < 1e-3, f"{name}: multipliers {m}"
    others = np.delete(m, k)
    assert np.all(others < 1.0), f"{name}: multipliers {m}"


def test_nu0_is_delta_a_for_equatorial(floquet_relative_a):
    """(d) With the relative-a scaling ν0 is δa-dominated near the equator (paper 1 Sec. III)."""
    nu0 = np.array(floquet_relative_a["equatorial"]["nu0"])
    assert abs(np.linalg.norm(nu0) - 1.0) < 1e-12
    assert abs(nu0[0]) > 0.9, f"nu0 = {nu0}"
    assert int(np.argmax(np.abs(nu0))) == 0
    eig = np.array(floquet_relative_a["equatorial"]["eigenvalues"])
    assert np.all(np.diff(eig) >= 0), "eigenvalues not ascending"
    assert abs(eig[0]) < 1e-12 * eig[-1], "Gramian not singular"
