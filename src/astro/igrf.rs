//! IGRF-14, the International Geomagnetic Reference Field of IAGA Working Group V-MOD, 14th
//! generation: the main field of degree and order 13, 1900.0–2030.0.
//!
//! # Data
//! The Working Group's coefficient table `data/igrf14coeffs.txt` (unchanged; source and checksum
//! in `data/README.md`) is compiled in with `include_str!` and parsed once, on first use, into a
//! [`OnceLock`]. Gauss coefficients are in nT and Schmidt semi-normalised.
//!
//! # Time
//! Between the 5-year models (1900.0, 1905.0, …, 2025.0) each coefficient is interpolated
//! linearly in the decimal year; from 2025.0 to 2030.0 it is extrapolated with the predictive
//! secular variation (nT/yr), as the Working Group's own synthesis programs do. Dates outside
//! 1900.0–2030.0 are refused ([`IgrfError::DateOutOfRange`]). The models before 2000.0 stop at
//! degree 10 (the table carries zeros above), so from 1995.0 to 2000.0 the terms of degree 11–13
//! ramp up from zero, as in the Working Group's programs.
//!
//! # Field
//! V(r, θ, φ) = a Σ_{n=1}^{N} (a/r)^{n+1} Σ_{m=0}^{n} (g_n^m cos mφ + h_n^m sin mφ) P_n^m(cos θ),
//! B = −∇V, with a = 6371.2 km, r the geocentric radius, θ the geocentric colatitude, φ the east
//! longitude, all in the Earth-fixed frame (ECEF), and N ≤ 13 the truncation degree, an argument.
//!
//! # Legendre functions: finite at the poles
//! B_φ = −(1/(r sin θ)) ∂V/∂φ and the usual derivative identity
//! sin θ dP_n^m/dθ = n cos θ P_n^m − √(n²−m²) P_{n−1}^m both divide by sin θ, which is 0 at the
//! poles. We never divide: for m ≥ 1 we carry R_n^m = P_n^m / sin θ instead of P_n^m. Every
//! Schmidt P_n^m with m ≥ 1 holds the factor sin^m θ, so R_n^m is a polynomial in (cos θ, sin θ)
//! and finite everywhere, and because the three-term recursion in n at fixed m has coefficients
//! that depend on cos θ only, R_n^m obeys the same recursion as P_n^m, seeded with
//! R_m^m = P_m^m / sin θ ∝ sin^{m−1} θ:
//!
//! * R_1^1 = 1, R_m^m = √((2m−1)/(2m)) sin θ R_{m−1}^{m−1} (m ≥ 2),
//! * R_n^m = [(2n−1) cos θ R_{n−1}^m − √((n−1)²−m²) R_{n−2}^m] / √(n²−m²) (n > m),
//!
//! and then P_n^m = sin θ R_n^m, dP_n^m/dθ = n cos θ R_n^m − √(n²−m²) R_{n−1}^m, and the B_φ
//! term m P_n^m / sin θ = m R_n^m. For m = 0 the zonal P_n^0 use the same recursion
//! (Legendre polynomials) and dP_n^0/dθ = −√(n(n+1)/2) P_n^1 = −√(n(n+1)/2) sin θ R_n^1. At degree
//! 13 these forward recursions lose nothing measurable in f64 (the instability that calls for
//! Holmes–Featherstone scaling sets in at degrees in the thousands); the only singularity of the
//! textbook formulation is the 1/sin θ, and it is gone.
//!
//! The Earth-fixed Cartesian field is B_r e_r + B_θ e_θ + B_φ e_φ, with the unit vectors built
//! from the position (longitude 0 on the polar axis, where the horizontal part is the limit and
//! does not depend on the longitude chosen).

use super::magnetic_field::{DipoleParams, R_IGRF};
use nalgebra::Vector3;
use std::fmt;
use std::sync::OnceLock;

/// Highest degree (and order) of IGRF-14.
pub const MAX_DEGREE: usize = 13;
/// First date of validity (decimal year).
pub const FIRST_YEAR: f64 = 1900.0;
/// Last date of validity (decimal year): the last model, 2025.0, plus the 5 years of its
/// predictive secular variation.
pub const LAST_YEAR: f64 = 2030.0;
/// Reference radius a of the expansion [m] (6371.2 km, the same as the dipole's R_B).
pub const REF_RADIUS: f64 = R_IGRF;

/// Number of (n, m) pairs with 0 ≤ m ≤ n ≤ 13, stored in triangular order (n = 0 unused).
const N_NM: usize = (MAX_DEGREE + 1) * (MAX_DEGREE + 2) / 2;
/// Width of a row of R_n^m (m = 1..=13 at index m − 1) in the synthesis, padded with zeros so
/// that the orders go in aligned pairs.
const W: usize = MAX_DEGREE + 3;
/// Span of the secular variation after the last model [yr].
const SV_SPAN: f64 = 5.0;
/// nT to T.
const NANO: f64 = 1e-9;
/// The orders m as floats (index m).
const M_F64: [f64; W] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 0.0, 0.0];

/// The Working Group V-MOD table, compiled in.
const TABLE: &str = include_str!("../../data/igrf14coeffs.txt");

/// Triangular index of (n, m).
#[inline]
const fn nm(n: usize, m: usize) -> usize {
    n * (n + 1) / 2 + m
}

/// Why a field or coefficient evaluation was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IgrfError {
    /// The date (decimal year) is outside 1900.0–2030.0, or not a number.
    DateOutOfRange {
        /// The decimal year asked for.
        year: f64,
    },
    /// The truncation degree is not in 1..=13.
    BadDegree {
        /// The degree asked for.
        degree: usize,
    },
    /// The geocentric radius is not positive and finite.
    BadRadius {
        /// The radius asked for [m].
        r: f64,
    },
}

