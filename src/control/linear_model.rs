//! The controller's linear model: HCW state matrix A_ct and the Lorentz input vector B_ct(t)
//! along the chief's Keplerian orbit (paper 2, eq. 10a, 11; Sec. 4.1).

use crate::astro::hill_frame::HillFrame;
use crate::astro::kepler::{self, Elements, InitialElements};
use crate::astro::lorentz;
use crate::astro::magnetic_field::{Dipole, DipoleParams};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The chief's nominal (Keplerian) orbit: the elements at t = 0 and μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerOrbit {
    /// Gravitational parameter [m³/s²].
    pub mu: f64,
    /// Elements at t = 0 (e = 0 for the circular-reference controller).
    pub el: InitialElements,
}

impl KeplerOrbit {
    /// Mean motion n = sqrt(μ/a³).
    pub fn mean_motion(&self) -> f64 {
        kepler::mean_motion(self.mu, self.el.a)
    }

    /// Orbital period [s].
    pub fn period(&self) -> f64 {
        kepler::period(self.mu, self.el.a)
    }

    /// Time of perigee passage t0 = −M0/n [s] (paper 2, Sec. 4.2 takes t0 = 0).
    pub fn perigee_time(&self) -> f64 {
        -self.el.m0 / self.mean_motion()
    }

    /// True anomaly at time t, by Kepler's equation.
    pub fn true_anomaly(&self, t: f64) -> f64 {
        kepler::true_from_mean(self.el.m0 + self.mean_motion() * t, self.el.e)
    }

    /// ECI position and velocity at time t (Kepler's equation solved, Sec. 4.1).
    pub fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let el = Elements {
            a: self.el.a,
            e: self.el.e,
            i: self.el.i,
            raan: self.el.raan,
            argp: self.el.argp,
            nu: self.true_anomaly(t),
        };
        kepler::elements_to_state(self.mu, &el)
    }
}

/// A [`KeplerOrbit`] prepared for fast repeated evaluation: the perifocal rotation and the
/// constants are computed once; the state follows from the eccentric anomaly directly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerPropagator {
    orbit: KeplerOrbit,
    c_gp: Matrix3<f64>,
    n: f64,
    b: f64,
}

impl KeplerPropagator {
    /// Prepares the orbit.
    pub fn new(orbit: KeplerOrbit) -> Self {
        Self {
            orbit,
            c_gp: kepler::perifocal_to_eci(orbit.el.raan, orbit.el.i, orbit.el.argp),
            n: orbit.mean_motion(),
            b: orbit.el.a * (1.0 - orbit.el.e * orbit.el.e).sqrt(),
        }
    }

    /// ECI position and velocity at time t: r_P = (a(cos E − e), b sin E),
    /// v_P = n a / (1 − e cos E) (−sin E, (b/a) cos E).
    pub fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        self.state_near(t, None).0
    }

    /// [`KeplerPropagator::state`] with Kepler's equation started from E − M = `offset` of a
    /// nearby time ([`kepler::eccentric_anomaly_near`]); returns the state and E − M at t.
    pub fn state_near(&self, t: f64, offset: Option<f64>) -> ((Vector3<f64>, Vector3<f64>), f64) {
        let o = &self.orbit.el;
        let (ecc, offset) = kepler::eccentric_anomaly_near(o.m0 + self.n * t, o.e, offset);
        let (s, c) = ecc.sin_cos();
        let k = self.n * o.a / (1.0 - o.e * c);
        let r = self.c_gp * Vector3::new(o.a * (c - o.e), self.b * s, 0.0);
        let v = self.c_gp * Vector3::new(-k * s, k * self.b / o.a * c, 0.0);
        ((r, v), offset)
    }
}

/// The linearized continuous-time model (eq. 10a) of one controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianModel {
    /// Orbit along which B_ct is evaluated.
    pub orbit: KeplerOrbit,
    /// Field model (taken at the chief, eq. 10a).
    pub field: Dipole,
    propagator: KeplerPropagator,
}

impl CartesianModel {
    /// The model along `orbit` with the field `field`.
    pub fn new(orbit: KeplerOrbit, field: DipoleParams) -> Self {
        Self { orbit, field: field.into(), propagator: KeplerPropagator::new(orbit) }
    }

    /// HCW state matrix A_ct = [0 1; M N] (eq. 10a, 11), n the chief's mean motion.
    pub fn a_ct(&self) -> Matrix6<f64> {
        let n = self.orbit.mean_motion();
        let mut a = Matrix6::zeros();
        for k in 0..3 {
            a[(k, k + 3)] = 1.0;
        }
        a[(3, 0)] = 3.0 * n * n;
        a[(5, 2)] = -n * n;
        a[(3, 4)] = 2.0 * n;
        a[(4, 3)] = -2.0 * n;
        a
    }

