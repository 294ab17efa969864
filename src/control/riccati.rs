//! The hybrid Riccati solution (paper 2, eq. 19a–19b): eq. 19a integrated backward from
//! P(t_f) = S, the jump of eq. 19b applied at every impulse time. Two integrators: fixed-step RK4
//! (the reference for non-stiff weights) and the L-stable Radau IIA method (stiff weights, e.g.
//! the paper 1 hybrid design with δa in metres). Stored as the 21 upper-triangle
//! entries of P and Ṗ at the nodes, interpolated by cubic Hermite polynomials (fourth-order
//! accurate, like both integrations).

use nalgebra::{Matrix3, Matrix6, Matrix6x3, SMatrix, Vector6};
use std::cell::Cell;

/// Upper triangle of a symmetric 6×6 matrix.
type Packed = [f64; 21];

fn pack(m: &Matrix6<f64>) -> Packed {
    let mut p = [0.0; 21];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            p[k] = 0.5 * (m[(i, j)] + m[(j, i)]);
            k += 1;
        }
    }
    p
}

fn unpack(p: &Packed) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            m[(i, j)] = p[k];
            m[(j, i)] = p[k];
            k += 1;
        }
    }
    m
}

/// Position of entry (i, j) of a symmetric 6×6 matrix in its [`Packed`] upper triangle.
const fn packed_index(i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    6 * i - i * (i + 1) / 2 + j
}

/// Every packed entry.
const ALL_ENTRIES: [usize; 21] = {
    let mut a = [0; 21];
    let mut k = 0;
    while k < 21 {
        a[k] = k;
        k += 1;
    }
    a
};

/// The 15 packed entries that rows 3–5 (the velocity rows, those B_ct = [0; f] selects) touch.
const VELOCITY_ROW_ENTRIES: [usize; 15] = {
    let mut a = [0; 15];
    let mut n = 0;
    let mut i = 0;
    while i < 6 {
        let mut j = i;
        while j < 6 {
            if j >= 3 {
                a[n] = packed_index(i, j);
                n += 1;
            }
            j += 1;
        }
        i += 1;
    }
    a
};

/// The continuous-time problem data: Ṗ = −(PA + AᵀP − P b R⁻¹ bᵀ P + Q) (eq. 19a).
pub struct ContinuousProblem<'a> {
    /// State matrix A_ct.
    pub a: Matrix6<f64>,
    /// Input vector B_ct(t).
    pub b: &'a dyn Fn(f64) -> Vector6<f64>,
    /// State weight Q_ct.
    pub q: Matrix6<f64>,
    /// Input weight R_ct.
    pub r: f64,
}

impl ContinuousProblem<'_> {
    /// Right-hand side of eq. 19a.
    pub fn p_dot(&self, t: f64, p: &Matrix6<f64>) -> Matrix6<f64> {
        self.p_dot_with(&(self.b)(t), p)
    }

    /// Right-hand side of eq. 19a for a given B_ct.
    pub fn p_dot_with(&self, b: &Vector6<f64>, p: &Matrix6<f64>) -> Matrix6<f64> {
        let pb = p * b;
        -(p * self.a + self.a.transpose() * p - pb * pb.transpose() / self.r + self.q)
    }
}

/// Eq. 19a's right-hand side prepared for the fixed A_ct of one pass. When A's nonzero entries
/// lie on the HCW pattern of eq. 11 (A = [0 1; M N] with M = [· 0 0; 0 0 0; 0 0 ·] and
/// N = [0 · 0; · 0 0; 0 0 0]), P A and Aᵀ P take the products of those 7 entries only, each sum
/// from +0 in the index order of a dense product. The products skipped are exact zeros for a
/// finite P, and adding them to a sum that starts at +0 leaves it as it is, so this gives
/// [`ContinuousProblem::p_dot_with`]'s bits (checked in the tests); any other A, or a non-finite
/// P, takes that one.
struct PreparedRate<'a> {
    cont: &'a ContinuousProblem<'a>,
    /// A on the HCW pattern: (a03, a14, a25, a30, a34, a43, a52).
    hcw: Option<[f64; 7]>,
}

/// The entries of the HCW pattern, in the order of [`PreparedRate::hcw`].
const HCW_PATTERN: [(usize, usize); 7] = [(0, 3), (1, 4), (2, 5), (3, 0), (3, 4), (4, 3), (5, 2)];

impl<'a> PreparedRate<'a> {
    fn new(cont: &'a ContinuousProblem<'a>) -> Self {
        let a = &cont.a;
        let on_pattern = (0..6).all(|i| (0..6).all(|j| HCW_PATTERN.contains(&(i, j)) || a[(i, j)] == 0.0));
        Self { cont, hcw: on_pattern.then(|| HCW_PATTERN.map(|(i, j)| a[(i, j)])) }
    }

    /// Ṗ of eq. 19a for B_ct = b.
    fn p_dot(&self, b: &Vector6<f64>, p: &Matrix6<f64>) -> Matrix6<f64> {
        let Some([a03, a14, a25, a30, a34, a43, a52]) = self.hcw else {
            return self.cont.p_dot_with(b, p);
        };
        // All finite, in one pass over the 36 stored values without a branch per entry (the
        // matrix's own iterator, a strided one, took some 900 instructions here).
        if !p.as_slice().iter().fold(true, |all, v| all & v.is_finite()) {
            return self.cont.p_dot_with(b, p);
        }
        let pb = p * b;
        let (q, r) = (&self.cont.q, self.cont.r);
        // (P A)_ij = Σ_k P_ik A_kj over column j's nonzeros, (Aᵀ P)_ij = Σ_k A_ki P_kj over
        // column i's, both stored by column ([j][i]): written out per column and row, so that the
        // loops over the other index are straight-line arithmetic (a `match` on the index inside
        // the loops over both took two table jumps per entry).
        let (mut pa, mut ap) = ([[0.0f64; 6]; 6], [[0.0f64; 6]; 6]);
        for i in 0..6 {
            pa[0][i] = 0.0 + p[(i, 3)] * a30;
            pa[2][i] = 0.0 + p[(i, 5)] * a52;
            pa[3][i] = 0.0 + p[(i, 0)] * a03 + p[(i, 4)] * a43;
            pa[4][i] = 0.0 + p[(i, 1)] * a14 + p[(i, 3)] * a34;
            pa[5][i] = 0.0 + p[(i, 2)] * a25;
        }
        for (j, ap) in ap.iter_mut().enumerate() {
            ap[0] = 0.0 + a30 * p[(3, j)];
            ap[2] = 0.0 + a52 * p[(5, j)];
            ap[3] = 0.0 + a03 * p[(0, j)] + a43 * p[(4, j)];
            ap[4] = 0.0 + a14 * p[(1, j)] + a34 * p[(3, j)];
            ap[5] = 0.0 + a25 * p[(2, j)];
        }
        let mut out = Matrix6::zeros();
        for j in 0..6 {
            for i in 0..6 {
                out[(i, j)] = -(pa[j][i] + ap[j][i] - pb[i] * pb[j] / r + q[(i, j)]);
            }
        }
        out
    }
}