impl fmt::Display for IgrfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::DateOutOfRange { year } => write!(
                f,
                "date {year} (decimal year) is outside the IGRF-14 validity {FIRST_YEAR:.1}–{LAST_YEAR:.1}"
            ),
            Self::BadDegree { degree } => {
                write!(f, "IGRF truncation degree {degree} is not in 1..={MAX_DEGREE}")
            }
            Self::BadRadius { r } => {
                write!(f, "geocentric radius {r:?} m is not positive and finite")
            }
        }
    }
}

impl std::error::Error for IgrfError {}

/// The parsed table and the constant factors of the Legendre recursions.
struct Model {
    /// Model epochs (decimal years), increasing.
    epochs: Vec<f64>,
    /// g and h [nT] of each epoch, triangular (h_n^0 = 0).
    g: Vec<[f64; N_NM]>,
    h: Vec<[f64; N_NM]>,
    /// Secular variation after the last epoch [nT/yr].
    sv_g: [f64; N_NM],
    sv_h: [f64; N_NM],
    /// Recursion factors by (n, m), n > m: (2n−1)/√(n²−m²) and √((n−1)²−m²)/√(n²−m²).
    rec_a: [f64; N_NM],
    rec_b: [f64; N_NM],
    /// √(n²−m²), the factor of R_{n−1}^m in dP_n^m/dθ.
    /// (Read by the reference synthesis of the tests; the synthesis uses `pad_d`.)
    #[cfg_attr(not(test), allow(dead_code))]
    deriv: [f64; N_NM],
    /// Sectoral factors √((2m−1)/(2m)), m ≥ 2 (index m).
    sectoral: [f64; MAX_DEGREE + 1],
    /// √(n(n+1)/2), the factor of P_n^1 in dP_n^0/dθ (index n).
    zonal_deriv: [f64; MAX_DEGREE + 1],
    /// rec_a, rec_b and deriv of the orders m ≥ 1 in rows of fixed width, [n][m − 1], zero where
    /// m ≥ n (rec_a, rec_b) or m > n (deriv): the layout of the synthesis' rows of R_n^m.
    pad_a: [[f64; W]; MAX_DEGREE + 1],
    pad_b: [[f64; W]; MAX_DEGREE + 1],
    pad_d: [[f64; W]; MAX_DEGREE + 1],
}

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| parse(TABLE).expect("the compiled-in IGRF-14 table is well formed"))
}

/// Parses a table in the Working Group's `igrfNNcoeffs.txt` layout: `#` comment lines, a
/// `c/s deg ord …` line, a `g/h n m <epochs…> <SV label>` line, then one `g|h n m <values…> <SV>`
/// line per coefficient. Every (n, m) of degree 1..=13 must be present once.
fn parse(text: &str) -> Result<Model, String> {
    let mut epochs: Option<Vec<f64>> = None;
    let mut g: Vec<[f64; N_NM]> = Vec::new();
    let mut h: Vec<[f64; N_NM]> = Vec::new();
    let mut sv_g = [0.0; N_NM];
    let mut sv_h = [0.0; N_NM];
    let mut seen_g = [false; N_NM];
    let mut seen_h = [false; N_NM];
    for (i, line) in text.lines().enumerate() {
        let lno = i + 1;
        let mut tok = line.split_whitespace();
        let Some(first) = tok.next() else { continue };
        if first.starts_with('#') || first == "c/s" {
            continue;
        }
        if first == "g/h" {
            let rest: Vec<&str> = tok.skip(2).collect();
            let (label, years) = rest.split_last().ok_or(format!("line {lno}: no epochs"))?;
            if label.parse::<f64>().is_ok() {
                return Err(format!("line {lno}: the last column should be the SV label, got {label}"));
            }
            let years: Vec<f64> = years
                .iter()
                .map(|s| s.parse::<f64>().map_err(|e| format!("line {lno}: epoch {s}: {e}")))
                .collect::<Result<_, _>>()?;
            if years.len() < 2 || years.windows(2).any(|w| w[1] <= w[0]) {
                return Err(format!("line {lno}: epochs are not increasing"));
            }
            g = vec![[0.0; N_NM]; years.len()];
            h = vec![[0.0; N_NM]; years.len()];
            epochs = Some(years);
            continue;
        }
        let is_g = match first {
            "g" => true,
            "h" => false,
            _ => return Err(format!("line {lno}: unexpected {first:?}")),
        };
        let ne = epochs.as_ref().ok_or(format!("line {lno}: coefficients before the epoch line"))?.len();
        let vals: Vec<&str> = tok.collect();
        if vals.len() != ne + 3 {
            return Err(format!("line {lno}: {} columns, expected {}", vals.len() + 1, ne + 4));
        }
        let n: usize = vals[0].parse().map_err(|e| format!("line {lno}: degree: {e}"))?;
        let m: usize = vals[1].parse().map_err(|e| format!("line {lno}: order: {e}"))?;
        if !(1..=MAX_DEGREE).contains(&n) || m > n || (!is_g && m == 0) {
            return Err(format!("line {lno}: no coefficient {first} n={n} m={m} in IGRF"));
        }
        let k = nm(n, m);
        let seen = if is_g { &mut seen_g[k] } else { &mut seen_h[k] };
        if std::mem::replace(seen, true) {
            return Err(format!("line {lno}: {first} n={n} m={m} given twice"));
        }
        let nums: Vec<f64> = vals[2..]
            .iter()
            .map(|s| s.parse::<f64>().map_err(|e| format!("line {lno}: {s}: {e}")))
            .collect::<Result<_, _>>()?;
        let (sv, main) = nums.split_last().expect("ne + 1 ≥ 3 numbers");
        let (tab, svt) = if is_g { (&mut g, &mut sv_g) } else { (&mut h, &mut sv_h) };
        for (row, &v) in tab.iter_mut().zip(main) {
            row[k] = v;
        }
        svt[k] = *sv;
    }
    let epochs = epochs.ok_or("no epoch line")?;
    for n in 1..=MAX_DEGREE {
        for m in 0..=n {
            if !seen_g[nm(n, m)] || (m > 0 && !seen_h[nm(n, m)]) {
                return Err(format!("coefficient n={n} m={m} missing"));
            }
        }
    }
    let last = *epochs.last().expect("at least two epochs");
    if epochs[0] != FIRST_YEAR || last + SV_SPAN != LAST_YEAR {
        return Err(format!("epochs {}–{last} do not match {FIRST_YEAR}–{LAST_YEAR} − {SV_SPAN}", epochs[0]));
    }

    let mut rec_a = [0.0; N_NM];
    let mut rec_b = [0.0; N_NM];
    let mut deriv = [0.0; N_NM];
    let mut sectoral = [0.0; MAX_DEGREE + 1];
    let mut zonal_deriv = [0.0; MAX_DEGREE + 1];
    for n in 1..=MAX_DEGREE {
        let nf = n as f64;
        zonal_deriv[n] = (nf * (nf + 1.0) / 2.0).sqrt();
        if n >= 2 {
            sectoral[n] = ((2.0 * nf - 1.0) / (2.0 * nf)).sqrt();
        }
        for m in 0..=n {
            let mf = m as f64;
            let d = (nf * nf - mf * mf).sqrt();
            deriv[nm(n, m)] = d;
            if m < n {
                rec_a[nm(n, m)] = (2.0 * nf - 1.0) / d;
                rec_b[nm(n, m)] = ((nf - 1.0) * (nf - 1.0) - mf * mf).max(0.0).sqrt() / d;
            }
        }
    }
    let mut pad_a = [[0.0; W]; MAX_DEGREE + 1];
    let mut pad_b = [[0.0; W]; MAX_DEGREE + 1];
    let mut pad_d = [[0.0; W]; MAX_DEGREE + 1];
    for n in 1..=MAX_DEGREE {
        for m in 1..=n {
            if m < n {
                pad_a[n][m - 1] = rec_a[nm(n, m)];
                pad_b[n][m - 1] = rec_b[nm(n, m)];
            }
            pad_d[n][m - 1] = deriv[nm(n, m)];
        }
    }
    Ok(Model { epochs, g, h, sv_g, sv_h, rec_a, rec_b, deriv, sectoral, zonal_deriv, pad_a, pad_b, pad_d })
}

