//! Classical orbital elements, Kepler's equation and the conversions to and from an ECI state.

use super::{OutOfDomain, Quantity};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::TAU;

/// Classical orbital elements of an ellipse (0 <= e < 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elements {
    /// Semimajor axis a [m].
    pub a: f64,
    /// Eccentricity e [-].
    pub e: f64,
    /// Inclination i [rad].
    pub i: f64,
    /// Right ascension of the ascending node Ω [rad].
    pub raan: f64,
    /// Argument of periapsis ω [rad].
    pub argp: f64,
    /// True anomaly θ [rad].
    pub nu: f64,
}

/// Eccentricity and inclination below which ω and Ω are undefined and set by convention
/// (Ω = 0 for equatorial orbits, ω = 0 for circular ones; the angle then moves into ω or ν).
pub const SINGULAR_TOL: f64 = 1e-11;

/// The largest eccentricity of a bound orbit, the double just below 1 (FMI ranges are inclusive,
/// so this is the declared maximum of the `chief_e` variables).
pub const MAX_ECCENTRICITY: f64 = f64::from_bits(0x3FEF_FFFF_FFFF_FFFF);

/// Wraps an angle into [0, 2π).
pub fn wrap_two_pi(x: f64) -> f64 {
    let y = x.rem_euclid(TAU);
    if y >= TAU { 0.0 } else { y }
}

/// Mean motion n = sqrt(μ/a³) [rad/s].
pub fn mean_motion(mu: f64, a: f64) -> f64 {
    (mu / (a * a * a)).sqrt()
}

/// Orbital period T = 2π/n [s].
pub fn period(mu: f64, a: f64) -> f64 {
    TAU / mean_motion(mu, a)
}

/// Solves Kepler's equation M = E − e sin E for the eccentric anomaly E, for 0 <= e < 1.
///
/// Newton's method from the starter E0 = M + e sin M / (1 − e cos M) (exact to O(e³)),
/// safeguarded by bisection on [M − e, M + e] (where the root always lies), so it converges for
/// every e < 1; it stops when the Newton correction is at rounding level. NaN when M is not
/// finite or e is outside [0, 1) (no bound orbit): callers check the result.
pub fn eccentric_anomaly(mean_anomaly: f64, e: f64) -> f64 {
    eccentric_anomaly_near(mean_anomaly, e, None).0
}

/// [`eccentric_anomaly`] with Newton started from E0 = M + `offset` when one is given: E − M of a
/// nearby mean anomaly (it changes by at most e ΔM), e.g. extrapolated from a table's previous
/// nodes, saves the starter's sin/cos and an iteration. The same bracket and stopping rule, so
/// the same root to its rounding, ε (1 + |E|) / (1 − e cos E). Returns E and E − M (M reduced
/// to [0, 2π)), the offset for the next call.
pub fn eccentric_anomaly_near(mean_anomaly: f64, e: f64, offset: Option<f64>) -> (f64, f64) {
    if !(mean_anomaly.is_finite() && (0.0..1.0).contains(&e)) {
        return (f64::NAN, f64::NAN);
    }
    let m = mean_anomaly.rem_euclid(TAU);
    let ecc = solve_reduced(m, e, offset);
    (ecc, ecc - m)
}

/// Kepler's equation for M = m in [0, 2π): Newton from m + offset or from the series starter,
/// safeguarded by bisection on [m − e, m + e].
fn solve_reduced(m: f64, e: f64, offset: Option<f64>) -> f64 {
    if e == 0.0 {
        return m;
    }
    let (lo0, hi0) = (m - e, m + e);
    let (mut lo, mut hi) = (lo0, hi0);
    let start = match offset.filter(|d| d.is_finite()) {
        Some(d) => m + d,
        None => {
            let (sm, cm) = m.sin_cos();
            m + e * sm / (1.0 - e * cm)
        }
    };
    let mut ecc = start.clamp(lo0, hi0);
    for _ in 0..60 {
        let (s, c) = ecc.sin_cos();
        let f = ecc - e * s - m;
        if f == 0.0 {
            return ecc;
        }
        if f > 0.0 {
            hi = ecc;
        } else {
            lo = ecc;
        }
        let step = f / (1.0 - e * c);
        let mut next = ecc - step;
        if !(lo..=hi).contains(&next) {
            next = 0.5 * (lo + hi);
        }
        if (next - ecc).abs() <= 4.0 * f64::EPSILON * (1.0 + next.abs()) {
            return next;
        }
        ecc = next;
    }
    ecc
}

/// True anomaly θ from the eccentric anomaly E.
pub fn true_from_eccentric(ecc: f64, e: f64) -> f64 {
    let (s, c) = (ecc * 0.5).sin_cos();
    2.0 * ((1.0 + e).sqrt() * s).atan2((1.0 - e).sqrt() * c)
}

/// Eccentric anomaly E from the true anomaly θ.
pub fn eccentric_from_true(nu: f64, e: f64) -> f64 {
    let (s, c) = (nu * 0.5).sin_cos();
    2.0 * ((1.0 - e).sqrt() * s).atan2((1.0 + e).sqrt() * c)
}