/// The discrete-time problem data at the impulses (eq. 10b, 19b).
pub struct ImpulseProblem {
    /// Impulse input matrix B_ds.
    pub b: Matrix6x3<f64>,
    /// State weight Q_ds.
    pub q: Matrix6<f64>,
    /// Input weight R_ds.
    pub r: Matrix3<f64>,
}

impl ImpulseProblem {
    /// P(t_k⁻) from P(t_k⁺) (eq. 19b).
    pub fn jump(&self, p_plus: &Matrix6<f64>) -> Matrix6<f64> {
        let pb = p_plus * self.b;
        let k = (self.r + self.b.transpose() * pb)
            .try_inverse()
            .expect("R_ds + B_dsᵀ P B_ds is positive definite");
        self.q + p_plus - pb * k * pb.transpose()
    }

    /// Optimal impulse ν_k = −R_ds⁻¹ B_dsᵀ (P(t_k⁻) − Q_ds) e(t_k⁻) (eq. 20b, A_ds = 1), computed in
    /// the equivalent form −(R_ds + B_dsᵀ P⁺ B_ds)⁻¹ B_dsᵀ P⁺ e⁻.
    pub fn impulse(&self, p_plus: &Matrix6<f64>, e_minus: &Vector6<f64>) -> nalgebra::Vector3<f64> {
        let pb = p_plus * self.b;
        let k = (self.r + self.b.transpose() * pb)
            .try_inverse()
            .expect("R_ds + B_dsᵀ P B_ds is positive definite");
        -(k * pb.transpose() * e_minus)
    }
}

/// How eq. 19a is integrated between impulses (the jumps of eq. 19b and the stored nodes are the
/// same for both).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RiccatiMethod {
    /// Classical RK4 on eq. 19a: fourth order, explicit, so it diverges once the step exceeds
    /// about 2.8 over the fastest closed-loop rate (stiff weights).
    #[default]
    Rk4,
    /// The 3-stage Radau IIA collocation method (Hairer & Wanner's RADAU5) on eq. 19a: fifth order,
    /// L-stable and stiffly accurate, so a step far longer than the fastest closed-loop time
    /// constant stays stable and lands on the quasi-steady P(t) of the fast modes; its stage
    /// equations are solved by simplified Newton iterations with the Lyapunov-operator Jacobian.
    /// Across the fast transient after S or a jump (eq. 19b) Newton starts from the exact flow of
    /// the frozen Hamiltonian system (Davison–Maki), or the step is halved. Features of P(t)
    /// narrower than the step (stiff weights) are not resolved, only passed stably.
    Radau5,
}

/// Work of one [`RiccatiMethod::Radau5`] step in RK4 steps on the same problem (Jacobian, two
/// 21×21 factorizations, 3–5 Newton iterations): measured 11–17 on the paper 2 Sec. 4.2 design,
/// 5–7 on the paper 1 Fig. 7 design, whose B̃(t) is dearer (release build).
pub const RADAU5_STEP_COST: f64 = 17.0;

/// Extra work of [`RiccatiMethod::Radau5`] per segment between impulses, in RK4 steps: the halved
/// steps and predictor starts across the fast transient after each jump (eq. 19b) and other sharp
/// turns of P; measured ≈ 3000 on the stiff paper 1 Fig. 7 design with δa in metres (none on
/// paper 2's).
pub const RADAU5_SEGMENT_COST: f64 = 3000.0;

type Vector21 = nalgebra::SVector<f64, 21>;
type Matrix21 = SMatrix<f64, 21, 21>;

/// Radau IIA (s = 3) nodes c, the inverse A⁻¹ of its coefficient matrix and A⁻¹ = T Λ T⁻¹ with
/// Λ = diag(γ, [[α, −β], [β, α]]) (the eigenvalues of A⁻¹: γ and α ± iβ).
mod radau {
    pub const SQRT6: f64 = 2.449_489_742_783_178;
    pub const C: [f64; 3] = [(4.0 - SQRT6) / 10.0, (4.0 + SQRT6) / 10.0, 1.0];
    pub const GAMMA: f64 = 3.637_834_252_744_496;
    pub const ALPHA: f64 = 2.681_082_873_627_752;
    pub const BETA: f64 = 3.050_430_199_247_410_6;
    pub const T: [[f64; 3]; 3] = [
        [0.094_438_762_488_975_24, -0.141_255_295_020_954_2, -0.030_029_194_105_147_424],
        [0.250_213_122_965_333_3, 0.204_129_352_293_799_93, 0.382_942_112_757_261_9],
        [1.0, 1.0, 0.0],
    ];
    pub const T_INV: [[f64; 3]; 3] = [
        [4.178_718_591_551_904, 0.327_682_820_761_062_39, 0.523_376_445_499_449_5],
        [-4.178_718_591_551_904, -0.327_682_820_761_062_39, 0.476_623_554_500_550_45],
        [-0.502_872_634_945_786_9, 2.571_926_949_855_605, -0.596_039_204_828_224_9],
    ];

    /// The coefficient matrix A of the method.
    pub fn a() -> [[f64; 3]; 3] {
        let s = SQRT6;
        [
            [(88.0 - 7.0 * s) / 360.0, (296.0 - 169.0 * s) / 1800.0, (-2.0 + 3.0 * s) / 225.0],
            [(296.0 + 169.0 * s) / 1800.0, (88.0 + 7.0 * s) / 360.0, (-2.0 - 3.0 * s) / 225.0],
            [(16.0 - s) / 36.0, (16.0 + s) / 36.0, 1.0 / 9.0],
        ]
    }

    /// A⁻¹.
    pub fn a_inv() -> [[f64; 3]; 3] {
        let m = nalgebra::Matrix3::from_fn(|i, j| a()[i][j]).try_inverse().expect("A is invertible");
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }
}

/// Most Newton iterations per Radau step.
const NEWTON_ITERATIONS: usize = 40;
/// A Newton iteration contracting slower than this takes the Jacobian anew.
const SLOW_CONTRACTION: f64 = 0.5;
/// Newton stops once the estimated error of the stage values, relative to √(P_ii P_jj), is below this.
const NEWTON_TOLERANCE: f64 = 1e-13;
/// Largest scaled distance (as in [`NEWTON_TOLERANCE`]) of a Radau step started from the
/// frozen-Hamiltonian predictor to that predictor.
const PREDICTOR_TRUST: f64 = 0.5;
/// Largest Frobenius norm of the sub-step Hamiltonian whose exponential is taken directly
/// in [`ContinuousProblem::frozen_flow`]; the flow over the whole interval follows by doubling.
const SUBSTEP_NORM: f64 = 0.25;
/// A Radau step that fails is halved, to at most 2⁻⁴⁰ of itself ...
const MAX_SPLIT_DEPTH: u32 = 40;
/// ... and at most this many times in all (a step that fails everywhere gives NaN, not 2⁴⁰ steps).
const MAX_SPLITS: u32 = 200;

