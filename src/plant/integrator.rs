//! Integrators that advance the formation across one communication step [t, t + H].
//!
//! - Fixed-step classical RK4 (paper 2, Sec. 4.1, h = 0.1 s): H is cut into ⌈H/h⌉ equal substeps,
//!   so the step lands exactly on the communication point whatever H is.
//! - Adaptive DOP853 (Hairer's Dormand–Prince 8(5,3), from the `ode_solvers` crate): an
//!   eighth-order embedded pair with error control, the standard choice for smooth orbital
//!   motion at tight tolerances; it clips its last step to land exactly on t + H.
//!   `ode_solvers` 0.6.2 evaluates its 12th stage at t instead of t + h (its c12 is 0, Hairer's
//!   is 1), which is wrong for time-dependent right-hand sides such as the rotating field; we
//!   therefore integrate the autonomous system [x; t] with ṫ = 1, for which the stage times
//!   are never used.

use super::dynamics::{EarthRotation, Field, FieldModel, Forces, Orientation, Parts, State};
use nalgebra::{SVector, Vector3};
use ode_solvers::dop_shared::{OutputType, System};
use ode_solvers::dop853::Dop853;

/// Integration method and its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Fixed-step RK4 with maximum step h [s].
    Rk4 { step: f64 },
    /// Adaptive DOP853 with relative and absolute tolerances (absolute in m and m/s).
    Dop853 { rel_tol: f64, abs_tol: f64 },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk4 { step: 0.1 }
    }
}

/// One classical RK4 step of length h.
pub fn rk4_step(forces: &Forces, q_m: f64, t: f64, x: &State, h: f64) -> State {
    rk4_step_parts(forces, q_m, t, &Parts::of(x), h, &forces.field.orientation(t), None).0.state()
}

/// One classical RK4 step of length h over the state's parts, from the field orientation `start`
/// at t (the caller's, e.g. the previous step's end) and, when the caller has it, the field at the
/// deputy there (`b_start`, e.g. the plant's outputs'); returns the new parts and the orientation at
/// t + h, which the next step starting at that same time value reuses. The same operations as on
/// 12-vectors, so the same bits; the Earth rotation's sin/cos is taken twice per step (t + h/2,
/// t + h) instead of three times.
pub fn rk4_step_parts(
    forces: &Forces,
    q_m: f64,
    t: f64,
    x: &Parts,
    h: f64,
    start: &Orientation,
    b_start: Option<Vector3<f64>>,
) -> (Parts, Orientation) {
    let mid = forces.field.orientation(t + 0.5 * h);
    let end = forces.field.orientation(t + h);
    let k1 = match b_start {
        Some(b) => forces.parts_derivative_in_field(start, q_m, x, Some(b)).0,
        None => forces.parts_derivative_at(start, q_m, x),
    };
    let (k2, k3) = if forces.reuse_midpoint_field {
        let (k2, b) = forces.parts_derivative_in_field(&mid, q_m, &x.plus_scaled(&k1, 0.5 * h), None);
        (k2, forces.parts_derivative_in_field(&mid, q_m, &x.plus_scaled(&k2, 0.5 * h), Some(b)).0)
    } else {
        let k2 = forces.parts_derivative_at(&mid, q_m, &x.plus_scaled(&k1, 0.5 * h));
        (k2, forces.parts_derivative_at(&mid, q_m, &x.plus_scaled(&k2, 0.5 * h)))
    };
    let k4 = forces.parts_derivative_at(&end, q_m, &x.plus_scaled(&k3, h));
    let w = h / 6.0;
    let sum = |a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>| {
        (a + b * 2.0 + c * 2.0 + d) * w
    };
    let next = Parts {
        r_c: x.r_c + sum(&k1.r_c, &k2.r_c, &k3.r_c, &k4.r_c),
        v_c: x.v_c + sum(&k1.v_c, &k2.v_c, &k3.v_c, &k4.v_c),
        rho: x.rho + sum(&k1.rho, &k2.rho, &k3.rho, &k4.rho),
        rho_dot: x.rho_dot + sum(&k1.rho_dot, &k2.rho_dot, &k3.rho_dot, &k4.rho_dot),
    };
    (next, end)
}

/// The field orientation at one time value, kept from one RK4 step's end for the next step's
/// start and the plant's outputs there: [`Field::orientation`] is a function of t and of the
/// field's dipole, model kind and Earth rotation, so it is reused only for the same bits of t and
/// an equal field. A cache, not state: it never takes part in a comparison (`==` is always true).
#[derive(Clone, Copy, Debug, Default)]
pub struct OrientationMemo(Option<MemoEntry>);