/// Field components in the local spherical frame at (r, θ, φ) [T]: B_r outward, B_θ towards
/// increasing colatitude (south), B_φ east.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalField {
    /// Radial component (up) [T].
    pub b_r: f64,
    /// Colatitude component (south) [T].
    pub b_theta: f64,
    /// Longitude component (east) [T].
    pub b_phi: f64,
}

/// The Gauss coefficients of IGRF-14 at one date [nT], all 13 degrees (`Copy`: 1.7 kB, so the
/// plant's force model that holds them stays `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    year: f64,
    /// g and h in triangular order, and one 0 after g_13^13, h_13^13 (read as the partner of
    /// the last order in the synthesis' pairs of orders).
    g: [f64; N_NM + 1],
    h: [f64; N_NM + 1],
}

impl Coefficients {
    /// The coefficients at a decimal year in 1900.0–2030.0: linear between the 5-year models,
    /// extrapolated with the secular variation after 2025.0.
    pub fn at(year: f64) -> Result<Self, IgrfError> {
        if !(FIRST_YEAR..=LAST_YEAR).contains(&year) {
            return Err(IgrfError::DateOutOfRange { year });
        }
        let md = model();
        let last = md.epochs.len() - 1;
        let (mut g, mut h) = ([0.0; N_NM + 1], [0.0; N_NM + 1]);
        if year >= md.epochs[last] {
            let dt = year - md.epochs[last];
            for k in 0..N_NM {
                g[k] = md.g[last][k] + dt * md.sv_g[k];
                h[k] = md.h[last][k] + dt * md.sv_h[k];
            }
        } else {
            let i = md.epochs.partition_point(|&e| e <= year) - 1;
            let t = (year - md.epochs[i]) / (md.epochs[i + 1] - md.epochs[i]);
            for k in 0..N_NM {
                g[k] = (1.0 - t) * md.g[i][k] + t * md.g[i + 1][k];
                h[k] = (1.0 - t) * md.h[i][k] + t * md.h[i + 1][k];
            }
        }
        Ok(Self { year, g, h })
    }

    /// The decimal year of these coefficients.
    pub fn year(&self) -> f64 {
        self.year
    }

    /// g_n^m [nT]. Panics unless 1 ≤ n ≤ 13 and m ≤ n.
    pub fn g(&self, n: usize, m: usize) -> f64 {
        assert!((1..=MAX_DEGREE).contains(&n) && m <= n, "no IGRF coefficient g({n},{m})");
        self.g[nm(n, m)]
    }

    /// h_n^m [nT] (0 for m = 0). Panics unless 1 ≤ n ≤ 13 and m ≤ n.
    pub fn h(&self, n: usize, m: usize) -> f64 {
        assert!((1..=MAX_DEGREE).contains(&n) && m <= n, "no IGRF coefficient h({n},{m})");
        self.h[nm(n, m)]
    }

    /// The dipole coefficients (g_1^0, g_1^1, h_1^1) [nT].
    pub fn dipole(&self) -> (f64, f64, f64) {
        (self.g[nm(1, 0)], self.g[nm(1, 1)], self.h[nm(1, 1)])
    }

    /// The centred dipole of these coefficients in the conventions of [`DipoleParams`]:
    /// B0 = √(g10² + g11² + h11²) [T], R_B = a, the axis m̂ = (g11, h11, g10)/B0 (pointing into
    /// the southern hemisphere) as coelevation atan2(√(g11²+h11²), g10) and east longitude
    /// atan2(h11, g11). The Greenwich angle at t = 0 and ω_E are left at their defaults (0 and
    /// the project's ω_E) for the caller to set, e.g. from the Earth rotation angle of the start
    /// epoch. With truncation degree 1 [`Self::field_ecef`] equals this dipole's field in the
    /// Earth-fixed frame to round-off.
    pub fn dipole_params(&self) -> DipoleParams {
        let (g10, g11, h11) = self.dipole();
        let b0 = (g10 * g10 + g11 * g11 + h11 * h11).sqrt();
        DipoleParams {
            b0: b0 * NANO,
            r_ref: REF_RADIUS,
            coelevation: g11.hypot(h11).atan2(g10),
            east_longitude: h11.atan2(g11),
            ..Default::default()
        }
    }