type Matrix12 = SMatrix<f64, 12, 12>;

/// The flow of d/dt [x; λ] = [[A, −G], [−Q, −Aᵀ]] [x; λ] over [t₀, t₁] in scattering form:
/// x(t₁) = Φ x(t₀) − Ĝ λ(t₁), λ(t₀) = Q̂ x(t₀) + Φᵀ λ(t₁), Ĝ and Q̂ symmetric positive semidefinite.
struct Scattering {
    phi: Matrix6<f64>,
    g: Matrix6<f64>,
    q: Matrix6<f64>,
}

fn sym(m: Matrix6<f64>) -> Matrix6<f64> {
    (m + m.transpose()) * 0.5
}

impl Scattering {
    /// From the forward flow Ψ = [[Ψ11, Ψ12], [Ψ21, Ψ22]] of a short interval (Ψ22 near I).
    fn from_flow(psi: &Matrix12) -> Option<Scattering> {
        let inv22 = psi.fixed_view::<6, 6>(6, 6).into_owned().try_inverse()?;
        Some(Scattering {
            phi: inv22.transpose(),
            g: sym(-(psi.fixed_view::<6, 6>(0, 6) * inv22)),
            q: sym(-(inv22 * psi.fixed_view::<6, 6>(6, 0))),
        })
    }

    /// The flow over twice the interval (structure-preserving doubling; I + Ĝ Q̂ is invertible).
    fn doubled(&self) -> Option<Scattering> {
        let lu = (Matrix6::identity() + self.g * self.q).lu();
        let w = lu.solve(&self.phi)?;
        let v = lu.solve(&self.g)?;
        Some(Scattering {
            phi: self.phi * w,
            g: sym(self.g + self.phi * v * self.phi.transpose()),
            q: sym(self.q + self.phi.transpose() * self.q * w),
        })
    }

    /// λ(t₀) = P(t₀) x(t₀) from λ(t₁) = P(t₁) x(t₁): P(t₀) = Q̂ + Φᵀ P(t₁) (I + Ĝ P(t₁))⁻¹ Φ.
    fn apply(&self, p: &Matrix6<f64>) -> Option<Matrix6<f64>> {
        let z = (Matrix6::identity() + self.g * p).lu().solve(&self.phi)?;
        Some(sym(self.q + self.phi.transpose() * p * z))
    }
}