    /// Lorentz input vector B_ct(t) = [0; −C_HG b^× (v_c − ω_E^× r_c)] (eq. 10a), i.e. the Hill-frame
    /// acceleration per unit specific charge, with the field at the chief's Keplerian position.
    pub fn b_ct(&self, t: f64) -> Vector6<f64> {
        self.b_ct_near(t, None).0
    }

    /// [`CartesianModel::b_ct`] with the chief's Kepler equation started from E − M = `offset` of a
    /// nearby time; returns B_ct and E − M at t (for the next node of an [`InputTable`]).
    pub fn b_ct_near(&self, t: f64, offset: Option<f64>) -> (Vector6<f64>, f64) {
        let ((r, v), offset) = self.propagator.state_near(t, offset);
        let b = self.field.field(t, &r);
        let v_rel = lorentz::relative_velocity(&self.field.omega_vec(), &r, &v);
        let f_h = HillFrame::rotation(&r, &v) * lorentz::acceleration(1.0, &v_rel, &b);
        (Vector6::new(0.0, 0.0, 0.0, f_h.x, f_h.y, f_h.z), offset)
    }
}

/// Most nodes an [`InputTable`] holds (24 bytes each: 48 MB, some 0.3 s of B_ct evaluations); a
/// window that would need more evaluates B_ct directly at every step.
pub const MAX_INPUT_TABLE_NODES: usize = 2_000_000;

/// Largest spacing of an [`InputTable`], in radians of the chief's fastest true-anomaly rate (the
/// perigee rate): 1e-3 rad is 0.77 s on the paper 2 orbit.
const INPUT_TABLE_ANGLE: f64 = 1e-3;

/// The lower half f(t) of B_ct(t) = [0; f(t)] (eq. 10a) tabulated on a uniform grid over a design
/// window and interpolated by the cubic Lagrange polynomial through the four nearest nodes, so
/// that the charge law (eq. 20a) need not solve Kepler's equation, evaluate the field and build
/// the Hill rotation at every communication point. The chief's nominal orbit is known at design
/// time, and f is smooth on the orbit's time scale and continuous across the impulses, so one
/// grid serves the whole window. The interpolation error is at most (9/16) Δt⁴/24 max|f⁗|, about
/// 0.023 (ω Δt)⁴ |f| for a harmonic ω of the orbital rate: with Δt = 1e-3 rad of the perigee
/// rate, far below 1e-9 of |f| (the tests measure it).
///
/// The nodes are held in blocks of [`TABLE_BLOCK`] (+3 shared with the next block, so a stencil
/// never straddles two), 49 kB each: small allocations, which the allocator reuses window after
/// window of a receding horizon, where one large one (1.9 MB for paper 2's ten orbits) would be
/// mapped and returned afresh and let the resident set creep (tests/receding_horizon.rs).
#[derive(Clone, Debug, PartialEq)]
pub struct InputTable {
    t0: f64,
    dt: f64,
    /// Number of nodes.
    len: usize,
    /// Block j holds nodes j·TABLE_BLOCK .. min((j+1)·TABLE_BLOCK + 3, len).
    blocks: Vec<Box<[[f64; 3]]>>,
}

/// Nodes per block of an [`InputTable`], not counting the 3 it shares with the next.
const TABLE_BLOCK: usize = 2048;

impl InputTable {
    /// The largest node spacing for `orbit`: [`INPUT_TABLE_ANGLE`] over the perigee true-anomaly
    /// rate n (1 + e)² / (1 − e²)^{3/2}.
    pub fn step(orbit: &KeplerOrbit) -> f64 {
        let e = orbit.el.e;
        INPUT_TABLE_ANGLE * (1.0 - e * e).powf(1.5) / (orbit.mean_motion() * (1.0 + e) * (1.0 + e))
    }

    /// Nodes a table over [t0, t1] takes for `orbit` (at least 4; may exceed
    /// [`MAX_INPUT_TABLE_NODES`], when no table is built).
    pub fn nodes(orbit: &KeplerOrbit, t0: f64, t1: f64) -> f64 {
        ((t1 - t0) / Self::step(orbit)).ceil().max(3.0) + 1.0
    }

