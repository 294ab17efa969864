//! Nonsingular orbital elements z = [a, i, Ω, q1, q2, λ] and the first-order J2 map between
//! osculating and (Brouwer) mean elements (paper 1, Sec. II).
//!
//! # Element set
//! Paper 1 (Sobiesiak & Damaren 2015, Sec. II, text below eq. 1) uses
//! z = [a, i, Ω, q1, q2, λ]ᵀ with q1 = e cos ω, q2 = e sin ω, λ = M + ω; its eq. 5 adds
//! η = sqrt(1 − q1² − q2²), p = a η², h = sqrt(μ p). The set stays regular as e → 0 (q1, q2 → 0
//! and λ becomes the mean argument of latitude) but not as i → 0, where Ω, and with it the
//! reference direction of ω, is undefined. Convention (the same as
//! [`kepler::state_to_elements`](super::kepler::state_to_elements)): when the node vector is
//! shorter than [`SINGULAR_TOL`] |h| (i ≲ 1e-11 rad), Ω = 0 and ω, λ are measured from the ECI
//! 1-axis. The near-equatorial case of paper 1 (Sec. IV.A.2) uses ī = 1 deg, where every function
//! here is regular and accurate.
//!
//! # Osculating ↔ mean map
//! [`mean_to_osculating`] and [`osculating_to_mean`] implement the first-order J2 map of Schaub &
//! Junkins, *Analytical Mechanics of Space Systems*, Appendix F, eqs. (F.1)–(F.22) (numbering of
//! the 4th ed., 2018; the appendix is the one cited by paper 1 as ref. 16). That map is Brouwer's
//! (1959) first-order theory with Lyddane's (1963, AJ 68, 555) modification: the corrections are
//! formed for a, e, e·δM, i, sin(i/2)·δΩ and the longitude M + ω + Ω, then recombined (F.14–F.22),
//! so no correction is divided by e or by sin i. It contains
//! * the **short-period** J2 terms (those depending on the true anomaly f), and
//! * Brouwer's first-order **long-period** J2 terms (those in cos 2ω, sin 2ω only: δe₁ of F.8 and
//!   the matching pieces of F.10–F.13). Every long-period term carries a factor 1/(1 − 5 cos² i)
//!   or its square and is therefore **singular at the critical inclination** i = 63.43° (and
//!   116.57°). Those terms are proportional to e or e², so for the paper's e = 0.001 they are
//!   small away from the critical inclination, but they grow without bound close to it.
//!   [`Periodics::ShortOnly`] (via [`mean_to_osculating_with`] / [`osculating_to_mean_with`])
//!   drops them; the short-period-only map has no critical-inclination singularity and its "mean"
//!   elements still contain the (slow, O(J2 e)) long-period oscillations.
//!
//! The direction is selected as in Schaub: γ2 = ±(J2/2)(R_e/a)² with + for mean → osculating
//! (evaluated at the mean elements) and − for osculating → mean (evaluated at the osculating
//! elements). The two are therefore inverses only to first order: the round trip returns its
//! input up to O(J2²) (see the tests).
//!
//! **i → 0.** In the Lyddane form the node correction enters only as sin(i/2)·δΩ and the short-
//! period δi is ∝ sin i cos i, so the map is regular at i = 0 (there Ω is kept as given and the
//! whole longitude correction goes into λ). The one 1/tan i in the appendix, the long-period δi
//! of F.10, −e δe₁/(η² tan i), is evaluated in the algebraically identical factored form
//! −(γ2′/8) e² sin i cos i (1 − 15 cos² i)/(1 − 5 cos² i) cos 2ω (using
//! 1 − 11c² − 40c⁴/(1 − 5c²) = (1 − c²)(1 − 15c²)/(1 − 5c²)), which is finite at i = 0.
//! Valid for 0 <= i < 180° and 0 <= e < 1 (bound orbits with perigee well above R_e).
//!
//! Angles: the state conversion returns Ω and λ in [0, 2π); the maps add their corrections to the
//! input angles without wrapping, so z_osc − z_mean is the small correction itself.

use super::constants::GravityParams;
use super::kepler::{Elements, SINGULAR_TOL, elements_to_state, mean_from_true, true_from_mean, wrap_two_pi};
use nalgebra::{Vector3, Vector6};
use std::f64::consts::{PI, TAU};