/// True anomaly at mean anomaly M (Kepler's equation solved, then E -> θ).
pub fn true_from_mean(mean_anomaly: f64, e: f64) -> f64 {
    true_from_eccentric(eccentric_anomaly(mean_anomaly, e), e)
}

/// Mean anomaly M = E − e sin E from the true anomaly.
pub fn mean_from_true(nu: f64, e: f64) -> f64 {
    let ecc = eccentric_from_true(nu, e);
    ecc - e * ecc.sin()
}

/// Rotation from the perifocal frame F_P to ECI: C_GP = R3(−Ω) R1(−i) R3(−ω).
pub fn perifocal_to_eci(raan: f64, i: f64, argp: f64) -> Matrix3<f64> {
    let (so, co) = raan.sin_cos();
    let (si, ci) = i.sin_cos();
    let (sw, cw) = argp.sin_cos();
    Matrix3::new(
        co * cw - so * sw * ci,
        -co * sw - so * cw * ci,
        so * si,
        so * cw + co * sw * ci,
        -so * sw + co * cw * ci,
        -co * si,
        sw * si,
        cw * si,
        ci,
    )
}

/// ECI position and velocity from classical elements (perifocal state rotated by C_GP).
pub fn elements_to_state(mu: f64, el: &Elements) -> (Vector3<f64>, Vector3<f64>) {
    let p = el.a * (1.0 - el.e * el.e);
    let (s, c) = el.nu.sin_cos();
    let r = p / (1.0 + el.e * c);
    let vk = (mu / p).sqrt();
    let r_p = Vector3::new(r * c, r * s, 0.0);
    let v_p = Vector3::new(-vk * s, vk * (el.e + c), 0.0);
    let rot = perifocal_to_eci(el.raan, el.i, el.argp);
    (rot * r_p, rot * v_p)
}

/// Osculating classical elements from an ECI state (bound orbits).
///
/// Conventions at the singular points: for i < [`SINGULAR_TOL`] Ω = 0 and ω is measured from the
/// ECI 1-axis; for e < [`SINGULAR_TOL`] ω = 0 and θ is the argument of latitude (or true longitude).
pub fn state_to_elements(mu: f64, r: &Vector3<f64>, v: &Vector3<f64>) -> Elements {
    let h = r.cross(v);
    let rn = r.norm();
    let hn = h.norm();
    let energy = 0.5 * v.norm_squared() - mu / rn;
    let a = -mu / (2.0 * energy);
    let e_vec = v.cross(&h) / mu - r / rn;
    let e = e_vec.norm();
    let i = (h.z / hn).clamp(-1.0, 1.0).acos();
    let node = Vector3::new(-h.y, h.x, 0.0);
    let nn = node.norm();
    let equatorial = nn <= SINGULAR_TOL * hn;
    let raan = if equatorial { 0.0 } else { wrap_two_pi(node.y.atan2(node.x)) };
    // In-plane basis: x toward the node (or the ECI 1-axis), y = h × x.
    let hhat = h / hn;
    let x_ref = if equatorial { Vector3::x() } else { node / nn };
    let y_ref = hhat.cross(&x_ref);
    let angle = |u: &Vector3<f64>| wrap_two_pi(u.dot(&y_ref).atan2(u.dot(&x_ref)));
    let (argp, nu) = if e <= SINGULAR_TOL {
        (0.0, angle(r))
    } else {
        let argp = angle(&e_vec);
        let nu = wrap_two_pi(angle(r) - argp);
        (argp, nu)
    };
    Elements { a, e, i, raan, argp, nu }
}

/// Classical elements of an orbit at t = 0, with the mean anomaly M0 in place of θ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialElements {
    /// Semimajor axis [m].
    pub a: f64,
    /// Eccentricity [-].
    pub e: f64,
    /// Inclination [rad].
    pub i: f64,
    /// Right ascension of the ascending node [rad].
    pub raan: f64,
    /// Argument of perigee [rad].
    pub argp: f64,
    /// Mean anomaly at the start time [rad] (0: start at perigee, t0 = time of perigee passage).
    pub m0: f64,
}

impl InitialElements {
    /// Classical elements at the start (Kepler's equation solved for the true anomaly).
    pub fn elements(&self) -> Elements {
        Elements {
            a: self.a,
            e: self.e,
            i: self.i,
            raan: self.raan,
            argp: self.argp,
            nu: true_from_mean(self.m0, self.e),
        }
    }

    /// The nonsingular set [a, i, Ω, q1, q2, λ] of these elements (paper 1, Sec. II).
    pub fn nonsingular(&self) -> crate::astro::mean_elements::Nonsingular {
        let (q1, q2) = (self.e * self.argp.cos(), self.e * self.argp.sin());
        crate::astro::mean_elements::nonsingular(self.a, self.i, self.raan, q1, q2, self.m0 + self.argp)
    }