    /// f(t) of `model` tabulated over [t0, t1]; None when that needs more than
    /// [`MAX_INPUT_TABLE_NODES`] nodes or the interval is empty or not finite.
    pub fn new(model: &CartesianModel, t0: f64, t1: f64) -> Option<Self> {
        let nodes = Self::nodes(&model.orbit, t0, t1);
        if !(t1 > t0 && nodes.is_finite() && nodes <= MAX_INPUT_TABLE_NODES as f64) {
            return None;
        }
        let len = nodes as usize;
        let dt = (t1 - t0) / (len - 1) as f64;
        // The nodes in order, Kepler's equation at each started from E − M extrapolated linearly
        // from the two before (within about e (n Δt)² of the root: one Newton step and the check).
        let mut offsets: [Option<f64>; 2] = [None, None];
        let mut node = |k: usize| {
            let guess = match offsets {
                [Some(a), Some(b)] => Some(2.0 * b - a),
                [_, b] => b,
            };
            let (b, offset) = model.b_ct_near(if k == len - 1 { t1 } else { t0 + k as f64 * dt }, guess);
            offsets = [offsets[1], Some(offset)];
            [b[3], b[4], b[5]]
        };
        let mut blocks: Vec<Box<[[f64; 3]]>> = Vec::with_capacity(len.div_ceil(TABLE_BLOCK));
        for j in 0..len.div_ceil(TABLE_BLOCK) {
            let (first, end) = (j * TABLE_BLOCK, ((j + 1) * TABLE_BLOCK + 3).min(len));
            let mut block = Vec::with_capacity(end - first);
            // The nodes a block shares with the one before (3, fewer at the end) are that one's
            // last, from its index TABLE_BLOCK on.
            if let Some(before) = blocks.last() {
                block.extend_from_slice(&before[TABLE_BLOCK..TABLE_BLOCK + (end - first).min(3)]);
            }
            for k in first + block.len()..end {
                block.push(node(k));
            }
            blocks.push(block.into_boxed_slice());
        }
        Some(Self { t0, dt, len, blocks })
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never empty (at least 4 nodes); for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Interpolated f(t); None outside the tabulated interval (the caller then evaluates B_ct).
    #[inline]
    pub fn get(&self, t: f64) -> Option<[f64; 3]> {
        let x = (t - self.t0) / self.dt;
        let last = self.len - 1;
        if !(x >= 0.0 && x <= last as f64) {
            return None;
        }
        // Nodes k−1..k+2 around the interval [k, k+1] that holds x, moved inward at the ends.
        // x ≥ 0: truncation is floor, without the libm call floor is on baseline x86-64.
        let k = (x as usize).clamp(1, last - 2);
        let u = x - k as f64;
        let (um, u1, u2) = (u + 1.0, u - 1.0, u - 2.0);
        let w = [-u * u1 * u2 / 6.0, um * u1 * u2 / 2.0, -um * u * u2 / 2.0, um * u * u1 / 6.0];
        let (j, o) = ((k - 1) / TABLE_BLOCK, (k - 1) % TABLE_BLOCK);
        let f = &self.blocks[j][o..o + 4];
        // Written out: `std::array::from_fn` stayed a call per element in the closed loop's profile.
        let at = |i: usize| w[0] * f[0][i] + w[1] * f[1][i] + w[2] * f[2][i] + w[3] * f[3][i];
        Some([at(0), at(1), at(2)])
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.blocks.len() * std::mem::size_of::<Box<[[f64; 3]]>>()
            + self.blocks.iter().map(|b| b.len()).sum::<usize>() * std::mem::size_of::<[f64; 3]>()
    }
}

/// B_ds = [0; 1] (eq. 10b): an impulse changes the relative velocity only.
pub fn b_ds() -> nalgebra::Matrix6x3<f64> {
    let mut b = nalgebra::Matrix6x3::zeros();
    for k in 0..3 {
        b[(k + 3, k)] = 1.0;
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagator_matches_elements_to_state() {
        let o = KeplerOrbit {
            mu: 3.986e14,
            el: InitialElements { a: 7.092e6, e: 0.1, i: 0.7, raan: 0.4, argp: 2.0, m0: 0.3 },
        };
        let p = KeplerPropagator::new(o);
        for k in 0..50 {
            let t = 137.0 * k as f64;
            let ((r1, v1), (r2, v2)) = (o.state(t), p.state(t));
            assert!((r1 - r2).norm() < 1e-6 && (v1 - v2).norm() < 1e-9, "t={t}");
        }
    }
}

#[cfg(test)]
mod input_table_tests {
    use super::*;
    use crate::astro::constants::MU_EARTH;

    /// The paper 2 Sec. 4.2 chief (a = 7092 km, e = 0.1, i = 0, Ω = ω = π/4).
    fn paper2(e: f64, i: f64) -> CartesianModel {
        let el = InitialElements {
            a: 7.092e6,
            e,
            i,
            raan: std::f64::consts::FRAC_PI_4,
            argp: std::f64::consts::FRAC_PI_4,
            m0: 0.0,
        };
        CartesianModel::new(KeplerOrbit { mu: MU_EARTH, el }, DipoleParams::default())
    }

    /// Largest |f̃ − f| / |f| over `n` points spread irrationally over [t0, t1].
    fn worst(model: &CartesianModel, table: &InputTable, t0: f64, t1: f64, n: usize) -> f64 {
        (0..=n)
            .map(|k| {
                let t = t0 + (t1 - t0) * ((k as f64 * 0.618_033_988_749_895) % 1.0);
                let b = model.b_ct(t);
                let f = table.get(t).expect("inside");
                let d = ((f[0] - b[3]).powi(2) + (f[1] - b[4]).powi(2) + (f[2] - b[5]).powi(2)).sqrt();
                d / b.norm()
            })
            .fold(0.0, f64::max)
    }

    /// The table reproduces B_ct's lower half to below 5e-12 of |B_ct| at 200 000 points over ten
    /// orbits (the error bound of the cubic, ≈ 0.023 (ω Δt)⁴, for the harmonics of the orbital
    /// rate), on the paper 2 orbit, a circular one, inclined ones and e = 0.3 (a finer grid); it
    /// is B_ct at the nodes (to the rounding of (t − t0)/Δt, some 1e-11 of a step at the far end)
    /// and absent outside its interval, and a window of 1e8 s (1e8 nodes) is not tabulated.
    #[test]
    fn table_reproduces_b_ct() {
        // Tables ending just past a block boundary (1 to 4 nodes in the last block): every node
        // is B_ct there, in the blocks that share it too.
        let m = paper2(0.1, 0.0);
        for extra in 1..=4 {
            let nodes = 2 * TABLE_BLOCK + extra;
            let t1 = 3.0e4 + (nodes as f64 - 1.5) * InputTable::step(&m.orbit);
            let table = InputTable::new(&m, 3.0e4, t1).expect("small enough");
            assert_eq!(table.len(), nodes);
            for k in
                [TABLE_BLOCK - 1, TABLE_BLOCK, 2 * TABLE_BLOCK - 1, 2 * TABLE_BLOCK, nodes - 2, nodes - 1]
            {
                let t = if k == nodes - 1 { t1 } else { 3.0e4 + k as f64 * table.dt };
                let (f, b) = (table.get(t).unwrap(), m.b_ct(t));
                assert!(
                    (0..3).all(|j| (f[j] - b[3 + j]).abs() <= 1e-13 * b.norm()),
                    "{nodes} nodes, node {k}"
                );
            }
            for j in 1..table.blocks.len() {
                let (before, block) = (&table.blocks[j - 1], &table.blocks[j]);
                assert_eq!(
                    &before[TABLE_BLOCK..],
                    &block[..before.len() - TABLE_BLOCK],
                    "{nodes} nodes, block {j}"
                );
            }
        }
        for (e, i, bound) in [(0.1, 0.0, 5e-13), (0.0, 0.0, 5e-13), (0.1, 1.2, 5e-12), (0.3, 0.7, 5e-12)] {
            let m = paper2(e, i);
            let (t0, t1) = (3.0e4, 3.0e4 + 10.0 * m.orbit.period());
            let table = InputTable::new(&m, t0, t1).expect("small enough");
            let err = worst(&m, &table, t0, t1, 200_000);
            println!(
                "e = {e}, i = {i}: step {:.3} s, {} nodes, largest relative error {err:.3e}",
                table.dt,
                table.len()
            );
            assert!(err < bound, "e = {e}, i = {i}: {err:e}");
            assert!(table.dt <= InputTable::step(&m.orbit));
            for k in [0, 1, TABLE_BLOCK - 1, TABLE_BLOCK, TABLE_BLOCK + 1, table.len() - 2, table.len() - 1] {
                let t = if k == table.len() - 1 { t1 } else { t0 + k as f64 * table.dt };
                let (f, b) = (table.get(t).unwrap(), m.b_ct(t));
                assert!((0..3).all(|j| (f[j] - b[3 + j]).abs() <= 1e-13 * b.norm()), "node {k}");
            }
            assert_eq!(table.get(t0 - 1e-3), None);
            assert_eq!(table.get(t1 + 1e-3), None);
        }
        assert_eq!(InputTable::new(&paper2(0.1, 0.0), 0.0, 1e8), None);
    }
}