/// Nonsingular orbital elements z = [a, i, Ω, q1, q2, λ]ᵀ of paper 1 (Sec. II, below eq. 1):
/// a [m], i [rad], Ω [rad], q1 = e cos ω [-], q2 = e sin ω [-], λ = M + ω [rad].
/// Osculating or mean (z̄) depending on context; index with [`A`], [`INC`], [`RAAN`], [`Q1`],
/// [`Q2`], [`LAMBDA`].
pub type Nonsingular = Vector6<f64>;

/// Index of the semimajor axis a in [`Nonsingular`].
pub const A: usize = 0;
/// Index of the inclination i.
pub const INC: usize = 1;
/// Index of the right ascension of the ascending node Ω.
pub const RAAN: usize = 2;
/// Index of q1 = e cos ω.
pub const Q1: usize = 3;
/// Index of q2 = e sin ω.
pub const Q2: usize = 4;
/// Index of the mean argument of latitude λ = M + ω.
pub const LAMBDA: usize = 5;

/// Which periodic terms of Schaub & Junkins' Appendix F map are applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Periodics {
    /// Short- and long-period terms: the full Appendix F map (singular at i = 63.43°).
    ShortAndLong,
    /// Short-period terms only (regular at every inclination).
    ShortOnly,
}

/// Builds z from its components.
pub fn nonsingular(a: f64, i: f64, raan: f64, q1: f64, q2: f64, lambda: f64) -> Nonsingular {
    Vector6::new(a, i, raan, q1, q2, lambda)
}

/// Wraps an angle into (−π, π].
fn wrap_pi(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(TAU) - PI;
    if y <= -PI { y + TAU } else { y }
}

/// Classical elements (e, ω, M) behind z; ω = 0 when q1 = q2 = 0.
fn ecc_argp_mean_anomaly(z: &Nonsingular) -> (f64, f64, f64) {
    let (q1, q2) = (z[Q1], z[Q2]);
    let e = q1.hypot(q2);
    let argp = if e == 0.0 { 0.0 } else { q2.atan2(q1) };
    (e, argp, z[LAMBDA] - argp)
}

/// Osculating nonsingular elements from an ECI state (bound orbits).
///
/// q1, q2 are the components of the eccentricity vector along the node line and along ĥ × node,
/// so they need no division by e; λ = u − (f − M) with u the argument of latitude and f − M the
/// equation of the centre (→ 0 with e). Ω = 0 (node taken along the ECI 1-axis) when the node
/// vector is shorter than [`SINGULAR_TOL`] |h|. Ω and λ are wrapped into [0, 2π).
pub fn state_to_nonsingular(mu: f64, r: &Vector3<f64>, v: &Vector3<f64>) -> Nonsingular {
    let h = r.cross(v);
    let rn = r.norm();
    let hn = h.norm();
    let a = -mu / (2.0 * (0.5 * v.norm_squared() - mu / rn));
    let i = h.x.hypot(h.y).atan2(h.z);
    let node = Vector3::new(-h.y, h.x, 0.0);
    let nn = node.norm();
    let equatorial = nn <= SINGULAR_TOL * hn;
    let raan = if equatorial { 0.0 } else { wrap_two_pi(node.y.atan2(node.x)) };
    let x_ref = if equatorial { Vector3::x() } else { node / nn };
    let y_ref = (h / hn).cross(&x_ref);
    let e_vec = v.cross(&h) / mu - r / rn;
    let (q1, q2) = (e_vec.dot(&x_ref), e_vec.dot(&y_ref));
    let e = q1.hypot(q2);
    let u = r.dot(&y_ref).atan2(r.dot(&x_ref));
    let lambda = if e == 0.0 {
        u
    } else {
        let f = u - q2.atan2(q1);
        u - wrap_pi(f - mean_from_true(f, e))
    };
    nonsingular(a, i, raan, q1, q2, wrap_two_pi(lambda))
}

/// ECI position and velocity from nonsingular elements (via e, ω = atan2(q2, q1), M = λ − ω,
/// Kepler's equation and [`elements_to_state`]); exact for any e < 1, including e = 0.
pub fn nonsingular_to_state(mu: f64, z: &Nonsingular) -> (Vector3<f64>, Vector3<f64>) {
    let (e, argp, m) = ecc_argp_mean_anomaly(z);
    let el = Elements { a: z[A], e, i: z[INC], raan: z[RAAN], argp, nu: true_from_mean(m, e) };
    elements_to_state(mu, &el)
}