    /// Field [T] in local spherical components at geocentric radius r [m], colatitude θ ∈ [0, π]
    /// and east longitude φ [rad], truncated at `degree` (1..=13).
    pub fn field_spherical(
        &self,
        degree: usize,
        r: f64,
        colatitude: f64,
        longitude: f64,
    ) -> Result<SphericalField, IgrfError> {
        check(degree, r)?;
        let (st, ct) = colatitude.sin_cos();
        let (sp, cp) = longitude.sin_cos();
        let (b_r, b_theta, b_phi, _) = self.synth(degree, r, ct, st, cp, sp);
        Ok(SphericalField { b_r, b_theta, b_phi })
    }

    /// Field [T] in Earth-fixed Cartesian components at the Earth-fixed position `pos` [m],
    /// truncated at `degree` (1..=13).
    pub fn field_ecef(&self, degree: usize, pos: &Vector3<f64>) -> Result<Vector3<f64>, IgrfError> {
        let (r, ct, st, cp, sp) = spherical(pos);
        check(degree, r)?;
        let (b_r, b_t, b_p, _) = self.synth(degree, r, ct, st, cp, sp);
        // e_r, e_θ, e_φ in ECEF.
        Ok(Vector3::new(
            b_r * st * cp + b_t * ct * cp - b_p * sp,
            b_r * st * sp + b_t * ct * sp + b_p * cp,
            b_r * ct - b_t * st,
        ))
    }

    /// Field [T] in inertial components at the inertial position `pos` [m] when the Earth-fixed
    /// frame is turned by `rotation_angle` [rad] about the common 3-axis (the Earth rotation or
    /// Greenwich angle), truncated at `degree`.
    pub fn field_eci(
        &self,
        degree: usize,
        rotation_angle: f64,
        pos: &Vector3<f64>,
    ) -> Result<Vector3<f64>, IgrfError> {
        let (s, c) = rotation_angle.sin_cos();
        let ef = Vector3::new(c * pos.x + s * pos.y, -s * pos.x + c * pos.y, pos.z);
        let b = self.field_ecef(degree, &ef)?;
        Ok(Vector3::new(c * b.x - s * b.y, s * b.x + c * b.y, b.z))
    }

    /// Scalar potential V [T·m] (B = −∇V) at the Earth-fixed position `pos` [m].
    pub fn potential(&self, degree: usize, pos: &Vector3<f64>) -> Result<f64, IgrfError> {
        let (r, ct, st, cp, sp) = spherical(pos);
        check(degree, r)?;
        Ok(self.synth(degree, r, ct, st, cp, sp).3)
    }

    /// The spherical-harmonic synthesis: (B_r, B_θ, B_φ) [T] and V [T·m]. One pass over the
    /// degrees n ([`Coefficients::row`]); the rows R_n^m of the Legendre recursions (module docs)
    /// take turns in three fixed-width buffers, so that row n reads rows n−1 and n−2 in place and
    /// nothing is copied. Equal to the first, textbook-ordered implementation to ≤ 1e-13 of |B|
    /// (test `synthesis_equals_the_reference`).
    fn synth(&self, degree: usize, r: f64, ct: f64, st: f64, cp: f64, sp: f64) -> (f64, f64, f64, f64) {
        let md = model();
        let degree = degree.min(MAX_DEGREE);
        // cos mφ + i sin mφ = (cos φ + i sin φ)^m as products of complex numbers: z², z³, z⁴ from
        // z, then z^m = z^(m−4) z⁴, so the longest chain of dependent products is 5 long, not 13;
        // up to `degree` (0 above, read only as partners of padding lanes).
        let mut cs = Trig { c: [0.0; W], s: [0.0; W], mc: [0.0; W], ms: [0.0; W], ct, st };
        let cmul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
        let z1 = (cp, sp);
        let z2 = cmul(z1, z1);
        let z4 = cmul(z2, z2);
        let mut z = [(1.0, 0.0); MAX_DEGREE + 1];
        (z[1], z[2], z[3], z[4]) = (z1, z2, cmul(z2, z1), z4);
        for m in 5..=degree {
            z[m] = cmul(z[m - 4], z4);
        }
        for m in 0..=degree {
            (cs.c[m], cs.s[m]) = z[m];
            (cs.mc[m], cs.ms[m]) = (M_F64[m] * z[m].0, M_F64[m] * z[m].1);
        }
        let ar = REF_RADIUS / r;
        let mut acc = Sums { arn: ar * ar, ar, b_r: 0.0, b_t: 0.0, b_p: 0.0, v: 0.0 };
        // Zonal P_{n−1}^0, P_{n−2}^0, and the rows R_n^m (index m − 1) in three buffers in turn:
        // row n goes into x[n mod 3] and reads rows n − 1 and n − 2 in place.
        let (mut p1, mut p2) = (1.0, 0.0);
        let mut x = [[0.0; W]; 3];
        for n in 1..=degree {
            let [x0, x1, x2] = &mut x;
            let (out, r1, r2) = match n % 3 {
                0 => (x0, &*x2, &*x1),
                1 => (x1, &*x0, &*x2),
                _ => (x2, &*x1, &*x0),
            };
            let p = self.row(n, md, &cs, (p1, p2), out, (r1, r2), &mut acc);
            (p2, p1) = (p1, p);
        }
        (acc.b_r * NANO, acc.b_t * NANO, acc.b_p * NANO, acc.v * NANO * r)
    }

