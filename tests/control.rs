//! The control core against independent facts: the closed loop on the linear model itself
//! realizes the optimal cost ½ e₀ᵀ P(0⁻) e₀ (eq. 18–20 agree), the Riccati pass converges.

use lorentz_formation::astro::constants::MU_EARTH;
use lorentz_formation::astro::kepler::InitialElements;
use lorentz_formation::astro::magnetic_field::DipoleParams;
use lorentz_formation::control::hybrid_lqr::{
    Eq16Reading, HybridLqr, Reference, RiccatiGrid, Weights, Window,
};
use lorentz_formation::control::linear_model::{CartesianModel, KeplerOrbit, b_ds};
use lorentz_formation::control::riccati::Side;
use lorentz_formation::control::schedule::impulse_times;
use nalgebra::{Matrix3, Vector6};
use std::f64::consts::FRAC_PI_4;

fn paper2_orbit() -> KeplerOrbit {
    KeplerOrbit {
        mu: MU_EARTH,
        el: InitialElements { a: 7.092e6, e: 0.1, i: 0.0, raan: FRAC_PI_4, argp: FRAC_PI_4, m0: 0.0 },
    }
}

/// Paper 2, Sec. 4.2 weights, elliptic model, `per_orbit` impulses from t = 0, horizon in orbits.
fn design(per_orbit: usize, orbits: f64, h: f64, store_every: usize) -> HybridLqr {
    let orbit = paper2_orbit();
    let model = CartesianModel::new(orbit, DipoleParams::default());
    let weights = Weights {
        s: Weights::block(1e6, 1e6),
        q_ct: Weights::block(1e2, 1e5),
        r_ct: 1e10,
        q_ds: Weights::block(1e2, 1e5),
        r_ds: Matrix3::identity() * 1e10,
    };
    let t_f = orbits * orbit.period();
    let impulses = impulse_times(per_orbit, 0.0, orbit.period(), t_f);
    let reference = Reference::Elliptic { r_pco: 2000.0, reading: Eq16Reading::Nominal };
    let window = Window { start: 0.0, end: t_f, impulses };
    HybridLqr::design(
        model,
        orbit,
        reference,
        weights,
        window,
        RiccatiGrid { step: h, store_every, method: Default::default() },
    )
}

/// Closes the loop on ė = A e + B_ct u (eq. 10a) with the jumps of eq. 10b, RK4 at step `dt`,
/// and returns the hybrid cost of eq. 18 (with ½ on the impulse terms, the reading eq. 19b implies).
fn linear_closed_loop_cost(c: &HybridLqr, e0: Vector6<f64>, dt: f64) -> f64 {
    let a = c.model.a_ct();
    let w = &c.weights;
    // Within [t_a, t_b] the law uses P(t⁺) at t_a and P(t_b⁻) at the end of the segment.
    let rhs = |t: f64, e: &Vector6<f64>, side: Side| -> (Vector6<f64>, f64) {
        let u = c.charge_on(t, e, side);
        (a * e + c.model.b_ct(t) * u, 0.5 * ((e.transpose() * w.q_ct * e)[0] + w.r_ct * u * u))
    };
    let mut bounds = c.impulses.clone();
    bounds.push(c.t_f);
    if bounds[0] > 0.0 {
        bounds.insert(0, 0.0);
    }
    let (mut e, mut cost) = (e0, 0.0);
    for win in bounds.windows(2) {
        let (ta, tb) = (win[0], win[1]);
        if c.impulses.contains(&ta) {
            let nu = c.impulse(ta, &e);
            cost += 0.5 * ((e.transpose() * w.q_ds * e)[0] + (nu.transpose() * w.r_ds * nu)[0]);
            e += b_ds() * nu;
        }
        let n = ((tb - ta) / dt).ceil() as usize;
        let h = (tb - ta) / n as f64;
        for k in 0..n {
            let t = ta + k as f64 * h;
            let (k1, c1) = rhs(t, &e, Side::After);
            let (k2, c2) = rhs(t + 0.5 * h, &(e + k1 * (0.5 * h)), Side::After);
            let (k3, c3) = rhs(t + 0.5 * h, &(e + k2 * (0.5 * h)), Side::After);
            let (k4, c4) = rhs(t + h, &(e + k3 * h), Side::Before);
            e += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            cost += (c1 + 2.0 * c2 + 2.0 * c3 + c4) * (h / 6.0);
        }
    }
    cost + 0.5 * (e.transpose() * w.s * e)[0]
}