impl ContinuousProblem<'_> {
    /// Eq. 19a in backward time s = t_f − t (dP/ds = −Ṗ) on the packed upper triangle.
    fn backward_rate(&self, b: &Vector6<f64>, p: &Vector21) -> Vector21 {
        let p = unpack(&p.data.0[0]);
        Vector21::from(pack(&-self.p_dot_with(b, &p)))
    }

    /// Jacobian of [`Self::backward_rate`] at P: the Lyapunov operator δP ↦ δP A_cl + A_clᵀ δP with
    /// A_cl = A − b R⁻¹ bᵀ P, as a 21×21 matrix on the packed upper triangle.
    fn backward_jacobian(&self, b: &Vector6<f64>, p: &Matrix6<f64>) -> Matrix21 {
        let a_cl = self.a - b * (b.transpose() * p) / self.r;
        let mut jac = Matrix21::zeros();
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                let mut e = Matrix6::zeros();
                e[(i, j)] = 1.0;
                e[(j, i)] = 1.0;
                jac.set_column(k, &Vector21::from(pack(&(e * a_cl + a_cl.transpose() * e))));
                k += 1;
            }
        }
        jac
    }

    /// P(t₁ − h) from P(t₁) = p for B_ct frozen at b: the exact flow of the frozen Hamiltonian
    /// system (Davison–Maki), built without forming e^{λh}: a sub-step's exponential in
    /// scattering form, doubled up to h. Stable and positive semidefinite at any h; first order in
    /// h where b(t) varies, so only the start of a stiff Radau step that Newton cannot find alone.
    fn frozen_flow(&self, b: &Vector6<f64>, h: f64, p: &Matrix6<f64>) -> Option<Matrix6<f64>> {
        let ham = self.hamiltonian(b);
        let norm = ham.norm() * h;
        if !norm.is_finite() {
            return None;
        }
        let doublings = if norm > SUBSTEP_NORM { (norm / SUBSTEP_NORM).log2().ceil() as i32 } else { 0 };
        let mut flow = Scattering::from_flow(&(ham * (h * 0.5f64.powi(doublings))).exp())?;
        for _ in 0..doublings {
            flow = flow.doubled()?;
        }
        flow.apply(p)
    }

    /// The Hamiltonian matrix [[A, −b R⁻¹ bᵀ], [−Q, −Aᵀ]] of eq. 19a for a given B_ct.
    fn hamiltonian(&self, b: &Vector6<f64>) -> Matrix12 {
        let mut h = Matrix12::zeros();
        h.fixed_view_mut::<6, 6>(0, 0).copy_from(&self.a);
        h.fixed_view_mut::<6, 6>(0, 6).copy_from(&(-(b * b.transpose()) / self.r));
        h.fixed_view_mut::<6, 6>(6, 0).copy_from(&(-self.q));
        h.fixed_view_mut::<6, 6>(6, 6).copy_from(&(-self.a.transpose()));
        h
    }

    /// P(t₁ − h) = `next` from P(t₁) = p is within what any solution of eq. 19a can be: 0 ⪯ P(t₁ − h)
    /// ⪯ the cost-to-go without control, whose trace is at most e^{2‖A‖h} (tr P(t₁) + h tr Q)
    /// (diagonal and trace checked, with a margin for rounding and truncation).
    fn plausible(&self, next: &Matrix6<f64>, p: &Matrix6<f64>, h: f64) -> bool {
        let bound = (2.0 * self.a.norm() * h).exp() * (p.trace().max(0.0) + h * self.q.trace());
        next.trace() <= 1.01 * bound && next.diagonal().iter().all(|&x| x >= -1e-9 * bound)
    }

    /// One [`RiccatiMethod::Radau5`] step: P(t₁ − h) from P(t₁) = p, NaN if it fails.
    fn radau5_step(&self, t1: f64, h: f64, p: &Matrix6<f64>) -> Matrix6<f64> {
        let mut budget = MAX_SPLITS;
        self.radau5_split(t1, h, p, 0, &mut budget).unwrap_or_else(|| Matrix6::repeat(f64::NAN))
    }

    /// A Radau step. Newton starts from Z = 0 and must contract (θ ≤ 1/2) with the Jacobian at
    /// P(t₁), so it stays near P(t₁) and cannot reach another root of the quadratic stage
    /// equations. Where it does not (a step across the fast transient after P(t_f) = S or a jump,
    /// or where the quasi-steady P turns quickly), it starts again from the frozen-Hamiltonian
    /// flow at the three stage times, retaking the Jacobian as needed, and must land near that
    /// flow; else the step is done as two halves, recursively.
    fn radau5_split(
        &self,
        t1: f64,
        h: f64,
        p: &Matrix6<f64>,
        depth: u32,
        budget: &mut u32,
    ) -> Option<Matrix6<f64>> {
        if !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let b: [Vector6<f64>; 3] = std::array::from_fn(|j| (self.b)(t1 - radau::C[j] * h));
        let y0 = Vector21::from(pack(p));
        if let Some(next) =
            self.radau5_newton(&b, h, p, [Vector21::zeros(); 3], false).filter(|y| self.plausible(y, p, h))
        {
            return Some(next);
        }
        let predicted: Option<Vec<Matrix6<f64>>> =
            radau::C.iter().map(|&c| self.frozen_flow(&(self.b)(t1 - 0.5 * c * h), c * h, p)).collect();
        if let Some(predicted) = predicted {
            let z = std::array::from_fn(|j| Vector21::from(pack(&predicted[j])) - y0);
            if let Some(next) = self.radau5_newton(&b, h, p, z, true)
                && self.plausible(&next, p, h)
                && scaled_distance(&next, &predicted[2]) <= PREDICTOR_TRUST
            {
                return Some(next);
            }
        }
        if depth >= MAX_SPLIT_DEPTH || *budget == 0 {
            return None;
        }
        *budget -= 1;
        let mid = self.radau5_split(t1, 0.5 * h, p, depth + 1, budget)?;
        self.radau5_split(t1 - 0.5 * h, 0.5 * h, &mid, depth + 1, budget)
    }

    /// Solves the Radau IIA stage equations Z = h (A ⊗ I) F(y₀ + Z) from `z` by simplified Newton
    /// in the eigenbasis of A⁻¹ (one real and one complex 21×21 system), with the Jacobian at y₀,
    /// taken anew at the last stage value when the iteration contracts slowly if `refresh`
    /// (otherwise that is a failure); y₀ + Z₃ is P at the step's end.
    fn radau5_newton(
        &self,
        b: &[Vector6<f64>; 3],
        h: f64,
        p: &Matrix6<f64>,
        mut z: [Vector21; 3],
        refresh: bool,
    ) -> Option<Matrix6<f64>> {
        use nalgebra::Complex;
        let (a_inv, t, t_inv) = (radau::a_inv(), radau::T, radau::T_INV);
        let factor = |at: &Matrix6<f64>| {
            let jac = self.backward_jacobian(&b[2], at);
            let shift = Complex::new(radau::ALPHA / h, radau::BETA / h);
            (
                (Matrix21::identity() * (radau::GAMMA / h) - jac).lu(),
                (SMatrix::<Complex<f64>, 21, 21>::identity() * shift - jac.map(|x| Complex::new(x, 0.0)))
                    .lu(),
            )
        };
        let y0 = Vector21::from(pack(p));
        let (mut lu_real, mut lu_complex) = factor(p);
        let mut last: Option<f64> = None;
        for _ in 0..NEWTON_ITERATIONS {
            let f: [Vector21; 3] = std::array::from_fn(|j| self.backward_rate(&b[j], &(y0 + z[j])));
            let g: [Vector21; 3] = std::array::from_fn(|j| {
                (z[0] * a_inv[j][0] + z[1] * a_inv[j][1] + z[2] * a_inv[j][2]) / h - f[j]
            });
            let gt: [Vector21; 3] =
                std::array::from_fn(|i| g[0] * t_inv[i][0] + g[1] * t_inv[i][1] + g[2] * t_inv[i][2]);
            let dw1 = lu_real.solve(&-gt[0])?;
            let u = lu_complex.solve(&gt[1].zip_map(&gt[2], |re, im| -Complex::new(re, im)))?;
            let dw = [dw1, u.map(|c| c.re), u.map(|c| c.im)];
            let dz: [Vector21; 3] =
                std::array::from_fn(|i| dw[0] * t[i][0] + dw[1] * t[i][1] + dw[2] * t[i][2]);
            for j in 0..3 {
                z[j] += dz[j];
            }
            let y = unpack(&(y0 + z[2]).data.0[0]);
            let size = scaled_max(&dz, &y, p);
            if !size.is_finite() {
                return None;
            }
            // Contraction θ of the iteration; the remaining error is about θ/(1 − θ)·‖ΔZ‖.
            let theta = last.map_or(0.5, |prev| if prev > 0.0 { size / prev } else { 0.0 });
            if size == 0.0 || (theta < 1.0 && theta / (1.0 - theta) * size <= NEWTON_TOLERANCE) {
                return Some(y);
            }
            if last.is_some() && theta > SLOW_CONTRACTION {
                if !refresh {
                    return None;
                }
                (lu_real, lu_complex) = factor(&y);
                last = None;
            } else {
                last = Some(size);
            }
        }
        None
    }
}

/// Scale of entry (i, j) of P: √(d_i d_j) with d_i the larger |P_ii| of two matrices (entries of P
/// with δa in metres and angles in radians differ by many decades), 1 where both vanish.
fn entry_scales(y: &Matrix6<f64>, p: &Matrix6<f64>) -> Packed {
    let d: [f64; 6] = std::array::from_fn(|i| y[(i, i)].abs().max(p[(i, i)].abs()));
    let mut out = [1.0; 21];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            let s = (d[i] * d[j]).sqrt();
            if s > 0.0 {
                out[k] = s;
            }
            k += 1;
        }
    }
    out
}

/// max over the stages and entries of |ΔZ_ij| / √(d_i d_j) ([`entry_scales`] of y and p).
fn scaled_max(dz: &[Vector21; 3], y: &Matrix6<f64>, p: &Matrix6<f64>) -> f64 {
    let scales = entry_scales(y, p);
    dz.iter().flat_map(|s| s.iter().zip(&scales).map(|(x, sc)| x.abs() / sc)).fold(0.0, max_nan)
}

/// max over the entries of |X_ij − Y_ij| / √(d_i d_j) ([`entry_scales`] of x and y).
fn scaled_distance(x: &Matrix6<f64>, y: &Matrix6<f64>) -> f64 {
    let (px, py) = (pack(x), pack(y));
    let scales = entry_scales(x, y);
    (0..21).map(|k| (px[k] - py[k]).abs() / scales[k]).fold(0.0, max_nan)
}