    /// Degree n of [`Coefficients::synth`]: P_n^0 (returned) and the row R_n^m (into `row`,
    /// which held row n − 3 or zeros: the indices of row n are overwritten, those above are still
    /// 0) from the rows n − 1 and n − 2 (zonal values `p`, rows `r`), and its terms added to
    /// `acc`. The sums over m ≥ 1 are Σ c R_n^m, Σ c √(n²−m²) R_{n−1}^m and Σ m d R_n^m with
    /// c = g cos mφ + h sin mφ, d = h cos mφ − g sin mφ, so that
    /// Σ c dP_n^m/dθ = n cos θ Σ c R_n^m − Σ c √(n²−m²) R_{n−1}^m. They run over the orders in
    /// aligned pairs (m, m + 1), m odd, two lanes that the compiler maps to one SSE2 register;
    /// the padding lanes hold zeros (rows and factors), so they add nothing.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        n: usize,
        md: &Model,
        t: &Trig,
        (p1, p2): (f64, f64),
        row: &mut [f64; W],
        (r1, r2): (&[f64; W], &[f64; W]),
        acc: &mut Sums,
    ) -> f64 {
        let k0 = n * (n + 1) / 2;
        let nf = n as f64;
        let (ct, st) = (t.ct, t.st);
        let p = md.rec_a[k0] * ct * p1 - md.rec_b[k0] * p2;
        let (ra, rb, dd) = (&md.pad_a[n], &md.pad_b[n], &md.pad_d[n]);
        let ctv = F2([ct, ct]);
        // R_N^n = √((2N−1)/(2N)) sin θ R_{n−1}^{n−1} (R_1^1 = 1), at index n − 1.
        let sect = if n == 1 { 1.0 } else { md.sectoral[n] * st * r1[n - 2] };
        let (g, h) = (&self.g, &self.h);
        let (mut s_c, mut s_d, mut s_p) = (F2::ZERO, F2::ZERO, F2::ZERO);
        let mut r_1 = 0.0; // R_N^1
        // The pairs j written out, so that the lane tests and the offsets within a row are
        // constants.
        macro_rules! pairs {
            ($($j:literal)*) => {
                $(
                    if $j < n.div_ceil(2) {
                        let i = 2 * $j; // orders m = i + 1, i + 2
                        // The recursion in n (rec_a, rec_b are 0 from m = n on), the sectoral
                        // value put into its lane in the register (not stored and read back).
                        let mut r = F2::at(ra, i) * ctv * F2::at(r1, i) - F2::at(rb, i) * F2::at(r2, i);
                        if i + 1 == n - 1 {
                            r.0[1] = sect;
                        } else if i == n - 1 {
                            r.0[0] = sect;
                        }
                        (row[i], row[i + 1]) = (r.0[0], r.0[1]);
                        if $j == 0 {
                            r_1 = r.0[0];
                        }
                        let k = k0 + i + 1;
                        let (gg, hh) = (F2::at(g, k), F2::at(h, k));
                        let (cm, sm) = (F2::at(&t.c, i + 1), F2::at(&t.s, i + 1));
                        let c = gg * cm + hh * sm;
                        // m d = h m cos mφ − g m sin mφ
                        let md_ = hh * F2::at(&t.mc, i + 1) - gg * F2::at(&t.ms, i + 1);
                        s_c = s_c + c * r;
                        s_d = s_d + c * F2::at(dd, i) * F2::at(r1, i);
                        s_p = s_p + md_ * r;
                    }
                )*
            };
        }
        pairs!(0 1 2 3 4 5 6);
        let s_c = s_c.sum();
        let g0 = g[k0];
        let s_v = g0 * p + st * s_c;
        let s_t = nf * ct * s_c - s_d.sum() - g0 * md.zonal_deriv[n] * st * r_1;
        acc.arn *= acc.ar; // (a/r)^(n+2)
        acc.b_r += (nf + 1.0) * acc.arn * s_v;
        acc.b_t -= acc.arn * s_t;
        acc.b_p -= acc.arn * s_p.sum();
        acc.v += acc.arn * s_v;
        p
    }
}

/// cos mφ and sin mφ (index m; zeros above 13), the same times m, and cos θ, sin θ of one
/// synthesis.
struct Trig {
    c: [f64; W],
    s: [f64; W],
    /// m cos mφ, m sin mφ.
    mc: [f64; W],
    ms: [f64; W],
    ct: f64,
    st: f64,
}

/// Running sums of one synthesis: (a/r)^(n+1) of the last degree done, a/r, and the sums of
/// B_r, B_θ, B_φ and V [nT, nT·…].
struct Sums {
    arn: f64,
    ar: f64,
    b_r: f64,
    b_t: f64,
    b_p: f64,
    v: f64,
}

/// Two f64 lanes, element-wise arithmetic (mapped by the compiler to SSE2 registers).
#[derive(Clone, Copy)]
struct F2([f64; 2]);

impl F2 {
    const ZERO: Self = Self([0.0; 2]);
    /// Entries i and i + 1 of `a`.
    #[inline(always)]
    fn at(a: &[f64], i: usize) -> Self {
        Self([a[i], a[i + 1]])
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        self.0[0] + self.0[1]
    }
}

impl std::ops::Add for F2 {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}

impl std::ops::Sub for F2 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}

impl std::ops::Mul for F2 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self([self.0[0] * o.0[0], self.0[1] * o.0[1]])
    }
}

/// Geocentric radius and the sines and cosines of colatitude and longitude of an Earth-fixed
/// position (longitude 0 on the polar axis).
fn spherical(pos: &Vector3<f64>) -> (f64, f64, f64, f64, f64) {
    // Plain square roots, not hypot (a third of the cost of a degree-1 field); no overflow below
    // 1e154 m.
    let rho2 = pos.x * pos.x + pos.y * pos.y;
    let rho = rho2.sqrt();
    let r = (rho2 + pos.z * pos.z).sqrt();
    let (cp, sp) = if rho > 0.0 { (pos.x / rho, pos.y / rho) } else { (1.0, 0.0) };
    (r, pos.z / r, rho / r, cp, sp)
}

fn check(degree: usize, r: f64) -> Result<(), IgrfError> {
    if !(1..=MAX_DEGREE).contains(&degree) {
        return Err(IgrfError::BadDegree { degree });
    }
    if !(r > 0.0 && r.is_finite()) {
        return Err(IgrfError::BadRadius { r });
    }
    Ok(())
}