/// Schaub & Junkins App. F, eqs. (F.1)–(F.22), applied to z with γ2 = sgn (J2/2)(R_e/a)²
/// (sgn = +1: mean → osculating, −1: osculating → mean), output assembled in nonsingular form.
fn brouwer_map(z: &Nonsingular, g: &GravityParams, sgn: f64, periodics: Periodics) -> Nonsingular {
    let a = z[A];
    let i = z[INC];
    let raan = z[RAAN];
    let (e, w, m) = ecc_argp_mean_anomaly(z);
    let f = true_from_mean(m, e);
    let lp = match periodics {
        Periodics::ShortAndLong => 1.0,
        Periodics::ShortOnly => 0.0,
    };

    let e2 = e * e;
    let eta = (1.0 - e2).sqrt();
    let eta2 = eta * eta;
    let eta3 = eta2 * eta;
    let eta6 = eta3 * eta3;
    let gamma2 = sgn * 0.5 * g.j2 * (g.r_e / a).powi(2); // (F.1), (F.2)
    let gp = gamma2 / (eta2 * eta2); // γ2′, (F.3)
    let (si, ci) = i.sin_cos();
    let c2 = ci * ci;
    let s2 = si * si;
    let den = 1.0 - 5.0 * c2; // zero at the critical inclination
    // 1 − 11c² − 40c⁴/(1 − 5c²) = s²(1 − 15c²)/(1 − 5c²): the long-period factor of F.8, F.11, F.12.
    let k_lp = s2 * (1.0 - 15.0 * c2) / den;

    let (sf, cf) = f.sin_cos();
    let a_r = (1.0 + e * cf) / eta2; // a/r, (F.6)
    let a_r3 = a_r * a_r * a_r;
    let aeta_r2 = (a_r * eta).powi(2); // (aη/r)²
    let (s2w, c2w) = (2.0 * w).sin_cos();
    let (s2wf, c2wf) = (2.0 * w + f).sin_cos();
    let (s2w2f, c2w2f) = (2.0 * w + 2.0 * f).sin_cos();
    let (s2w3f, c2w3f) = (2.0 * w + 3.0 * f).sin_cos();
    // f − M + e sin f with f − M on the principal branch (f and M may differ by 2π as computed).
    let fme = wrap_pi(f - m) + e * sf;

    // (F.7)
    let a_new = a + a * gamma2 * ((3.0 * c2 - 1.0) * (a_r3 - 1.0 / eta3) + 3.0 * s2 * a_r3 * c2w2f);

    // (F.8), long period.
    let de1 = lp * gp / 8.0 * e * eta2 * k_lp * c2w;
    // (F.9)
    let poly = 3.0 * cf + 3.0 * e * cf * cf + e2 * cf * cf * cf;
    let de = de1
        + 0.5
            * eta2
            * (gamma2
                * ((3.0 * c2 - 1.0) / eta6 * (e * eta + e / (1.0 + eta) + poly)
                    + 3.0 * s2 / eta6 * (e + poly) * c2w2f)
                - gp * s2 * (3.0 * c2wf + c2w3f));
    // (F.10); the long-period part −e δe₁/(η² tan i) in factored, i = 0-regular form.
    let di = -lp * gp / 8.0 * e2 * si * ci * (1.0 - 15.0 * c2) / den * c2w
        + 0.5 * gp * ci * si * (3.0 * c2w2f + 3.0 * e * c2wf + e * c2w3f);
    // Short-period node term shared by (F.11) and (F.13).
    let sp_node = -0.5 * gp * ci * (6.0 * fme - 3.0 * s2w2f - 3.0 * e * s2wf - e * s2w3f);
    // Long-period node term of (F.13).
    let lp_node = -lp * gp / 8.0 * e2 * ci * (11.0 + 80.0 * c2 / den + 200.0 * c2 * c2 / (den * den)) * s2w;
    // (F.11): correction to the longitude M + ω + Ω.
    let d_long = lp * gp / 8.0 * eta3 * k_lp * s2w
        - lp * gp / 16.0
            * (2.0 + e2
                - 11.0 * (2.0 + 3.0 * e2) * c2
                - 40.0 * (2.0 + 5.0 * e2) * c2 * c2 / den
                - 400.0 * e2 * c2 * c2 * c2 / (den * den))
            * s2w
        + gp / 4.0 * (-6.0 * den * fme + (3.0 - 5.0 * c2) * (3.0 * s2w2f + 3.0 * e * s2wf + e * s2w3f))
        + lp_node
        + sp_node;
    // (F.12): e δM.
    let e_dm = lp * gp / 8.0 * e * eta3 * k_lp * s2w
        - gp / 4.0
            * eta3
            * (2.0 * (3.0 * c2 - 1.0) * (aeta_r2 + a_r + 1.0) * sf
                + 3.0 * s2 * ((-aeta_r2 - a_r + 1.0) * s2wf + (aeta_r2 + a_r + 1.0 / 3.0) * s2w3f));
    // (F.13)
    let d_node = lp_node + sp_node;

    // (F.14)–(F.17) in nonsingular form: d2 + i d1 = (e + δe + i e δM) e^{iM} = e′ e^{iM′}.
    let (sm, cm) = m.sin_cos();
    let d1 = (e + de) * sm + e_dm * cm;
    let d2 = (e + de) * cm - e_dm * sm;
    // (F.18)–(F.21) as a rotation of the node by ΔΩ and a new half-inclination; the magnitude
    // of d3 + i d4 is sin(i′/2), cos(i′/2) ≈ cos(i/2) − sin(i/2) δi/2 (equal to first order, and
    // better conditioned than 2 asin near i = 180°). At i = 0 (and δi = 0) ΔΩ = atan2(0, 0) = 0.
    let (sh, ch) = (0.5 * i).sin_cos();
    let along = sh + 0.5 * ch * di;
    let across = sh * d_node;
    let d_raan = across.atan2(along);
    let i_new = 2.0 * along.hypot(across).atan2(ch - 0.5 * sh * di);
    let raan_new = raan + d_raan;
    // (F.22): λ′ = (M′ + ω′ + Ω′) − Ω′, and q1′ + i q2′ = e′ e^{iω′} = (d2 − i d1) e^{iλ′}.
    let lambda_new = z[LAMBDA] + d_long - d_raan;
    let (sl, cl) = lambda_new.sin_cos();
    let q1_new = d2 * cl + d1 * sl;
    let q2_new = d2 * sl - d1 * cl;
    nonsingular(a_new, i_new, raan_new, q1_new, q2_new, lambda_new)
}