    /// Checks the elements describe an ellipse whose perigee clears a sphere of radius `r_e`.
    pub fn validate(&self, r_e: f64) -> Result<(), OutOfDomain> {
        for (q, v) in [
            (Quantity::SemimajorAxis, self.a),
            (Quantity::Inclination, self.i),
            (Quantity::Raan, self.raan),
            (Quantity::ArgPerigee, self.argp),
            (Quantity::MeanAnomaly, self.m0),
        ] {
            OutOfDomain::check(v.is_finite(), q, v, "must be finite")?;
        }
        OutOfDomain::check(
            (0.0..1.0).contains(&self.e),
            Quantity::Eccentricity,
            self.e,
            "is not an ellipse: 0 <= e < 1 is required",
        )?;
        OutOfDomain::check(self.a > 0.0, Quantity::SemimajorAxis, self.a, "must be positive")?;
        let rp = self.a * (1.0 - self.e);
        OutOfDomain::check(
            rp > r_e,
            Quantity::PerigeeRadius,
            rp,
            &format!(
                "m is below the Earth's equatorial radius R_e = {r_e} m (a = {} m, e = {})",
                self.a, self.e
            ),
        )?;
        OutOfDomain::check(
            (0.0..=std::f64::consts::PI).contains(&self.i),
            Quantity::Inclination,
            self.i,
            "must lie in [0, pi] rad",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::astro::constants::MU_EARTH;

    /// Started from the offset of a neighbouring mean anomaly (as a table steps), from a poor
    /// offset, a NaN one or none, Kepler's equation gives the series starter's root to its
    /// rounding times the conditioning 1 / (1 − e cos E), for e from 0 to 0.9 over several turns,
    /// and E − M for the next call.
    #[test]
    fn warm_start_gives_the_same_root() {
        for e in [0.0, 1e-3, 0.1, 0.3, 0.6, 0.9] {
            let mut offset = None;
            for k in 0..20_000 {
                let m = -7.0 + k as f64 * 1.3e-3;
                let cold = eccentric_anomaly(m, e);
                for guess in [offset, Some(0.5), Some(-3.0), Some(f64::NAN), None] {
                    let (warm, d) = eccentric_anomaly_near(m, e, guess);
                    // Kepler's equation fixes E to rounding times 1 / (1 − e cos E), its
                    // conditioning; both stop where the Newton step is below 4 ε (1 + |E|).
                    let bound = 8.0 * f64::EPSILON * (1.0 + cold.abs()) / (1.0 - e * cold.cos());
                    assert!(
                        (warm - cold).abs() <= bound,
                        "e {e}, M {m}: {:e} > {bound:e}",
                        (warm - cold).abs()
                    );
                    assert_eq!(d, warm - m.rem_euclid(TAU));
                }
                offset = Some(eccentric_anomaly_near(m, e, offset).1);
            }
        }
        assert!(eccentric_anomaly_near(f64::NAN, 0.1, Some(0.0)).0.is_nan());
        assert!(eccentric_anomaly_near(1.0, 1.0, Some(0.0)).0.is_nan());
    }

    #[test]
    fn kepler_equation_residual_is_tiny_for_all_eccentricities() {
        for &e in &[0.0, 1e-6, 0.1, 0.5, 0.9, 0.99, 0.999_999] {
            for k in 0..200 {
                let m = -7.0 + k as f64 * 0.07;
                let ecc = eccentric_anomaly(m, e);
                let resid = ecc - e * ecc.sin() - m.rem_euclid(TAU);
                assert!(resid.abs() < 1e-13, "e={e} M={m} residual {resid}");
            }
        }
    }

    #[test]
    fn elements_state_round_trip() {
        let el = Elements { a: 7.092e6, e: 0.1, i: 0.7, raan: 0.4, argp: 2.1, nu: 4.0 };
        let (r, v) = elements_to_state(MU_EARTH, &el);
        let back = state_to_elements(MU_EARTH, &r, &v);
        assert!((back.a - el.a).abs() < 1e-6);
        for (x, y) in
            [(back.e, el.e), (back.i, el.i), (back.raan, el.raan), (back.argp, el.argp), (back.nu, el.nu)]
        {
            assert!((x - y).abs() < 1e-10, "{x} vs {y}");
        }
    }

    #[test]
    fn equatorial_orbit_keeps_longitude_of_periapsis() {
        let el = Elements {
            a: 7.092e6,
            e: 0.1,
            i: 0.0,
            raan: 0.25 * std::f64::consts::PI,
            argp: 0.25 * std::f64::consts::PI,
            nu: 1.0,
        };
        let (r, v) = elements_to_state(MU_EARTH, &el);
        let back = state_to_elements(MU_EARTH, &r, &v);
        assert_eq!(back.raan, 0.0);
        assert!((back.argp - 0.5 * std::f64::consts::PI).abs() < 1e-12);
        assert!((back.nu - 1.0).abs() < 1e-10);
    }

    #[test]
    fn true_mean_anomaly_inverse() {
        for &e in &[0.0, 0.05, 0.1, 0.7] {
            for k in 0..50 {
                let nu = k as f64 * 0.12;
                let back = true_from_mean(mean_from_true(nu, e), e);
                assert!((wrap_two_pi(back) - wrap_two_pi(nu)).abs() < 1e-12);
            }
        }
    }
}