/// (g_1^0, g_1^1, h_1^1) [nT] at a decimal year.
pub fn dipole_coefficients(year: f64) -> Result<(f64, f64, f64), IgrfError> {
    Ok(Coefficients::at(year)?.dipole())
}

/// The centred dipole of IGRF-14 at a decimal year as [`DipoleParams`]
/// (see [`Coefficients::dipole_params`]).
pub fn dipole_params(year: f64) -> Result<DipoleParams, IgrfError> {
    Ok(Coefficients::at(year)?.dipole_params())
}

/// Field [T] in local spherical components at a decimal year (see
/// [`Coefficients::field_spherical`]).
pub fn field_spherical(
    year: f64,
    degree: usize,
    r: f64,
    colatitude: f64,
    longitude: f64,
) -> Result<SphericalField, IgrfError> {
    check(degree, r)?;
    Coefficients::at(year)?.field_spherical(degree, r, colatitude, longitude)
}

/// Field [T] in Earth-fixed Cartesian components at a decimal year (see
/// [`Coefficients::field_ecef`]).
pub fn field_ecef(year: f64, degree: usize, pos: &Vector3<f64>) -> Result<Vector3<f64>, IgrfError> {
    Coefficients::at(year)?.field_ecef(degree, pos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::astro::magnetic_field::{B0_1975, COELEVATION_1975, EAST_LONGITUDE_1975};

    /// Deterministic pseudo-random numbers in [0, 1) (SplitMix64), so the tests need no crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        /// A position with radius 6500–13000 km, uniform on the sphere.
        fn position(&mut self) -> Vector3<f64> {
            let r = 6.5e6 + 6.5e6 * self.next();
            let z = 2.0 * self.next() - 1.0;
            let phi = 2.0 * std::f64::consts::PI * self.next();
            let s = (1.0 - z * z).sqrt();
            r * Vector3::new(s * phi.cos(), s * phi.sin(), z)
        }
    }

    /// The synthesis as first written (row arrays copied per degree, one sum per component),
    /// kept as the reference of the optimised [`Coefficients::synth`]; checked against ppigrf by
    /// `tests/python/test_igrf.py` before the rewrite.
    #[allow(clippy::too_many_arguments)]
    fn synth_reference(
        coef: &Coefficients,
        degree: usize,
        r: f64,
        ct: f64,
        st: f64,
        cp: f64,
        sp: f64,
    ) -> (f64, f64, f64, f64) {
        let md = model();
        // cos mφ, sin mφ by the angle-addition recurrence.
        let mut cm = [0.0; MAX_DEGREE + 1];
        let mut sm = [0.0; MAX_DEGREE + 1];
        cm[0] = 1.0;
        for m in 1..=degree {
            cm[m] = cm[m - 1] * cp - sm[m - 1] * sp;
            sm[m] = sm[m - 1] * cp + cm[m - 1] * sp;
        }
        // Zonal P_{n−1}^0, P_{n−2}^0, and the rows R_{n−1}^m, R_{n−2}^m (m ≥ 1; index m, zero
        // where m exceeds the degree).
        let (mut p1, mut p2) = (1.0, 0.0);
        let mut r1 = [0.0; MAX_DEGREE + 2];
        let mut r2 = [0.0; MAX_DEGREE + 2];
        let ar = REF_RADIUS / r;
        let mut arn = ar * ar; // (a/r)^(n+1), n = 1
        let (mut b_r, mut b_t, mut b_p, mut v) = (0.0, 0.0, 0.0, 0.0);
        for n in 1..=degree {
            arn *= ar; // (a/r)^(n+2)
            let nf = n as f64;
            let k0 = nm(n, 0);
            let (ra, rb, dd) = (&md.rec_a[k0..=k0 + n], &md.rec_b[k0..=k0 + n], &md.deriv[k0..=k0 + n]);
            let (g, h) = (&coef.g[k0..=k0 + n], &coef.h[k0..=k0 + n]);
            // Row n of the recursions.
            let p = ra[0] * ct * p1 - rb[0] * p2;
            let mut row = [0.0; MAX_DEGREE + 2];
            for m in 1..n {
                row[m] = ra[m] * ct * r1[m] - rb[m] * r2[m];
            }
            row[n] = if n == 1 { 1.0 } else { md.sectoral[n] * st * r1[n - 1] };
            // m = 0
            let mut s_v = g[0] * p;
            let mut s_t = -g[0] * md.zonal_deriv[n] * st * row[1];
            let mut s_p = 0.0;
            for m in 1..=n {
                let c = g[m] * cm[m] + h[m] * sm[m];
                s_v += c * st * row[m];
                s_t += c * (nf * ct * row[m] - dd[m] * r1[m]);
                s_p += m as f64 * (h[m] * cm[m] - g[m] * sm[m]) * row[m];
            }
            b_r += (nf + 1.0) * arn * s_v;
            b_t -= arn * s_t;
            b_p -= arn * s_p;
            v += arn * s_v;
            (p2, p1) = (p1, p);
            (r2, r1) = (r1, row);
        }
        (b_r * NANO, b_t * NANO, b_p * NANO, v * NANO * r)
    }

    /// The optimised synthesis equals the reference to ≤ 1e-13 of |B| (and of |V|) at every
    /// degree, at 300 random points per date, on both poles and a few metres off them.
    #[test]
    fn synthesis_equals_the_reference() {
        let mut rng = Rng(11);
        let mut pts: Vec<Vector3<f64>> = (0..300).map(|_| rng.position()).collect();
        pts.extend([
            Vector3::new(0.0, 0.0, 6.6e6),
            Vector3::new(0.0, 0.0, -1.2e7),
            Vector3::new(3.0, -2.0, 7.0e6),
            Vector3::new(-1.0, 4.0, -8.0e6),
            Vector3::new(7.0e6, 0.0, 0.0),
            Vector3::new(0.0, -9.0e6, 1e-3),
        ]);
        let mut worst: f64 = 0.0;
        for year in [1900.0, 1997.5, 2020.0, 2026.0, 2030.0] {
            let c = Coefficients::at(year).unwrap();
            for p in &pts {
                let (r, ct, st, cp, sp) = spherical(p);
                for degree in 1..=MAX_DEGREE {
                    let (br, bt, bp, v) = c.synth(degree, r, ct, st, cp, sp);
                    let (rr, rt, rp, rv) = synth_reference(&c, degree, r, ct, st, cp, sp);
                    let scale = (rr * rr + rt * rt + rp * rp).sqrt();
                    let err = ((br - rr).powi(2) + (bt - rt).powi(2) + (bp - rp).powi(2)).sqrt() / scale;
                    let err_v = (v - rv).abs() / rv.abs();
                    worst = worst.max(err).max(err_v);
                    assert!(err <= 1e-13 && err_v <= 1e-13, "{year} N={degree} at {p}: {err:e}, V {err_v:e}");
                }
            }
        }
        eprintln!("worst relative difference {worst:e}");
    }

    #[test]
    fn table_parses_with_known_entries() {
        let md = model();
        assert_eq!(md.epochs.len(), 26);
        assert_eq!(md.epochs[0], 1900.0);
        assert_eq!(md.epochs[25], 2025.0);
        // First and last lines of the table, and the SV of g10.
        assert_eq!(md.g[0][nm(1, 0)], -31543.0);
        assert_eq!(md.h[25][nm(13, 13)], -0.5);
        assert_eq!(md.sv_g[nm(1, 0)], 12.6);
        assert_eq!(md.sv_h[nm(1, 1)], -21.5);
        // Models before 2000 stop at degree 10; the SV at degree 8.
        let mut nonzero_2000 = 0;
        for n in 11..=13 {
            for m in 0..=n {
                assert_eq!((md.g[19][nm(n, m)], md.h[19][nm(n, m)]), (0.0, 0.0));
                nonzero_2000 +=
                    usize::from(md.g[20][nm(n, m)] != 0.0) + usize::from(md.h[20][nm(n, m)] != 0.0);
            }
        }
        assert!(nonzero_2000 > 60);
        for n in 9..=13 {
            for m in 0..=n {
                assert_eq!(md.sv_g[nm(n, m)], 0.0);
                assert_eq!(md.sv_h[nm(n, m)], 0.0);
            }
        }
    }

    #[test]
    fn parser_rejects_broken_tables() {
        let parse_err = |t: &str| match parse(t) {
            Ok(_) => panic!("accepted a broken table"),
            Err(e) => e,
        };
        let drop_last = TABLE.lines().take(TABLE.lines().count() - 1).collect::<Vec<_>>().join("\n");
        assert!(parse_err(&drop_last).contains("missing"));
        let dup = format!("{TABLE}g  1  0 {}\n", "0 ".repeat(27));
        assert!(parse_err(&dup).contains("twice"));
        let short = TABLE.replacen("g  1  0 -31543", "g  1  0", 1);
        assert!(parse_err(&short).contains("columns"));
        let bad = TABLE.replacen("h  1  1", "h  1  0", 1);
        parse_err(&bad);
    }

    #[test]
    fn interpolation_and_secular_variation() {
        // At a model epoch the table value; half-way the mean; after 2025 the SV.
        assert_eq!(dipole_coefficients(1975.0).unwrap(), (-30100.0, -2013.0, 5675.0));
        let (g10, ..) = dipole_coefficients(1977.5).unwrap();
        assert!((g10 - (-30100.0 - 29992.0) / 2.0).abs() < 1e-9);
        let (g10, g11, h11) = dipole_coefficients(2027.0).unwrap();
        assert!((g10 - (-29350.0 + 2.0 * 12.6)).abs() < 1e-9);
        assert!((g11 - (-1410.3 + 2.0 * 10.0)).abs() < 1e-9);
        assert!((h11 - (4545.5 - 2.0 * 21.5)).abs() < 1e-9);
        let c = Coefficients::at(LAST_YEAR).unwrap();
        assert!((c.g(1, 0) - -29287.0).abs() < 1e-9);
        assert_eq!(c.h(1, 0), 0.0);
        // Continuous at an epoch boundary.
        let a = Coefficients::at(2000.0 - 1e-9).unwrap();
        let b = Coefficients::at(2000.0).unwrap();
        assert!((a.g(11, 3) - b.g(11, 3)).abs() < 1e-9);
    }

    #[test]
    fn errors_are_typed_and_name_no_fmi_variable() {
        for y in [1899.999, 2030.001, f64::NAN, f64::INFINITY] {
            assert!(matches!(Coefficients::at(y), Err(IgrfError::DateOutOfRange { .. })));
        }
        let p = Vector3::new(7e6, 0.0, 0.0);
        assert_eq!(field_ecef(2020.0, 0, &p), Err(IgrfError::BadDegree { degree: 0 }));
        assert_eq!(field_ecef(2020.0, 14, &p), Err(IgrfError::BadDegree { degree: 14 }));
        assert_eq!(field_ecef(2020.0, 13, &Vector3::zeros()), Err(IgrfError::BadRadius { r: 0.0 }));
        assert!(matches!(field_spherical(2020.0, 13, -1.0, 0.1, 0.2), Err(IgrfError::BadRadius { .. })));
        assert!(matches!(field_spherical(2020.0, 13, f64::NAN, 0.1, 0.2), Err(IgrfError::BadRadius { .. })));
        let msgs = [
            IgrfError::DateOutOfRange { year: 2031.0 }.to_string(),
            IgrfError::BadDegree { degree: 14 }.to_string(),
            IgrfError::BadRadius { r: -1.0 }.to_string(),
        ];
        assert!(msgs[0].contains("2031") && msgs[0].contains("1900.0–2030.0"), "{}", msgs[0]);
        assert!(msgs[1].contains("14") && msgs[2].contains("-1.0"));
        for m in msgs {
            assert!(!m.contains('_') && !m.contains('"'), "{m}");
        }
    }

    /// Truncated at degree 1, the IGRF is the centred dipole of (g10, g11, h11): the existing
    /// tilted-dipole model with the parameters of the same date gives the same vector.
    #[test]
    fn degree_one_equals_the_dipole_model() {
        let mut rng = Rng(1);
        for year in [1900.0, 1975.0, 1998.3, 2020.0, 2029.9] {
            let c = Coefficients::at(year).unwrap();
            let dp = c.dipole_params();
            dp.validate().unwrap();
            let dipole = crate::astro::magnetic_field::Dipole::from(dp);
            for _ in 0..200 {
                let r = rng.position();
                let b = c.field_ecef(1, &r).unwrap();
                let d = dipole.field(0.0, &r);
                assert!((b - d).norm() <= 1e-14 * d.norm(), "{year}: {b} vs {d}");
                // Also in inertial axes at a rotation angle, against the dipole at that time.
                let t = 3000.0 * rng.next();
                let theta = dp.greenwich0 + dp.omega_e * t;
                let b = c.field_eci(1, theta, &r).unwrap();
                let d = dipole.field(t, &r);
                assert!((b - d).norm() <= 1e-13 * d.norm(), "{year}: {b} vs {d}");
            }
        }
        // DGRF 1975 is the epoch of the dipole defaults (rounded to 1 nT and 0.1°).
        let dp = dipole_params(1975.0).unwrap();
        assert!((dp.b0 - B0_1975).abs() < 1e-9, "{}", dp.b0);
        assert!((dp.coelevation - COELEVATION_1975).abs() < 0.05f64.to_radians());
        assert!((dp.east_longitude - EAST_LONGITUDE_1975).abs() < 0.05f64.to_radians());
    }

    /// B is minus the gradient of the potential (central differences of V, which uses no
    /// Legendre derivative and no division by sin θ), and is divergence- and curl-free (central
    /// differences of B), at random points and next to the poles.
    #[test]
    fn field_is_a_potential_gradient_and_solenoidal() {
        let c = Coefficients::at(2024.3).unwrap();
        let mut rng = Rng(7);
        let mut pts: Vec<Vector3<f64>> = (0..60).map(|_| rng.position()).collect();
        // Next to the poles (a few metres off the axis) and on them.
        pts.extend([
            Vector3::new(3.0, -2.0, 7.0e6),
            Vector3::new(0.0, 0.0, 6.6e6),
            Vector3::new(-1.0, 4.0, -8.0e6),
            Vector3::new(0.0, 0.0, -1.2e7),
        ]);
        let h = 10.0; // [m]
        let e = [Vector3::x(), Vector3::y(), Vector3::z()];
        for p in pts {
            let b = c.field_ecef(13, &p).unwrap();
            let scale = b.norm();
            let mut grad = Vector3::zeros();
            let mut jac = [[0.0; 3]; 3]; // jac[i][j] = ∂B_i/∂x_j
            for j in 0..3 {
                let (pp, pm) = (p + h * e[j], p - h * e[j]);
                grad[j] = (c.potential(13, &pp).unwrap() - c.potential(13, &pm).unwrap()) / (2.0 * h);
                let db = (c.field_ecef(13, &pp).unwrap() - c.field_ecef(13, &pm).unwrap()) / (2.0 * h);
                for i in 0..3 {
                    jac[i][j] = db[i];
                }
            }
            assert!((b + grad).norm() < 1e-8 * scale, "at {p}: B {b} vs −∇V {}", -grad);
            // Derivatives scale as |B|/r; the finite differences are good to ~1e-9 of that.
            let dscale = scale / p.norm();
            let div = jac[0][0] + jac[1][1] + jac[2][2];
            let curl = Vector3::new(jac[2][1] - jac[1][2], jac[0][2] - jac[2][0], jac[1][0] - jac[0][1]);
            assert!(div.abs() < 1e-7 * dscale, "div {div} at {p} (scale {dscale})");
            assert!(curl.norm() < 1e-7 * dscale, "curl {curl} at {p} (scale {dscale})");
        }
    }

    /// At the poles the field is finite, the same whatever longitude the spherical form is
    /// given, and the limit of the field just off the pole.
    #[test]
    fn poles_are_finite_and_continuous() {
        let c = Coefficients::at(2015.0).unwrap();
        for (colat, z) in [(0.0, 1.0), (std::f64::consts::PI, -1.0)] {
            let r = 7.0e6;
            let on = c.field_ecef(13, &Vector3::new(0.0, 0.0, z * r)).unwrap();
            assert!(on.iter().all(|v| v.is_finite()) && on.norm() > 1e-6);
            for lon in [0.0, 1.0, -2.5] {
                let s = c.field_spherical(13, r, colat, lon).unwrap();
                assert!(s.b_r.is_finite() && s.b_theta.is_finite() && s.b_phi.is_finite());
                // The horizontal part in ECEF does not depend on the longitude at the pole.
                let (sp, cp) = f64::sin_cos(lon);
                let ct = f64::cos(colat);
                let v = Vector3::new(
                    s.b_theta * ct * cp - s.b_phi * sp,
                    s.b_theta * ct * sp + s.b_phi * cp,
                    s.b_r * ct,
                );
                assert!((v - on).norm() < 1e-12 * on.norm(), "lon {lon}: {v} vs {on}");
            }
            for eps in [1e-3f64, 1e-6, 1e-9, 1e-12] {
                for lon in [0.3f64, 2.0, 4.0] {
                    let (sp, cp) = lon.sin_cos();
                    let (st, ct) = if z > 0.0 { eps.sin_cos() } else { (eps.sin(), -eps.cos()) };
                    let off = c.field_ecef(13, &(r * Vector3::new(st * cp, st * sp, ct))).unwrap();
                    // |dB/dθ| ~ a few |B| per radian.
                    assert!((off - on).norm() < 10.0 * eps * on.norm() + 1e-14, "eps {eps}: {off} vs {on}");
                }
            }
        }
    }
}