#[derive(Clone, Copy, Debug)]
struct MemoEntry {
    t: u64,
    key: [u64; 6],
    orientation: Orientation,
    /// The field at a deputy position (its bits) at this time, when one was asked for.
    deputy: Option<([u64; 3], Vector3<f64>)>,
}

/// The bits of a position, the key of [`MemoEntry::deputy`].
fn position_bits(r: &Vector3<f64>) -> [u64; 3] {
    [r.x.to_bits(), r.y.to_bits(), r.z.to_bits()]
}

impl PartialEq for OrientationMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The bits [`Field::orientation`] depends on besides t: the model kind (the axis is zero for
/// IGRF), the rotation's kind and its constants (θ_g0 and ω_E, or the epoch's days and seconds
/// from J2000.0), and the Earth-fixed dipole axis. Equal bits give the same computation.
fn field_key(field: &Field) -> [u64; 6] {
    let igrf = matches!(field.model, FieldModel::Igrf { .. }) as u64;
    let (tag, a, b) = match field.rotation {
        EarthRotation::Uniform => {
            (igrf, field.dipole.params.greenwich0.to_bits(), field.dipole.params.omega_e.to_bits())
        }
        EarthRotation::Era(epoch) => {
            let (days, seconds) = epoch.rotation_origin();
            (igrf | 2, days as u64, seconds.to_bits())
        }
    };
    let m = field.dipole.axis_earth_fixed();
    [tag, a, b, m.x.to_bits(), m.y.to_bits(), m.z.to_bits()]
}

/// True when the two keys hold the same bits: one OR of XORs instead of a call to `memcmp`
/// (what `==` on the arrays compiles to), which showed in the closed loop's profile.
#[inline]
fn same_key(a: &[u64; 6], b: &[u64; 6]) -> bool {
    a.iter().zip(b).fold(0, |acc, (x, y)| acc | (x ^ y)) == 0
}

impl OrientationMemo {
    /// The orientation of `field` at t: the kept one when it was kept for these t and field.
    pub fn orientation(&self, field: &Field, t: f64) -> Orientation {
        self.orientation_keyed(field, &field_key(field), t)
    }

    /// As [`OrientationMemo::orientation`], with `key` = `field_key(field)` computed by the
    /// caller (once for all the substeps of a communication step).
    #[inline]
    fn orientation_keyed(&self, field: &Field, key: &[u64; 6], t: f64) -> Orientation {
        match &self.0 {
            Some(e) if e.t == t.to_bits() && same_key(&e.key, key) => e.orientation,
            _ => field.orientation(t),
        }
    }

    /// Keeps `orientation` as the orientation of `field` at t.
    pub fn keep(&mut self, field: &Field, t: f64, orientation: Orientation) {
        self.keep_keyed(field_key(field), t, orientation);
    }

    /// As [`OrientationMemo::keep`], with `key` = `field_key(field)` computed by the caller.
    #[inline]
    fn keep_keyed(&mut self, key: [u64; 6], t: f64, orientation: Orientation) {
        self.0 = Some(MemoEntry { t: t.to_bits(), key, orientation, deputy: None });
    }

    /// The field of `field` at position r and time t (the plant's outputs' field at the deputy),
    /// kept with the orientation, so that an RK4 step starting from there takes it for its first
    /// stage.
    pub fn field_at(&mut self, field: &Field, t: f64, r: &Vector3<f64>) -> Vector3<f64> {
        let key = field_key(field);
        let orientation = self.orientation_keyed(field, &key, t);
        let b = field.field_at(&orientation, r);
        self.0 = Some(MemoEntry { t: t.to_bits(), key, orientation, deputy: Some((position_bits(r), b)) });
        b
    }

    /// The field kept by [`OrientationMemo::field_at`] for these t, field and position bits.
    #[inline]
    fn deputy_field_keyed(&self, key: &[u64; 6], t: f64, r: &Vector3<f64>) -> Option<Vector3<f64>> {
        match &self.0 {
            Some(MemoEntry { t: kept_t, key: kept_key, deputy: Some((kept_r, b)), .. })
                if *kept_t == t.to_bits() && same_key(kept_key, key) && *kept_r == position_bits(r) =>
            {
                Some(*b)
            }
            _ => None,
        }
    }
}

/// Number of equal RK4 substeps used for a communication step H with maximum step h.
pub fn rk4_substeps(big_h: f64, h: f64) -> usize {
    // The 1e-9 slack makes H = k·h (up to rounding) take exactly k substeps. The ceiling by
    // truncation and one comparison (`f64::ceil` is a libm call on baseline x86-64): the cast
    // saturates and takes NaN to 0, so this is `x.ceil().max(1.0) as usize` for every x.
    let x = (big_h / h) * (1.0 - 1e-9);
    let n = x as usize;
    if (n as f64) < x { n.saturating_add(1) } else { n.max(1) }
}

/// The state with time appended, so the system integrated by DOP853 is autonomous.
type Augmented = SVector<f64, 13>;

struct Rhs<'a> {
    forces: &'a Forces,
    q_m: f64,
}