/// Osculating nonsingular elements from mean ones: Schaub & Junkins App. F (first-order Brouwer–
/// Lyddane, short- and long-period J2 terms) with γ2 = +(J2/2)(R_e/ā)². Singular at the critical
/// inclination (see the module docs and [`mean_to_osculating_with`]).
pub fn mean_to_osculating(z_mean: &Nonsingular, g: &GravityParams) -> Nonsingular {
    brouwer_map(z_mean, g, 1.0, Periodics::ShortAndLong)
}

/// Mean nonsingular elements from osculating ones: the same map with γ2 = −(J2/2)(R_e/a)²
/// evaluated at the osculating elements (first-order inverse of [`mean_to_osculating`]).
pub fn osculating_to_mean(z_osc: &Nonsingular, g: &GravityParams) -> Nonsingular {
    brouwer_map(z_osc, g, -1.0, Periodics::ShortAndLong)
}

/// [`mean_to_osculating`] with a choice of the periodic terms applied.
pub fn mean_to_osculating_with(z_mean: &Nonsingular, g: &GravityParams, periodics: Periodics) -> Nonsingular {
    brouwer_map(z_mean, g, 1.0, periodics)
}

/// [`osculating_to_mean`] with a choice of the periodic terms removed.
pub fn osculating_to_mean_with(z_osc: &Nonsingular, g: &GravityParams, periodics: Periodics) -> Nonsingular {
    brouwer_map(z_osc, g, -1.0, periodics)
}

/// Mean nonsingular elements of an ECI state: [`state_to_nonsingular`] then [`osculating_to_mean`].
pub fn mean_from_state(r: &Vector3<f64>, v: &Vector3<f64>, g: &GravityParams) -> Nonsingular {
    osculating_to_mean(&state_to_nonsingular(g.mu, r, v), g)
}