/// The larger of a and b, NaN if either is.
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// P(t) on [0, t_f] between impulses, sampled on a uniform grid per segment.
struct Segment {
    t0: f64,
    h: f64,
    p: Vec<Packed>,
    p_dot: Vec<Packed>,
}

/// Which side of an impulse time a lookup wants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// P(t⁻): before the jump.
    Before,
    /// P(t⁺): after the jump.
    After,
}

/// The stored hybrid Riccati solution.
pub struct HybridRiccati {
    segments: Vec<Segment>,
    p0_minus: Option<Packed>,
    t_f: f64,
    /// The segment of the last lookup: a law asks at times that advance, mostly in the same
    /// segment, so it is tried first (a cache: the segment found is the same).
    last_segment: Cell<usize>,
}

impl HybridRiccati {
    /// Solves eq. 19a backward from P(t_f) = S with `method` of maximum step `h`, applying eq. 19b
    /// (with the impulse problem `imp(t_k)`, whose B_ds may vary with t_k) at each impulse time in
    /// (0, t_f) ∪ {0}, and stores every `store_every`-th node with its Ṗ from eq. 19a (the Hermite
    /// interpolation error, (λh)⁴/384, is far below RK4's, so the storage grid can be coarser).
    /// `impulses` must be sorted.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        method: RiccatiMethod,
        cont: &ContinuousProblem,
        imp: &dyn Fn(f64) -> ImpulseProblem,
        s: &Matrix6<f64>,
        impulses: &[f64],
        t_f: f64,
        h: f64,
        store_every: usize,
    ) -> HybridRiccati {
        let mut bounds: Vec<f64> = impulses.iter().copied().filter(|&t| t > 0.0 && t < t_f).collect();
        bounds.insert(0, 0.0);
        bounds.push(t_f);
        let mut p = *s;
        let rate = PreparedRate::new(cont);
        let mut segments = Vec::with_capacity(bounds.len() - 1);
        for w in bounds.windows(2).rev() {
            let (ta, tb) = (w[0], w[1]);
            let m = store_every.max(1);
            let n = ((tb - ta) / (h * m as f64)).ceil().max(1.0) as usize;
            let hs = (tb - ta) / n as f64;
            // B_ct at the end of the last RK4 step: the next step starts there and the node's Ṗ
            // is taken there (the same time but for the rounding of t), so B_ct is evaluated
            // twice per step instead of three times and once more per node.
            let mut b_end = (cont.b)(tb);
            let mut nodes = vec![pack(&p); n + 1];
            let mut rates = vec![pack(&rate.p_dot(&b_end, &p)); n + 1];
            let d = -hs / m as f64;
            for k in (0..n).rev() {
                for j in 0..m {
                    let t = ta + (k + 1) as f64 * hs + j as f64 * d;
                    match method {
                        RiccatiMethod::Rk4 => {
                            // B_ct at the three distinct stage times, each evaluated once.
                            let (b0, bm, b1) = (b_end, (cont.b)(t + 0.5 * d), (cont.b)(t + d));
                            b_end = b1;
                            let k1 = rate.p_dot(&b0, &p);
                            let k2 = rate.p_dot(&bm, &(p + k1 * (0.5 * d)));
                            let k3 = rate.p_dot(&bm, &(p + k2 * (0.5 * d)));
                            let k4 = rate.p_dot(&b1, &(p + k3 * d));
                            p += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (d / 6.0);
                            p = (p + p.transpose()) * 0.5;
                        }
                        RiccatiMethod::Radau5 => p = cont.radau5_step(t, -d, &p),
                    }
                }
                if method == RiccatiMethod::Radau5 {
                    b_end = (cont.b)(ta + k as f64 * hs);
                }
                nodes[k] = pack(&p);
                rates[k] = pack(&rate.p_dot(&b_end, &p));
            }
            segments.push(Segment { t0: ta, h: hs, p: nodes, p_dot: rates });
            if ta > 0.0 {
                p = imp(ta).jump(&p);
            }
        }
        segments.reverse();
        let p0_minus = impulses.contains(&0.0).then(|| pack(&imp(0.0).jump(&p)));
        HybridRiccati { segments, p0_minus, t_f, last_segment: Cell::new(0) }
    }

    /// P at time t (cubic Hermite between nodes); at an impulse time, `side` picks P(t⁻) or P(t⁺).
    pub fn p(&self, t: f64, side: Side) -> Matrix6<f64> {
        unpack(&self.packed(t, side, &ALL_ENTRIES))
    }

    /// Bᵀ P(t) for an input B = [0; f] that drives the velocity only, as B_ct does (eq. 10a):
    /// the row f₀ P₃. + f₁ P₄. + f₂ P₅. of eq. 20a. Only the 18 entries of the rows 3–5 are
    /// interpolated (15 distinct entries), by the same Hermite weights, segment and side as [`HybridRiccati::p`], so
    /// it equals `[0; f]ᵀ p(t, side)` but for the order of the additions.
    pub fn lower_rows_times(&self, t: f64, side: Side, f: &[f64; 3]) -> [f64; 6] {
        let p = self.packed(t, side, &VELOCITY_ROW_ENTRIES);
        let mut g = [0.0; 6];
        for (c, g) in g.iter_mut().enumerate() {
            *g = f[0] * p[packed_index(3, c)] + f[1] * p[packed_index(4, c)] + f[2] * p[packed_index(5, c)];
        }
        g
    }

    /// The packed P at time t on `side`; only the `entries` are interpolated (the others are left
    /// 0 between nodes). The segment, node and Hermite weights are found once, and h10·h and
    /// h11·h are formed once for all entries (the products the per-entry sums of
    /// [`HybridRiccati::packed_reference`] take first, so the same bits).
    fn packed<const N: usize>(&self, t: f64, side: Side, entries: &[usize; N]) -> Packed {
        if t <= 0.0
            && side == Side::Before
            && let Some(p) = &self.p0_minus
        {
            return *p;
        }
        let (s, k, [h00, h10, h01, h11]) = self.hermite(t, side);
        let (w10, w11) = (h10 * s.h, h11 * s.h);
        let (p0, d0, p1, d1) = (&s.p[k], &s.p_dot[k], &s.p[k + 1], &s.p_dot[k + 1]);
        let mut out = [0.0; 21];
        for &j in entries {
            out[j] = h00 * p0[j] + w10 * d0[j] + h01 * p1[j] + w11 * d1[j];
        }
        out
    }

    /// The last segment whose t0 ≤ t (the first when none is): the last lookup's, or the one
    /// after it, when that holds t; else the binary search.
    fn segment_of(&self, t: f64) -> usize {
        let segs = &self.segments;
        let holds =
            |i: usize| segs.get(i).is_some_and(|s| s.t0 <= t) && segs.get(i + 1).is_none_or(|s| s.t0 > t);
        let last = self.last_segment.get();
        let i = if holds(last) {
            last
        } else if holds(last + 1) {
            last + 1
        } else {
            segs.partition_point(|s| s.t0 <= t).saturating_sub(1)
        };
        self.last_segment.set(i);
        i
    }

    /// The segment, node k and cubic Hermite weights (h00, h10, h01, h11) of P at t on `side`.
    fn hermite(&self, t: f64, side: Side) -> (&Segment, usize, [f64; 4]) {
        let t = t.clamp(0.0, self.t_f);
        // The segment whose [t0, t1) holds t; at a boundary Before means the earlier segment.
        let mut i = self.segment_of(t);
        if side == Side::Before && i > 0 && t == self.segments[i].t0 {
            i -= 1;
        }
        let s = &self.segments[i];
        let x = ((t - s.t0) / s.h).clamp(0.0, (s.p.len() - 1) as f64);
        // x ≥ 0: truncation is floor, without the libm call floor is on baseline x86-64.
        let k = (x as usize).min(s.p.len() - 2);
        let u = x - k as f64;
        let w = [
            (1.0 + 2.0 * u) * (1.0 - u) * (1.0 - u),
            u * (1.0 - u) * (1.0 - u),
            u * u * (3.0 - 2.0 * u),
            u * u * (u - 1.0),
        ];
        (s, k, w)
    }

    /// [`HybridRiccati::packed`] as it was first written (the weights times h inside every
    /// entry's sum): the reference the hoisted form is checked against.
    #[cfg(test)]
    fn packed_reference(&self, t: f64, side: Side, entries: &[usize]) -> Packed {
        if t <= 0.0
            && side == Side::Before
            && let Some(p) = &self.p0_minus
        {
            return *p;
        }
        let (s, k, [h00, h10, h01, h11]) = self.hermite(t, side);
        let mut out = [0.0; 21];
        for &j in entries {
            out[j] = h00 * s.p[k][j]
                + h10 * s.h * s.p_dot[k][j]
                + h01 * s.p[k + 1][j]
                + h11 * s.h * s.p_dot[k + 1][j];
        }
        out
    }

    /// Bytes held by the stored solution.
    pub fn memory_bytes(&self) -> usize {
        self.segments
            .iter()
            .map(|s| (s.p.len() + s.p_dot.len()) * std::mem::size_of::<Packed>())
            .sum::<usize>()
            + std::mem::size_of::<Self>()
            + self.segments.len() * std::mem::size_of::<Segment>()
    }

    /// Every stored P and Ṗ is finite (the backward pass did not diverge).
    pub fn is_finite(&self) -> bool {
        let finite = |v: &Vec<Packed>| v.iter().flatten().all(|x| x.is_finite());
        self.segments.iter().all(|s| finite(&s.p) && finite(&s.p_dot))
            && self.p0_minus.is_none_or(|p| p.iter().all(|x| x.is_finite()))
    }

    /// The work of [`HybridRiccati::solve`] for a horizon `t_f` cut into `segments` by impulses,
    /// known before it runs, in RK4 steps (each segment takes at least one stored interval of
    /// `store_every` steps; a Radau step counts [`RADAU5_STEP_COST`], each segment
    /// [`RADAU5_SEGMENT_COST`] more, an estimate, not a bound), and the stored nodes (the same for
    /// both methods).
    pub fn cost(method: RiccatiMethod, t_f: f64, h: f64, store_every: usize, segments: usize) -> (f64, f64) {
        let m = store_every.max(1) as f64;
        let intervals = t_f / (h * m) + segments as f64;
        let nodes = intervals + 2.0 * segments as f64;
        match method {
            RiccatiMethod::Rk4 => (intervals * m, nodes),
            RiccatiMethod::Radau5 => {
                (intervals * m * RADAU5_STEP_COST + segments as f64 * RADAU5_SEGMENT_COST, nodes)
            }
        }
    }

    /// Number of stored nodes.
    pub fn nodes(&self) -> usize {
        self.segments.iter().map(|s| s.p.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::astro::constants::MU_EARTH;
    use crate::astro::kepler::InitialElements;
    use crate::astro::magnetic_field::DipoleParams;
    use crate::control::care;
    use crate::control::linear_model::{CartesianModel, KeplerOrbit, b_ds};
    use nalgebra::DMatrix;

    /// Paper 2, Sec. 4.2: elliptic orbit, S = blockdiag(1e6·1, 1e6·1), Q = blockdiag(1e2·1, 1e5·1),
    /// R_ct = 1e10, R_ds = 1e10·1 (the design of tests/control.rs); and its period.
    fn paper2() -> (CartesianModel, f64) {
        let orbit = KeplerOrbit {
            mu: MU_EARTH,
            el: InitialElements {
                a: 7.092e6,
                e: 0.1,
                i: 0.0,
                raan: std::f64::consts::FRAC_PI_4,
                argp: std::f64::consts::FRAC_PI_4,
                m0: 0.0,
            },
        };
        (CartesianModel::new(orbit, DipoleParams::default()), orbit.period())
    }

    fn block(pos: f64, vel: f64) -> Matrix6<f64> {
        Matrix6::from_diagonal(&Vector6::new(pos, pos, pos, vel, vel, vel))
    }

    fn paper2_impulse(_: f64) -> ImpulseProblem {
        ImpulseProblem { b: b_ds(), q: block(1e2, 1e5), r: Matrix3::identity() * 1e10 }
    }

    /// The paper 2 problem over one orbit with `per_orbit` impulses from t = 0, every node stored.
    fn solve_paper2(method: RiccatiMethod, per_orbit: usize, h: f64) -> (HybridRiccati, Vec<f64>) {
        let (model, period) = paper2();
        let b = |t: f64| model.b_ct(t);
        let cont = ContinuousProblem { a: model.a_ct(), b: &b, q: block(1e2, 1e5), r: 1e10 };
        let impulses = crate::control::schedule::impulse_times(per_orbit, 0.0, period, period);
        let s = block(1e6, 1e6);
        (HybridRiccati::solve(method, &cont, &paper2_impulse, &s, &impulses, period, h, 1), impulses)
    }

    /// A step giving exactly `n` steps over the orbit (the solver takes ⌈T/h⌉), so grids nest.
    fn step_for(n: usize) -> f64 {
        paper2().1 / n as f64 * (1.0 + 1e-12)
    }

    /// The node times of an `n`-step grid over the orbit.
    fn nodes(n: usize) -> impl Iterator<Item = f64> {
        let period = paper2().1;
        (0..=n).map(move |k| k as f64 * period / n as f64)
    }

    fn rel(x: &Matrix6<f64>, y: &Matrix6<f64>) -> f64 {
        (x - y).norm() / y.norm()
    }

    /// Largest relative difference of P(t⁺) over `times`.
    fn worst(p1: &HybridRiccati, p2: &HybridRiccati, times: impl Iterator<Item = f64>) -> f64 {
        times.map(|t| rel(&p1.p(t, Side::After), &p2.p(t, Side::After))).fold(0.0, f64::max)
    }

    /// The constants are those of 3-stage Radau IIA: stage order 3 (collocation conditions
    /// Σ_j a_ij c_j^{k−1} = c_i^k / k, k = 1..3), c₃ = 1 (stiffly accurate), and
    /// T⁻¹ A⁻¹ T = [[γ, 0, 0], [0, α, −β], [0, β, α]].
    #[test]
    fn radau_constants() {
        let (a, c) = (radau::a(), radau::C);
        for i in 0..3 {
            for k in 1..=3 {
                let lhs: f64 = (0..3).map(|j| a[i][j] * c[j].powi(k - 1)).sum();
                assert!((lhs - c[i].powi(k) / k as f64).abs() < 1e-15, "collocation i = {i}, k = {k}");
            }
        }
        assert_eq!(c[2], 1.0);
        let m = |x: [[f64; 3]; 3]| Matrix3::from_fn(|i, j| x[i][j]);
        let (t, t_inv, a_inv) = (m(radau::T), m(radau::T_INV), m(radau::a_inv()));
        #[rustfmt::skip]
        let lambda = Matrix3::new(
            radau::GAMMA, 0.0, 0.0,
            0.0, radau::ALPHA, -radau::BETA,
            0.0, radau::BETA, radau::ALPHA,
        );
        assert!((t * t_inv - Matrix3::identity()).norm() < 1e-15);
        assert!((t_inv * a_inv * t - lambda).norm() < 1e-14, "{}", t_inv * a_inv * t - lambda);
    }

    /// Non-stiff (paper 2 Sec. 4.2, one orbit, no impulse): Radau IIA at ≈ 10 s steps agrees with
    /// RK4 at ≈ 1 s steps at the common nodes. The tolerance comes from the orders: a method of
    /// order p differs from itself at h/2 by (1 − 2⁻ᵖ) of its error at h, so its error is at most
    /// that difference × 2ᵖ/(2ᵖ − 1) (asymptotically), and the two methods agree within the sum
    /// (with a factor 1.5 for the asymptotic estimate).
    #[test]
    fn radau_agrees_with_rk4_on_the_paper2_design() {
        let n = 600;
        let solve = |m, k| solve_paper2(m, 0, step_for(k)).0;
        let (rk4, rk4_half) = (solve(RiccatiMethod::Rk4, 10 * n), solve(RiccatiMethod::Rk4, 20 * n));
        let (radau, radau_half) = (solve(RiccatiMethod::Radau5, n), solve(RiccatiMethod::Radau5, 2 * n));
        let e_rk4 = worst(&rk4, &rk4_half, nodes(n)) * 16.0 / 15.0;
        let e_radau = worst(&radau, &radau_half, nodes(n)) * 32.0 / 31.0;
        let diff = worst(&radau, &rk4, nodes(n));
        println!("error bounds RK4 (1 s) {e_rk4:.3e}, Radau (10 s) {e_radau:.3e}; they differ by {diff:.3e}");
        assert!(diff <= 1.5 * (e_rk4 + e_radau), "{diff:e} vs {:e}", e_rk4 + e_radau);
        assert!(diff < 1e-6, "{diff:e}");
    }

    /// Radau IIA is of order 5 on the time-varying paper 2 problem: halving a ≈ 40 s step divides
    /// the error at the nodes (against RK4 at ≈ 0.25 s) by about 2⁵ = 32.
    #[test]
    fn radau_is_fifth_order() {
        let reference = solve_paper2(RiccatiMethod::Rk4, 0, step_for(24_000)).0;
        let errors: Vec<f64> = [150, 300, 600]
            .iter()
            .map(|&n| worst(&solve_paper2(RiccatiMethod::Radau5, 0, step_for(n)).0, &reference, nodes(n)))
            .collect();
        println!("errors at 40, 20, 10 s: {errors:?}");
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (24.0..=42.0).contains(&ratio),
                "halving the step divided the error by {ratio}, not ≈ 32"
            );
        }
    }

    /// A time-invariant stiff problem (A stable, one input into six states, Q = 1e4·1, R = 1e-2):
    /// with 0.5 s steps, over a thousand times the fastest closed-loop time constant, Radau IIA
    /// runs P(t) backward from S = 0 to the stabilizing CARE solution (care.rs), and RK4 at the
    /// same step diverges.
    #[test]
    fn stiff_problem_converges_to_the_care_solution() {
        let a = Matrix6::from_fn(|i, j| match j as i64 - i as i64 {
            0 => -0.2 * (i + 1) as f64,
            1 => 0.05,
            _ => 0.0,
        });
        let b_vec = Vector6::repeat(1.0);
        let b = |_: f64| b_vec;
        let (q, r) = (Matrix6::identity() * 1e4, 1e-2);
        let cont = ContinuousProblem { a, b: &b, q, r };
        let to_d = |m: &Matrix6<f64>| DMatrix::from_column_slice(6, 6, m.as_slice());
        let p_care = care::solve_care(&to_d(&a), &to_d(&(b_vec * b_vec.transpose() / r)), &to_d(&q)).unwrap();
        let p_care = Matrix6::from_column_slice(p_care.as_slice());
        let closed = a - b_vec * (b_vec.transpose() * p_care) / r;
        let peak = closed.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max);
        let (h, t_f) = (0.5, 200.0);
        assert!(peak * h > 1000.0, "peak rate {peak:e}: the problem is not stiff at h = {h}");
        let none = |_: f64| -> ImpulseProblem { unreachable!("no impulses") };
        let solve = |m| HybridRiccati::solve(m, &cont, &none, &Matrix6::zeros(), &[], t_f, h, 1);
        let err = rel(&solve(RiccatiMethod::Radau5).p(0.0, Side::After), &p_care);
        println!("peak closed-loop rate {peak:.3e} 1/s; Radau P(0) vs CARE {err:.3e}");
        assert!(err < 1e-10, "Radau P(0) vs CARE: {err:e}");
        let rk4 = solve(RiccatiMethod::Rk4);
        assert!(!rk4.is_finite() || rel(&rk4.p(0.0, Side::After), &p_care) > 1.0, "RK4 did not diverge");
    }

    /// The jumps of eq. 19b are applied as with RK4 (paper 2 Sec. 4.2, 4 impulses per orbit from
    /// t = 0): at every impulse time P(t_k⁻) is the eq. 19b jump of P(t_k⁺) to rounding, and both
    /// sides agree with RK4 at a ten times finer step within the two methods' errors, bounded by
    /// step halving as in `radau_agrees_with_rk4_on_the_paper2_design`.
    #[test]
    fn jumps_are_those_of_eq_19b() {
        let solve = |m, h| solve_paper2(m, 4, h).0;
        let (radau, radau_half) = (solve(RiccatiMethod::Radau5, 10.0), solve(RiccatiMethod::Radau5, 5.0));
        let (rk4, rk4_half) = (solve(RiccatiMethod::Rk4, 1.0), solve(RiccatiMethod::Rk4, 0.5));
        let impulses = solve_paper2(RiccatiMethod::Rk4, 4, 1e3).1;
        assert_eq!(impulses.len(), 4);
        assert_eq!(impulses[0], 0.0);
        let sides = |r: &HybridRiccati, t: f64| [r.p(t, Side::Before), r.p(t, Side::After)];
        let (mut diff, mut e_radau, mut e_rk4) = (0.0f64, 0.0f64, 0.0f64);
        for &t in &impulses {
            let [before, after] = sides(&radau, t);
            assert!(
                rel(&before, &paper2_impulse(t).jump(&after)) <= 1e-14,
                "t = {t}: P(t⁻) is not eq. 19b of P(t⁺)"
            );
            for k in 0..2 {
                diff = diff.max(rel(&sides(&radau, t)[k], &sides(&rk4, t)[k]));
                e_radau = e_radau.max(rel(&sides(&radau, t)[k], &sides(&radau_half, t)[k]) * 32.0 / 31.0);
                e_rk4 = e_rk4.max(rel(&sides(&rk4, t)[k], &sides(&rk4_half, t)[k]) * 16.0 / 15.0);
            }
        }
        println!(
            "at the impulses Radau (10 s) vs RK4 (1 s): {diff:.3e}; error bounds {e_radau:.3e}, {e_rk4:.3e}"
        );
        assert!(diff <= 1.5 * (e_radau + e_rk4), "{diff:e}");
        assert!(diff < 1e-6, "{diff:e}");
    }

    /// [`HybridRiccati::lower_rows_times`] is the velocity rows of P(t) times f, [0; f]ᵀ P(t): at
    /// nodes, between them and at the impulse times on both sides (paper 2, 4 impulses per orbit),
    /// to rounding; and the packed index is that of `pack`.
    #[test]
    fn lower_rows_times_is_b_transpose_p() {
        let (r, impulses) = solve_paper2(RiccatiMethod::Rk4, 4, 1.0);
        let f = [0.3, -1.7, 0.9];
        let b = Vector6::new(0.0, 0.0, 0.0, f[0], f[1], f[2]);
        let mut times: Vec<f64> = (0..500).map(|k| k as f64 * 11.93).collect();
        times.extend(&impulses);
        for t in times {
            for side in [Side::Before, Side::After] {
                let (g, p) = (r.lower_rows_times(t, side, &f), r.p(t, side));
                let direct = b.transpose() * p;
                let err = (0..6).map(|c| (g[c] - direct[c]).abs()).fold(0.0, f64::max);
                assert!(err <= 1e-15 * direct.norm(), "t = {t} ({side:?}): {err:e}");
            }
        }
        let m = Matrix6::from_fn(|i, j| (i * 6 + j) as f64 + (j * 6 + i) as f64);
        let packed = pack(&m);
        for i in 0..6 {
            for j in 0..6 {
                assert_eq!(packed[packed_index(i, j)], m[(i, j)]);
            }
        }
    }

    /// The segment lookup with the last one kept is the binary search's, for times that advance
    /// step by step across every impulse, jump back and forth, and lie outside the window.
    #[test]
    fn kept_segment_equals_the_search() {
        let (r, impulses) = solve_paper2(RiccatiMethod::Rk4, 4, 1.0);
        let search = |t: f64| r.segments.partition_point(|s| s.t0 <= t).saturating_sub(1);
        let mut times: Vec<f64> = (0..6000).map(|k| k as f64 * 9.7).collect();
        times.extend(impulses.iter().flat_map(|&t| [t, t.next_down(), t.next_up()]));
        times.extend((0..500).map(|k| ((k * 7919) % 5000) as f64 * 11.3));
        times.extend([-1.0, 0.0, r.t_f, r.t_f + 5.0]);
        for t in times {
            assert_eq!(r.segment_of(t), search(t), "t = {t}");
        }
    }

    /// The hoisted interpolation gives the first form's bits, for all entries and the velocity
    /// rows, on both sides, over the window, at the impulse times and past its ends.
    #[test]
    fn hoisted_interpolation_gives_the_reference_bits() {
        let (r, impulses) = solve_paper2(RiccatiMethod::Rk4, 4, 1.0);
        let mut times: Vec<f64> = (0..5000).map(|k| k as f64 * 2.3719 - 10.0).collect();
        times.extend(&impulses);
        times.extend(impulses.iter().map(|t| t + 1e-7));
        for t in times {
            for side in [Side::Before, Side::After] {
                let (a, b) = (r.packed(t, side, &ALL_ENTRIES), r.packed_reference(t, side, &ALL_ENTRIES));
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t} ({side:?})");
                let (a, b) = (
                    r.packed(t, side, &VELOCITY_ROW_ENTRIES),
                    r.packed_reference(t, side, &VELOCITY_ROW_ENTRIES),
                );
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t} ({side:?})");
            }
        }
    }

    /// The prepared rate of eq. 19a gives [`ContinuousProblem::p_dot_with`]'s bits: for the
    /// paper 2 A_ct and weights with symmetric and general P over several decades, for a dense
    /// random A, and for a non-finite P (the fallback).
    #[test]
    fn prepared_rate_gives_the_reference_bits() {
        let (model, _) = paper2();
        let mut seed = 99u64;
        let mut r = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let b0 = |_: f64| Vector6::zeros();
        for dense in [false, true] {
            let a = if dense { Matrix6::from_fn(|_, _| r()) } else { model.a_ct() };
            let cont = ContinuousProblem { a, b: &b0, q: block(1e2, 1e5), r: 1e10 };
            let rate = PreparedRate::new(&cont);
            for k in 0..5000 {
                let scale = 10f64.powf(8.0 * r() + 4.0);
                let mut p = Matrix6::from_fn(|_, _| r() * scale);
                if k % 2 == 0 {
                    p = (p + p.transpose()) * 0.5;
                }
                let b = Vector6::new(0.0, 0.0, 0.0, r() * 1e-5, r() * 1e-5, r() * 1e-5);
                let (got, want) = (rate.p_dot(&b, &p), cont.p_dot_with(&b, &p));
                assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "dense {dense}, k {k}");
            }
            let mut p = block(1.0, 2.0);
            p[(1, 4)] = f64::INFINITY;
            let b = Vector6::new(0.0, 0.0, 0.0, 1e-6, 0.0, 0.0);
            let (got, want) = (rate.p_dot(&b, &p), cont.p_dot_with(&b, &p));
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits));
        }
    }
}