impl System<f64, Augmented> for Rhs<'_> {
    fn system(&self, _t: f64, y: &Augmented, dy: &mut Augmented) {
        let x: State = y.fixed_rows::<12>(0).into_owned();
        dy.fixed_rows_mut::<12>(0).copy_from(&self.forces.derivative(y[12], self.q_m, &x));
        dy[12] = 1.0;
    }
}

/// Adaptive state carried between communication steps (the last accepted step size).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptiveMemory {
    /// Last full accepted step [s]; 0 lets the solver pick its own initial step.
    pub last_step: f64,
}

/// Advances x from t to t + big_h with the chosen integrator; q̂ is held over the step.
pub fn advance(
    forces: &Forces,
    integrator: &Integrator,
    memory: &mut AdaptiveMemory,
    q_m: f64,
    t: f64,
    x: &State,
    big_h: f64,
) -> Result<State, String> {
    advance_with(forces, integrator, memory, &mut OrientationMemo::default(), q_m, t, x, big_h)
}

/// As [`advance`], the field orientation of each RK4 substep's start taken from `memo` (the
/// previous substep's or communication step's end, when at the same time value) and the last
/// end kept there: the same bits as [`advance`].
#[allow(clippy::too_many_arguments)]
pub fn advance_with(
    forces: &Forces,
    integrator: &Integrator,
    memory: &mut AdaptiveMemory,
    memo: &mut OrientationMemo,
    q_m: f64,
    t: f64,
    x: &State,
    big_h: f64,
) -> Result<State, String> {
    match *integrator {
        Integrator::Rk4 { step } => {
            let n = rk4_substeps(big_h, step);
            let h = big_h / n as f64;
            let mut y = Parts::of(x);
            // The field is the same over the whole step: its key once, not twice a substep.
            let key = field_key(&forces.field);
            for k in 0..n {
                let tk = t + k as f64 * h;
                let start = memo.orientation_keyed(&forces.field, &key, tk);
                // The first substep starts where the plant's outputs took the field at the deputy.
                let b_start = if k == 0 { memo.deputy_field_keyed(&key, tk, &(y.r_c + y.rho)) } else { None };
                let (next, end) = rk4_step_parts(forces, q_m, tk, &y, h, &start, b_start);
                memo.keep_keyed(key, tk + h, end);
                y = next;
            }
            Ok(y.state())
        }
        Integrator::Dop853 { rel_tol, abs_tol } => {
            let h0 = memory.last_step.min(big_h);
            let mut solver = Dop853::from_param(
                Rhs { forces, q_m },
                t,
                t + big_h,
                0.0,
                x.push(t),
                rel_tol,
                abs_tol,
                0.9,
                0.0,
                0.333,
                6.0,
                big_h,
                h0,
                1_000_000,
                1000,
                OutputType::Sparse,
            );
            solver.integrate().map_err(|e| format!("DOP853 failed: {e}"))?;
            let ts = solver.x_out();
            if ts.len() >= 3 {
                // The last step is clipped to land on t + H; remember the one before it.
                memory.last_step = ts[ts.len() - 2] - ts[ts.len() - 3];
            }
            let y = solver.y_out().last().ok_or_else(|| "DOP853 returned no state".to_string())?;
            Ok(y.fixed_rows::<12>(0).into_owned())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The substep count without `f64::ceil` is the ceiling form's for communication steps from
    /// 1e-12 s to 1e22 s, exact multiples of h and their neighbours, zero, negative, infinite and
    /// NaN steps.
    #[test]
    fn substeps_equal_the_ceiling_form() {
        let reference = |big_h: f64, h: f64| ((big_h / h) * (1.0 - 1e-9)).ceil().max(1.0) as usize;
        let mut cases = vec![0.0, -0.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.1, 0.35, 60.0];
        for k in -12..23 {
            let x = 10f64.powi(k);
            cases.extend([x, x * 0.7, x * 3.3, -x]);
        }
        for k in 1..2000 {
            let m = k as f64 * 0.1;
            cases.extend([m, m.next_up(), m.next_down(), m * (1.0 + 1e-9), m * (1.0 + 2e-9)]);
        }
        for big_h in cases {
            for h in [0.1, 0.05, 1.0, 1e-3] {
                assert_eq!(rk4_substeps(big_h, h), reference(big_h, h), "H = {big_h:e}, h = {h}");
            }
        }
    }

    /// The key compare without `memcmp` agrees with `==` on the arrays (the old form).
    #[test]
    fn same_key_is_array_equality() {
        let a = [1u64, 2, 3, 4, 5, u64::MAX];
        assert!(same_key(&a, &a));
        for i in 0..6 {
            for bit in [0, 1, 31, 63] {
                let mut b = a;
                b[i] ^= 1 << bit;
                assert_eq!(same_key(&a, &b), a == b);
                assert!(!same_key(&a, &b));
            }
        }
    }
    use crate::astro::epoch::StartEpoch;
    use crate::astro::igrf::Coefficients;
    use crate::astro::magnetic_field::DipoleParams;
    use crate::plant::dynamics::EarthRotation;

    /// RK4 as it was written before [`rk4_step_parts`], over 12-vectors with the orientation at
    /// t, t + h/2 and t + h evaluated in every step: the reference the parts form is checked
    /// against.
    fn rk4_step_reference(forces: &Forces, q_m: f64, t: f64, x: &State, h: f64) -> State {
        let reference = |o: &Orientation, x: &State, b: Option<Vector3<f64>>| {
            use crate::plant::dynamics::{join, split};
            let (r_c, v_c, rho, rho_dot) = split(x);
            let (r_d, v_d) = (r_c + rho, v_c + rho_dot);
            let b = b.unwrap_or_else(|| forces.field.field_at(o, &r_d));
            let a_c = forces.gravity(&r_c);
            let f = if !forces.lorentz || q_m == 0.0 {
                Vector3::zeros()
            } else {
                let v_rel = crate::astro::lorentz::relative_velocity(&forces.field.omega_vec(), &r_d, &v_d);
                crate::astro::lorentz::acceleration(q_m, &v_rel, &b)
            };
            (join(&v_c, &a_c, &rho_dot, &(forces.gravity(&r_d) - a_c + f)), b)
        };
        let mid = forces.field.orientation(t + 0.5 * h);
        let k1 = reference(&forces.field.orientation(t), x, None).0;
        let (k2, k3) = if forces.reuse_midpoint_field {
            let (k2, b) = reference(&mid, &(x + k1 * (0.5 * h)), None);
            (k2, reference(&mid, &(x + k2 * (0.5 * h)), Some(b)).0)
        } else {
            let k2 = reference(&mid, &(x + k1 * (0.5 * h)), None).0;
            (k2, reference(&mid, &(x + k2 * (0.5 * h)), None).0)
        };
        let k4 = reference(&forces.field.orientation(t + h), &(x + k3 * h), None).0;
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }

    fn initial() -> State {
        use crate::astro::kepler::{self, Elements};
        let el = Elements { a: 7.092e6, e: 0.1, i: 1.2, raan: 0.785, argp: 0.785, nu: 0.3 };
        let (r, v) = kepler::elements_to_state(3.986_004_418e14, &el);
        crate::plant::dynamics::join(
            &r,
            &v,
            &Vector3::new(700.0, -1500.0, 900.0),
            &Vector3::new(0.4, -0.2, 0.9),
        )
    }

    /// Over 3000 communication steps of 0.1 s (one substep each, the memo carrying the end's
    /// orientation to the next start) and 300 of 0.35 s (four substeps each), the plant's path
    /// [`advance_with`] gives the same bits as the reference RK4, for the dipole with uniform and
    /// ERA rotation, with and without the midpoint reuse, with IGRF, uncharged and charged, with the
    /// field at the deputy kept in the memo at every other start (as the plant's outputs keep it)
    /// and taken by the first stage; and the memo's field at the end equals a fresh evaluation bit
    /// for bit.
    #[test]
    fn parts_and_carried_orientation_give_the_reference_bits() {
        let dipole = Forces {
            field: DipoleParams { greenwich0: 0.3, ..Default::default() }.into(),
            ..Default::default()
        };
        let era = Forces {
            field: Field {
                rotation: EarthRotation::Era(StartEpoch::from_julian_date_utc(2_461_041.5).unwrap()),
                ..dipole.field
            },
            ..dipole
        };
        let igrf = Forces {
            field: Field {
                model: FieldModel::Igrf { coefficients: Coefficients::at(2026.0).unwrap(), degree: 13 },
                ..era.field
            },
            reuse_midpoint_field: true,
            ..era
        };
        let cases = [
            (dipole, 3e-4),
            (Forces { reuse_midpoint_field: true, ..dipole }, 3e-4),
            (era, -2e-3),
            (Forces { lorentz: false, j2: false, ..dipole }, 3e-4),
            (dipole, 0.0),
            (igrf, 1e-3),
        ];
        for (c, (forces, q_m)) in cases.into_iter().enumerate() {
            for (big_h, steps) in [(0.1, 3000), (0.35, 300)] {
                if matches!(forces.field.model, FieldModel::Igrf { .. }) && steps > 300 {
                    continue;
                }
                let integrator = Integrator::Rk4 { step: 0.1 };
                let (mut memory, mut memo) = (AdaptiveMemory::default(), OrientationMemo::default());
                let (mut x, mut y, mut t) = (initial(), initial(), 17.0);
                for step in 0..steps {
                    if step % 2 == 0 {
                        let r_d = x.fixed_rows::<3>(0) + x.fixed_rows::<3>(6);
                        let kept = memo.field_at(&forces.field, t, &r_d);
                        assert_eq!(kept.map(f64::to_bits), forces.field.field(t, &r_d).map(f64::to_bits));
                        let y = Parts::of(&x);
                        let key = field_key(&forces.field);
                        assert_eq!(memo.deputy_field_keyed(&key, t, &(y.r_c + y.rho)), Some(kept));
                        assert_eq!(memo.deputy_field_keyed(&key, t + 1e-9, &(y.r_c + y.rho)), None);
                        assert_eq!(memo.deputy_field_keyed(&key, t, &(y.r_c + y.v_c)), None);
                    }
                    x = advance_with(&forces, &integrator, &mut memory, &mut memo, q_m, t, &x, big_h)
                        .unwrap();
                    let n = rk4_substeps(big_h, 0.1);
                    let h = big_h / n as f64;
                    for k in 0..n {
                        y = rk4_step_reference(&forces, q_m, t + k as f64 * h, &y, h);
                    }
                    t += big_h;
                }
                for i in 0..12 {
                    assert_eq!(x[i].to_bits(), y[i].to_bits(), "case {c}, H = {big_h}, component {i}");
                }
                let r = x.fixed_rows::<3>(0) + x.fixed_rows::<3>(6);
                let (kept, fresh) = (
                    forces.field.field_at(&memo.orientation(&forces.field, t), &r),
                    forces.field.field(t, &r),
                );
                assert_eq!(kept.map(f64::to_bits), fresh.map(f64::to_bits), "case {c}, H = {big_h}");
            }
        }
    }

    /// The memo gives its orientation only for the same time bits and an equal field.
    #[test]
    fn memo_is_keyed_on_time_and_field() {
        let f: Field = DipoleParams::default().into();
        let g: Field = DipoleParams { greenwich0: 0.1, ..Default::default() }.into();
        let mut memo = OrientationMemo::default();
        let fake = Orientation { angle: 9.0, axis: Vector3::new(1.0, 2.0, 3.0) };
        memo.keep(&f, 5.0, fake);
        assert_eq!(memo.orientation(&f, 5.0), fake);
        assert_eq!(memo.orientation(&f, 5.000_000_000_000_001), f.orientation(5.000_000_000_000_001));
        assert_eq!(memo.orientation(&g, 5.0), g.orientation(5.0));
        let w: Field = DipoleParams { omega_e: 7.3e-5, ..Default::default() }.into();
        assert_eq!(memo.orientation(&w, 5.0), w.orientation(5.0));
        let tilt: Field = DipoleParams { coelevation: 3.0, ..Default::default() }.into();
        assert_eq!(memo.orientation(&tilt, 5.0), tilt.orientation(5.0));
        let era =
            |jd| Field { rotation: EarthRotation::Era(StartEpoch::from_julian_date_utc(jd).unwrap()), ..f };
        memo.keep(&era(2_461_041.5), 5.0, fake);
        assert_eq!(memo.orientation(&era(2_461_041.5), 5.0), fake);
        assert_eq!(memo.orientation(&era(2_461_041.75), 5.0), era(2_461_041.75).orientation(5.0));
        assert_eq!(memo.orientation(&f, 5.0), f.orientation(5.0));
        let i = Field {
            model: FieldModel::Igrf { coefficients: Coefficients::at(2026.0).unwrap(), degree: 1 },
            ..f
        };
        assert_eq!(memo.orientation(&i, 5.0), i.orientation(5.0));
    }
}