#[test]
fn linear_closed_loop_cost_equals_riccati_cost_to_go() {
    let e0 = Vector6::new(200.0, 200.0, 200.0, 0.0, 0.0, 0.0);
    for per_orbit in [0, 4] {
        let c = design(per_orbit, 2.0, 1.0, 10);
        let predicted = c.cost_to_go(0.0, &e0);
        let realized = linear_closed_loop_cost(&c, e0, 1.0);
        let rel = ((realized - predicted) / predicted).abs();
        eprintln!(
            "{per_orbit} impulses/orbit: J = {realized:.9e}, ½e0ᵀP(0⁻)e0 = {predicted:.9e}, rel {rel:.2e}"
        );
        assert!(
            rel < 1e-6,
            "{per_orbit} impulses/orbit: realized {realized:e} vs predicted {predicted:e} (rel {rel:e})"
        );
    }
}

#[test]
fn riccati_pass_converges_with_step() {
    let (coarse, fine) = (design(4, 2.0, 2.0, 5), design(4, 2.0, 1.0, 10));
    let mut worst = 0.0f64;
    for k in 0..200 {
        let t = k as f64 * 59.0;
        let (pc, pf) = (coarse.riccati.p(t, Side::After), fine.riccati.p(t, Side::After));
        worst = worst.max((pc - pf).norm() / pf.norm());
    }
    assert!(worst < 1e-6, "P(t) with 2 s vs 1 s RK4 steps differs by {worst:e} relative");
}

/// Paper 1 Fig. 7, polar, R_k = 1e8 (scenarios/paper1_fig7_polar_impulsive_rk1e8.toml), designed
/// with δa in metres (me_scaling = 1): the closed loop is so stiff (peak rate ≈ 2325 1/s) that RK4
/// diverges at 1 s steps; Radau IIA (riccati_method = 1) gives finite designs at 1 s and 10 s whose
/// cost-to-go P(0⁻) is positive semidefinite, as any cost-to-go is.
#[test]
fn paper1_fig7_si_design_is_finite_with_radau() {
    use lorentz_formation::control::design::Formulation;
    use lorentz_formation::control::riccati::RiccatiMethod;
    use lorentz_formation::models::controller::ControllerParams;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper1_fig7_polar_impulsive_rk1e8.toml");
    let sc: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    let c = sc["controller"].as_table().unwrap();
    let v = |name: &str| c[name].as_float().or_else(|| c[name].as_integer().map(|i| i as f64)).unwrap();
    let p = ControllerParams {
        formulation: 1,
        chief: InitialElements {
            a: v("chief_a"),
            e: v("chief_e"),
            i: v("chief_i"),
            raan: v("chief_raan"),
            argp: v("chief_argp"),
            m0: v("chief_M0"),
        },
        dz_r: Vector6::from_iterator(["dz_a", "dz_i", "dz_raan", "dz_q1", "dz_q2", "dz_lambda"].map(v)),
        impulses_per_orbit: v("impulses_per_orbit") as i64,
        horizon_orbits: v("horizon_orbits"),
        me_weights: [v("me_Q"), v("me_R")],
        me_r_k: v("me_R_k"),
        me_scaling: 1,
        ..ControllerParams::default()
    };
    let design = |method: i64, step: f64| {
        let config = ControllerParams { riccati_method: method, riccati_step: step, ..p }.config().unwrap();
        assert!(matches!(config.formulation, Formulation::MeanElement(_)));
        assert_eq!(config.grid.method, [RiccatiMethod::Rk4, RiccatiMethod::Radau5][method as usize]);
        let start = std::time::Instant::now();
        let law = config.design(None);
        println!(
            "method {method} at {step} s: {:.3} s, finite {}",
            start.elapsed().as_secs_f64(),
            law.is_ok()
        );
        law
    };
    let e = design(0, 1.0).err().expect("RK4 at 1 s no longer diverges: the test is moot");
    assert_eq!(e, lorentz_formation::control::design::DesignError::NotFinite);
    for step in [1.0, 10.0] {
        design(1, step).unwrap_or_else(|e| panic!("Radau at {step} s: {e}"));
    }
}