/// ECI state of mean nonsingular elements: [`mean_to_osculating`] then [`nonsingular_to_state`].
pub fn state_from_mean(z_mean: &Nonsingular, g: &GravityParams) -> (Vector3<f64>, Vector3<f64>) {
    nonsingular_to_state(g.mu, &mean_to_osculating(z_mean, g))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::astro::gravity::acceleration;
    use crate::astro::kepler::{period, state_to_elements};

    const DEG: f64 = PI / 180.0;

    fn ang_diff(x: f64, y: f64) -> f64 {
        wrap_pi(x - y).abs()
    }

    /// Paper-1-like mean elements with e, i, and varied ω, M.
    fn sample_elements(a: f64, e: f64, i: f64, k: usize) -> Nonsingular {
        let w = 0.3 + 1.1 * k as f64;
        let m = 0.2 + 0.7 * k as f64;
        nonsingular(a, i, 0.4 + 0.9 * k as f64, e * w.cos(), e * w.sin(), wrap_two_pi(w + m))
    }

    #[test]
    fn eci_nonsingular_round_trip() {
        let mu = GravityParams::default().mu;
        let mut worst = 0.0_f64;
        for &e in &[0.001, 0.1] {
            for &i in &[1.0 * DEG, 45.0 * DEG, 90.0 * DEG, 98.0 * DEG] {
                for k in 0..12 {
                    let z = sample_elements(6.892e6, e, i, k);
                    let (r, v) = nonsingular_to_state(mu, &z);
                    let back = state_to_nonsingular(mu, &r, &v);
                    let (r2, v2) = nonsingular_to_state(mu, &back);
                    let dr = (r2 - r).norm();
                    let dv = (v2 - v).norm();
                    worst = worst.max(dr);
                    assert!(dr < 1e-6 && dv < 1e-9, "e={e} i={i} k={k}: dr={dr} dv={dv}");
                    // The elements themselves come back too (Ω, λ modulo 2π).
                    assert!((back[A] - z[A]).abs() < 1e-6, "a {} vs {}", back[A], z[A]);
                    assert!((back[INC] - z[INC]).abs() < 1e-12);
                    assert!(ang_diff(back[RAAN], z[RAAN]) < 1e-12);
                    assert!((back[Q1] - z[Q1]).abs() < 1e-12 && (back[Q2] - z[Q2]).abs() < 1e-12);
                    assert!(ang_diff(back[LAMBDA], z[LAMBDA]) < 1e-12);
                }
            }
        }
        println!("ECI round trip: worst position error {worst:.3e} m");
    }

    #[test]
    fn nonsingular_agrees_with_classical_elements() {
        let mu = GravityParams::default().mu;
        let el = Elements { a: 7.0e6, e: 0.05, i: 0.9, raan: 2.0, argp: 1.3, nu: 4.4 };
        let (r, v) = elements_to_state(mu, &el);
        let z = state_to_nonsingular(mu, &r, &v);
        let cl = state_to_elements(mu, &r, &v);
        assert!((z[Q1] - cl.e * cl.argp.cos()).abs() < 1e-13);
        assert!((z[Q2] - cl.e * cl.argp.sin()).abs() < 1e-13);
        assert!(ang_diff(z[LAMBDA], mean_from_true(cl.nu, cl.e) + cl.argp) < 1e-12);
        assert!(ang_diff(z[RAAN], cl.raan) < 1e-13 && (z[INC] - cl.i).abs() < 1e-13);
    }

    #[test]
    fn circular_and_equatorial_states_are_regular() {
        let g = GravityParams::default();
        // Exactly circular and exactly equatorial: q = 0, Ω = 0 by convention, λ = true longitude.
        let a: f64 = 6.892e6;
        let vc = (g.mu / a).sqrt();
        let (s, c) = 0.7_f64.sin_cos();
        let r = Vector3::new(a * c, a * s, 0.0);
        let v = Vector3::new(-vc * s, vc * c, 0.0);
        let z = state_to_nonsingular(g.mu, &r, &v);
        assert!(z[Q1].abs() < 1e-15 && z[Q2].abs() < 1e-15 && z[RAAN] == 0.0 && z[INC] == 0.0);
        assert!((z[LAMBDA] - 0.7).abs() < 1e-14);
        // The J2 map is finite at i = 0 and keeps the orbit equatorial.
        let zm = osculating_to_mean(&z, &g);
        assert!(zm.iter().all(|x| x.is_finite()));
        assert!(zm[INC].abs() < 1e-15 && zm[RAAN] == 0.0);
        let zo = mean_to_osculating(&zm, &g);
        let (r2, _) = nonsingular_to_state(g.mu, &zo);
        println!("i = 0, e = 0 state round trip through the mean elements: {:.3} m", (r2 - r).norm());
        assert!((r2 - r).norm() < 20.0, "{}", (r2 - r).norm());
    }

    /// Transcription check of (F.1)–(F.22) against the reference values of the Basilisk unit
    /// test `classicElementsToMeanElements` (AVSLab/basilisk, test_orbitalMotion.cpp), which
    /// implements Schaub & Junkins App. F: a = 1000, e = 0.2, i = 0.2, Ω = 0.15, ω = 0.5,
    /// f = 0.2, R_e = 300, J2 = 1e-3, mean → osculating. (Only the second-order difference of
    /// the half-angle recombination of F.21 separates the two.)
    #[test]
    fn matches_schaub_appendix_f_reference_values() {
        let g = GravityParams { mu: 1.0, r_e: 300.0, j2: 1e-3 };
        let (e, w, f) = (0.2_f64, 0.5_f64, 0.2_f64);
        let z = nonsingular(1000.0, 0.2, 0.15, e * w.cos(), e * w.sin(), w + mean_from_true(f, e));
        let o = mean_to_osculating(&z, &g);
        let (e_o, w_o) = (o[Q1].hypot(o[Q2]), o[Q2].atan2(o[Q1]));
        let f_o = true_from_mean(o[LAMBDA] - w_o, e_o);
        let expect = [
            (o[A], 1_000.075_464_420_159_5),
            (e_o, 0.200_177_868_529_086_3),
            (o[INC], 0.200_003_339_607_389_5),
            (o[RAAN], 0.150_072_564_993_036_9),
            (w_o, 0.500_118_573_157_293_4),
            (f_o, 0.199_823_157_262_619_6),
        ];
        for (k, (x, y)) in expect.iter().enumerate() {
            assert!((x - y).abs() < 1e-9 * y.abs().max(1.0), "element {k}: {x} vs {y}");
        }
    }

    /// Largest |round-trip error| over a set of orbits: (a [m], angles i, Ω, λ [rad], q1, q2 [-]).
    fn round_trip_errors(j2: f64, a: f64, e: f64, i: f64) -> (f64, f64, f64) {
        let g = GravityParams { j2, ..GravityParams::default() };
        let (mut ea, mut eang, mut eq) = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 0..24 {
            let z = sample_elements(a, e, i, k);
            let back = osculating_to_mean(&mean_to_osculating(&z, &g), &g);
            ea = ea.max((back[A] - z[A]).abs());
            for idx in [INC, RAAN, LAMBDA] {
                eang = eang.max(ang_diff(back[idx], z[idx]));
            }
            eq = eq.max((back[Q1] - z[Q1]).abs()).max((back[Q2] - z[Q2]).abs());
        }
        (ea, eang, eq)
    }

    #[test]
    fn osculating_mean_round_trip_is_second_order() {
        let j2 = GravityParams::default().j2;
        let a = 6.892e6;
        for &e in &[0.001, 0.1] {
            for &i in &[1.0 * DEG, 45.0 * DEG, 90.0 * DEG, 98.0 * DEG] {
                let (a1, g1, q1) = round_trip_errors(j2, a, e, i);
                let (a2, g2, q2) = round_trip_errors(0.1 * j2, a, e, i);
                println!(
                    "e={e} i={:.0}deg  J2: da={a1:.3e} m dang={g1:.3e} dq={q1:.3e} | J2/10: \
                     da={a2:.3e} dang={g2:.3e} dq={q2:.3e} | ratios {:.1} {:.1} {:.1}",
                    i / DEG,
                    a1 / a2,
                    g1 / g2,
                    q1 / q2
                );
                // Second order: J2 -> J2/10 divides the error by ~100.
                assert!(a1 / a2 > 30.0 && g1 / g2 > 30.0 && q1 / q2 > 30.0);
                // Absolute size: O(J2²) with the coefficients this map has (measured up to
                // ≈ 12 J2² a ≈ 100 m in a at e = 0.1, i = 90°; ≈ 1.2 J2² in the angles and ≈ 3 J2²
                // in q); the bounds are ~25 % above the largest measured values.
                assert!(a1 < 15.0 * j2 * j2 * a, "da = {a1} m");
                assert!(g1 < 2.0 * j2 * j2 && q1 < 4.0 * j2 * j2, "dang = {g1}, dq = {q1}");
            }
        }
    }

    #[test]
    fn short_period_only_map_is_regular_at_critical_inclination() {
        let g = GravityParams::default();
        let crit = (1.0_f64 / 5.0).sqrt().acos();
        let z = sample_elements(6.892e6, 0.1, crit, 3);
        let full = mean_to_osculating(&z, &g);
        assert!(full.iter().any(|x| !x.is_finite() || x.abs() > 1e3 * z.abs().max()));
        let sp = mean_to_osculating_with(&z, &g, Periodics::ShortOnly);
        let back = osculating_to_mean_with(&sp, &g, Periodics::ShortOnly);
        assert!((back[A] - z[A]).abs() < 10.0);
        assert!((back - z).rows(1, 5).abs().max() < 2e-6);
        // Away from it, the long-period terms are O(J2 e): small next to the short-period ones.
        let z = sample_elements(6.892e6, 0.001, 90.0 * DEG, 3);
        let d = mean_to_osculating(&z, &g) - mean_to_osculating_with(&z, &g, Periodics::ShortOnly);
        // δe₁ = (γ2′/8) e sin²i (1 − 15cos²i)/(1 − 5cos²i) cos 2ω ≈ 6.8e-8 here.
        assert!(d.rows(1, 5).abs().max() < 1e-7, "{d}");
    }

    /// J2 secular rates of paper 1, eqs. 2–4, at mean elements z̄.
    fn secular_rates(z: &Nonsingular, g: &GravityParams) -> (Nonsingular, f64) {
        let (a, i) = (z[A], z[INC]);
        let eta2 = 1.0 - z[Q1] * z[Q1] - z[Q2] * z[Q2];
        let n = (g.mu / (a * a * a)).sqrt();
        let k = g.j2 * n * (g.r_e / (a * eta2)).powi(2);
        let c = i.cos();
        let raan_dot = -1.5 * k * c;
        let w_dot = 0.75 * k * (5.0 * c * c - 1.0);
        let m_dot = n + 0.75 * k * eta2.sqrt() * (3.0 * c * c - 1.0);
        (nonsingular(0.0, 0.0, raan_dot, -z[Q2] * w_dot, z[Q1] * w_dot, m_dot + w_dot), w_dot)
    }

    fn rk4_step(g: &GravityParams, x: &Vector6<f64>, dt: f64) -> Vector6<f64> {
        let rhs = |x: &Vector6<f64>| {
            let r = x.fixed_rows::<3>(0).into_owned();
            let acc = acceleration(g, &r);
            Vector6::new(x[3], x[4], x[5], acc.x, acc.y, acc.z)
        };
        let k1 = rhs(x);
        let k2 = rhs(&(x + 0.5 * dt * k1));
        let k3 = rhs(&(x + 0.5 * dt * k2));
        let k4 = rhs(&(x + dt * k3));
        x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    }

    /// Peak-to-peak spread of the residual of a least-squares straight line through (t, y).
    fn detrended_spread(t: &[f64], y: &[f64]) -> (f64, f64) {
        let n = t.len() as f64;
        let (tm, ym) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let stt: f64 = t.iter().map(|t| (t - tm).powi(2)).sum();
        let sty: f64 = t.iter().zip(y).map(|(t, y)| (t - tm) * (y - ym)).sum();
        let slope = sty / stt;
        let res = t.iter().zip(y).map(|(t, y)| y - ym - slope * (t - tm));
        let (lo, hi) = res.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r), h.max(r)));
        (hi - lo, slope)
    }

    fn raw_spread(y: &[f64]) -> f64 {
        y.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - y.iter().cloned().fold(f64::INFINITY, f64::min)
    }

    /// One orbit of two-body + J2 from the state of mean elements (a, i, Ω = 0, q1 = 0.001,
    /// q2 = 0, λ = 0), sampled every 60 s. Returns the spreads over the orbit of the osculating
    /// and the mean elements [a, i, Ω, q1, q2, λ] (a, i raw; Ω, λ about a fitted line; q1, q2
    /// after undoing the apsidal rotation ω̇ t of eq. 3 and about a fitted line), and the fitted
    /// mean rates of Ω and λ minus those of eqs. 2–4 at the first sample's mean elements, with
    /// the J2 parts of those rates.
    fn one_orbit(a: f64, i: f64) -> ([f64; 6], [f64; 6], [f64; 2], [f64; 2]) {
        let g = GravityParams::default();
        let z0 = nonsingular(a, i, 0.0, 0.001, 0.0, 0.0);
        let (r0, v0) = state_from_mean(&z0, &g);
        let mut x = Vector6::new(r0.x, r0.y, r0.z, v0.x, v0.y, v0.z);
        let dt = 1.0;
        let n_steps = (period(g.mu, a) / dt).ceil() as usize;
        let (mut ts, mut osc, mut mean) = (Vec::new(), Vec::new(), Vec::new());
        for step in 0..=n_steps {
            if step % 60 == 0 {
                let r = x.fixed_rows::<3>(0).into_owned();
                let v = x.fixed_rows::<3>(3).into_owned();
                ts.push(step as f64 * dt);
                let zo = state_to_nonsingular(g.mu, &r, &v);
                mean.push(osculating_to_mean(&zo, &g));
                osc.push(zo);
            }
            x = rk4_step(&g, &x, dt);
        }
        let (rates, w_dot) = secular_rates(&mean[0], &g);
        let n0 = (g.mu / mean[0][A].powi(3)).sqrt();
        let analyse = |zs: &[Nonsingular]| {
            let col = |k: usize| zs.iter().map(|z| z[k]).collect::<Vec<_>>();
            let unwrap = |k: usize| {
                let mut out = Vec::with_capacity(zs.len());
                for z in zs {
                    let prev = out.last().copied().unwrap_or(z[k]);
                    out.push(prev + wrap_pi(z[k] - prev));
                }
                out
            };
            let (q1s, q2s): (Vec<f64>, Vec<f64>) = zs
                .iter()
                .zip(&ts)
                .map(|(z, t)| {
                    let (s, c) = (w_dot * t).sin_cos();
                    (z[Q1] * c + z[Q2] * s, -z[Q1] * s + z[Q2] * c)
                })
                .unzip();
            let (s_raan, raan_dot) = detrended_spread(&ts, &unwrap(RAAN));
            let (s_lam, lam_dot) = detrended_spread(&ts, &unwrap(LAMBDA));
            let spreads = [
                raw_spread(&col(A)),
                raw_spread(&col(INC)),
                s_raan,
                detrended_spread(&ts, &q1s).0,
                detrended_spread(&ts, &q2s).0,
                s_lam,
            ];
            (spreads, [raan_dot - rates[RAAN], lam_dot - rates[LAMBDA]])
        };
        let (s_osc, _) = analyse(&osc);
        let (s_mean, rate_err) = analyse(&mean);
        (s_osc, s_mean, rate_err, [rates[RAAN], rates[LAMBDA] - n0])
    }

    #[test]
    fn mean_elements_follow_secular_drift_over_one_orbit() {
        for &a in &[6.892e6, 6.945_033e6] {
            for &i in &[1.0 * DEG, 90.0 * DEG] {
                let (osc, mean, rate_err, j2_rates) = one_orbit(a, i);
                println!(
                    "a={:.3} km i={:.0}deg spread osc -> mean: a {:.3e} -> {:.3e} m, i {:.2e} -> {:.2e}, \
                     Ω {:.2e} -> {:.2e}, q1 {:.2e} -> {:.2e}, q2 {:.2e} -> {:.2e}, λ {:.2e} -> {:.2e}; \
                     rate error Ω {:.2e} (J2 rate {:.2e}), λ {:.2e} (J2 part {:.2e}) rad/s",
                    a / 1e3,
                    i / DEG,
                    osc[0],
                    mean[0],
                    osc[1],
                    mean[1],
                    osc[2],
                    mean[2],
                    osc[3],
                    mean[3],
                    osc[4],
                    mean[4],
                    osc[5],
                    mean[5],
                    rate_err[0],
                    j2_rates[0],
                    rate_err[1],
                    j2_rates[1]
                );
                // Semimajor axis: osculating a swings by ~40 m (i = 1°, e = 0.001) or ~19 km
                // (i = 90°); the mean a by ~0.06 m or ~30 m (second-order residue), i.e. a
                // ratio ≈ 1.6e-3.
                assert!(mean[0] < 3e-3 * osc[0], "a spread {} vs {}", mean[0], osc[0]);
                let a_bound = if i < 10.0 * DEG { 0.1 } else { 40.0 };
                assert!(mean[0] < a_bound, "mean a spread {} m", mean[0]);
                // The other elements: periodic residue of the mean elements below 1/100 of the
                // osculating one (measured ratios 6e-4 to 2e-3); i and Ω are exactly constant
                // for the polar orbit.
                for k in 1..6 {
                    assert!(mean[k] <= 1e-2 * osc[k] + 1e-14, "element {k}: {} vs {}", mean[k], osc[k]);
                }
                // Secular rates agree with eqs. 2–4 to O(J2²): within 1 % of their J2 parts
                // (measured 0.3 % for Ω and λ at i = 1°, 0.05 % for λ at i = 90°).
                assert!(rate_err[0].abs() <= 0.01 * j2_rates[0].abs() + 1e-15, "{rate_err:?}");
                assert!(rate_err[1].abs() <= 0.01 * j2_rates[1].abs(), "{rate_err:?}");
            }
        }
    }
}
