//! The plant with IGRF-14 and an absolute epoch (issue 12): against the tilted-dipole plant it
//! must reduce to, and the parameter checks that name the variables involved.
//!
//! Independent facts used: IGRF truncated at degree 1 is the centred dipole of (g10, g11, h11)
//! with B0 = √(g10² + g11² + h11²) and axis along (g11, h11, g10) (the IGRF's own definition of
//! the dipole term; computed here from the coefficients, not through `dipole_params`), and the
//! IAU 2000 ERA turns at the constant rate 2π·1.00273781191135448 / 86400 s, so a dipole with
//! Greenwich angle ERA(0) and that rate is turned exactly as the epoch's Earth.

use lorentz_formation::astro::epoch::{ERA_RATE, StartEpoch};
use lorentz_formation::astro::igrf::Coefficients;
use lorentz_formation::astro::kepler;
use lorentz_formation::astro::magnetic_field::DipoleParams;
use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::Model;
use lorentz_formation::models::controller::{ControllerModel, ControllerParams};
use lorentz_formation::models::plant::{PlantModel, PlantParams};
use lorentz_formation::plant::PlantInputs;
use lorentz_formation::plant::dynamics::State;

/// 2026-01-01T00:00:00 UTC.
const JD_2026: f64 = 2_461_041.5;

/// Propagates `orbits` chief orbits with RK4 at 0.1 s and a constant charge; the state at the end.
fn propagate(p: &PlantParams, q_m: f64, orbits: f64) -> State {
    let mut plant = p.build(0.0).unwrap();
    let n = (orbits * kepler::period(p.gravity.mu, p.chief.a) / 0.1).round() as usize;
    let u = PlantInputs { q_m, ..Default::default() };
    for _ in 0..n {
        plant.step(&u, 0.1).unwrap();
    }
    plant.x
}

/// Largest position difference [m] between two states: chief |Δr_c| and relative |Δρ_G|.
fn position_gap(a: &State, b: &State) -> f64 {
    let d = a - b;
    d.fixed_rows::<3>(0).norm().max(d.fixed_rows::<3>(6).norm())
}

/// The dipole of IGRF-14 at the epoch, from its (g10, g11, h11), turned by the epoch's ERA.
fn epoch_dipole(jd: f64) -> DipoleParams {
    let epoch = StartEpoch::from_julian_date_utc(jd).unwrap();
    let c = Coefficients::at(epoch.decimal_year(0.0)).unwrap();
    let (g10, g11, h11) = (c.g(1, 0), c.g(1, 1), c.h(1, 1));
    DipoleParams {
        b0: (g10 * g10 + g11 * g11 + h11 * h11).sqrt() * 1e-9,
        r_ref: 6_371.2e3,
        coelevation: (g11 * g11 + h11 * h11).sqrt().atan2(g10),
        east_longitude: h11.atan2(g11),
        greenwich0: epoch.earth_rotation_angle(0.0),
        omega_e: ERA_RATE,
    }
}

/// field_model = 1, igrf_degree = 1 with an epoch is the dipole plant with that epoch's
/// (g10, g11, h11) and ERA-based Greenwich angle, to round-off over an orbit; and the comparison
/// is sensitive: the 1975 default dipole and the uncharged deputy are metres away.
#[test]
fn igrf_degree_one_plant_is_the_epoch_dipole_plant() {
    let q_m = 1e-3;
    let same_rate = DipoleParams { omega_e: ERA_RATE, ..Default::default() };
    let igrf = PlantParams {
        field_model: 1,
        igrf_degree: 1,
        start_epoch_jd: JD_2026,
        field: same_rate,
        ..Default::default()
    };
    igrf.validate().unwrap();
    let dipole = PlantParams { field: epoch_dipole(JD_2026), ..Default::default() };
    dipole.validate().unwrap();
    let (x_igrf, x_dip) = (propagate(&igrf, q_m, 1.0), propagate(&dipole, q_m, 1.0));
    let gap = position_gap(&x_igrf, &x_dip);
    let old = position_gap(&x_dip, &propagate(&PlantParams { field: same_rate, ..dipole }, q_m, 1.0));
    let uncharged = position_gap(&x_dip, &propagate(&dipole, 0.0, 1.0));
    eprintln!(
        "IGRF degree 1 vs epoch dipole: {gap:.3e} m; vs DGRF 1975 dipole {old:.3e} m; Lorentz effect {uncharged:.3e} m"
    );
    assert!(gap <= 1e-9, "IGRF degree 1 vs the epoch's dipole after one orbit: {gap} m");
    assert!(old > 1.0 && uncharged > 10.0, "{old} {uncharged}");

    // With an epoch and the dipole (field_model = 0), the dipole turns with the ERA: the same as
    // greenwich_angle0 = ERA(0) and omega_E = the ERA rate.
    let dip_epoch = PlantParams {
        start_epoch_jd: JD_2026,
        field: DipoleParams { omega_e: ERA_RATE, ..epoch_dipole(JD_2026) },
        ..Default::default()
    };
    let dip_epoch = PlantParams { field: DipoleParams { greenwich0: 0.0, ..dip_epoch.field }, ..dip_epoch };
    let gap = position_gap(&propagate(&dip_epoch, q_m, 1.0), &x_dip);
    assert!(gap <= 1e-9, "dipole with epoch vs dipole with greenwich_angle0 = ERA(0): {gap} m");

    // Degree 13 differs from the degree-1 dipole by far more than round-off.
    let full = PlantParams { igrf_degree: 13, ..igrf };
    let gap = position_gap(&propagate(&full, q_m, 1.0), &x_igrf);
    eprintln!("IGRF degree 13 vs degree 1 after one orbit at q_m = {q_m} C/kg: {gap:.3e} m");
    assert!(gap > 1e-2, "{gap}");
}

fn set<M: Model>(m: &mut M, name: &str, v: f64) {
    assert!(M::variable(name).unwrap_or_else(|| panic!("{name}")).set_value(m, v), "{name} is not settable");
}

fn plant_error(params: &[(&str, f64)]) -> Option<String> {
    let mut m = PlantModel::new();
    for (name, v) in params {
        set(&mut m, name, *v);
    }
    m.initialize(0.0, None, &NoLog).err().map(|e| format!("{e:?}"))
}

/// Every refusal names the variables that make it.
#[test]
fn plant_field_parameters_are_checked_by_name() {
    let epoch = ("start_epoch_jd", JD_2026);
    let igrf = ("field_model", 1.0);
    assert_eq!(plant_error(&[igrf, epoch]), None);
    assert_eq!(plant_error(&[igrf, epoch, ("igrf_degree", 1.0)]), None);
    assert_eq!(plant_error(&[epoch]), None);
    for (params, needles) in [
        (&[igrf][..], &["field_model", "start_epoch_jd"][..]),
        (&[epoch, ("greenwich_angle0", 0.1)], &["start_epoch_jd", "greenwich_angle0"]),
        (&[igrf, ("start_epoch_jd", 2_462_503.5)], &["start_epoch_jd", "2030"]), // 2030-01-02
        (&[igrf, ("start_epoch_jd", 2_415_019.5)], &["start_epoch_jd", "1900"]), // 1899-12-31
        (&[("start_epoch_jd", -1.0)], &["start_epoch_jd"]),
        (&[("start_epoch_jd", f64::NAN)], &["start_epoch_jd"]),
        (&[igrf, epoch, ("igrf_degree", 14.0)], &["igrf_degree", "1..=13"]),
        (&[igrf, epoch, ("igrf_degree", 0.0)], &["igrf_degree"]),
        (&[("igrf_degree", 5.0)], &["igrf_degree", "field_model = 0", "does not apply"]),
        (&[("field_model", 2.0)], &["field_model"]),
        (&[igrf, epoch, ("B0", 3e-5)], &["B0", "field_model = 1", "does not apply"]),
        (&[igrf, epoch, ("dipole_coelevation", 3.0)], &["dipole_coelevation", "does not apply"]),
    ] {
        let e = plant_error(params).unwrap_or_else(|| panic!("{params:?} accepted"));
        for n in needles {
            assert!(e.contains(n), "{params:?}: {n} missing in {e}");
        }
    }
}

fn controller_error(params: &[(&str, f64)]) -> String {
    let mut m = ControllerModel::new();
    for (name, v) in params {
        set(&mut m, name, *v);
    }
    format!("{:?}", m.initialize(0.0, None, &NoLog).expect_err("refused"))
}

#[test]
fn controller_field_from_igrf_is_checked_by_name() {
    let epoch = ("start_epoch_jd", JD_2026);
    let igrf = ("field_from_igrf", 1.0);
    for (params, needles) in [
        (&[igrf][..], &["field_from_igrf", "start_epoch_jd"][..]),
        (&[epoch], &["start_epoch_jd", "field_from_igrf = false", "does not apply"]),
        (&[igrf, epoch, ("B0", 3e-5)], &["B0", "field_from_igrf = true", "does not apply"]),
        (&[igrf, epoch, ("greenwich_angle0", 0.2)], &["greenwich_angle0", "does not apply"]),
        (&[igrf, epoch, ("dipole_longitude", 0.2)], &["dipole_longitude", "does not apply"]),
        (&[igrf, ("start_epoch_jd", 2_462_503.5)], &["start_epoch_jd", "2030"]),
    ] {
        let e = controller_error(params);
        for n in needles {
            assert!(e.contains(n), "{params:?}: {n} missing in {e}");
        }
    }
}

/// With field_from_igrf the design dipole is the epoch's IGRF dipole turned by the ERA at t = 0,
/// rotating at omega_E.
#[test]
fn controller_design_dipole_is_the_epochs_igrf_dipole() {
    let p = ControllerParams { field_from_igrf: true, start_epoch_jd: JD_2026, ..Default::default() };
    let d = p.design_field().unwrap();
    let want = DipoleParams { omega_e: DipoleParams::default().omega_e, ..epoch_dipole(JD_2026) };
    for (a, b) in [
        (d.b0, want.b0),
        (d.r_ref, want.r_ref),
        (d.coelevation, want.coelevation),
        (d.east_longitude, want.east_longitude),
        (d.greenwich0, want.greenwich0),
        (d.omega_e, want.omega_e),
    ] {
        assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0), "{d:?} vs {want:?}");
    }
    // 2026: |B0| about 29 700 nT, the axis about 9.2 deg from the geographic pole.
    assert!((29_500e-9..29_900e-9).contains(&d.b0), "{}", d.b0);
    assert!((170.0..171.5).contains(&d.coelevation.to_degrees()), "{}", d.coelevation.to_degrees());
    let p = ControllerParams { start_epoch_jd: 0.0, ..p };
    assert!(p.design_field().unwrap_err().contains("start_epoch_jd"));
}

/// The dipole path without an epoch is the papers' model bit for bit: the derivative equals the
/// one assembled from the dipole's own axis and field (`Dipole::axis_eci`, `field_with_axis`)
/// and eq. 6a, 7, 9a, compared by bits, at the midpoint orientation too.
#[test]
fn dipole_derivative_is_bit_identical_to_the_dipole_model() {
    use lorentz_formation::astro::lorentz;
    use lorentz_formation::plant::dynamics::{Forces, join, split};
    let p =
        PlantParams { field: DipoleParams { greenwich0: 0.3, ..Default::default() }, ..Default::default() };
    let forces: Forces = p.forces().unwrap();
    let plant = p.build(0.0).unwrap();
    let dipole = lorentz_formation::astro::magnetic_field::Dipole::from(p.field);
    for (k, t) in [0.0, 0.05, 1234.5, 59_000.25].into_iter().enumerate() {
        let x = plant.x * (1.0 + 1e-4 * k as f64);
        let q_m = 3e-4;
        let (r_c, v_c, rho, rho_dot) = split(&x);
        let (r_d, v_d) = (r_c + rho, v_c + rho_dot);
        let b = dipole.params.field_with_axis(&dipole.axis_eci(t), &r_d);
        let v_rel = lorentz::relative_velocity(&dipole.omega_vec(), &r_d, &v_d);
        let a_c = forces.gravity(&r_c);
        let a_rel = forces.gravity(&r_d) - a_c + lorentz::acceleration(q_m, &v_rel, &b);
        let want = join(&v_c, &a_c, &rho_dot, &a_rel);
        let got = forces.derivative(t, q_m, &x);
        let got_mid = forces.derivative_at(&forces.field.orientation(t), q_m, &x);
        for i in 0..12 {
            assert_eq!(got[i].to_bits(), want[i].to_bits(), "t = {t}, component {i}");
            assert_eq!(got_mid[i].to_bits(), want[i].to_bits(), "t = {t}, component {i}");
        }
    }
}

/// The cached evaluation (`igrf_midpoint_reuse`): over an orbit of RK4 at 0.1 s with IGRF-14
/// degree 13 and 3e-3 C/kg (the papers' largest charge), the field RK4's second midpoint stage
/// takes from the first differs from the field at its own point by less than 1e-6 of |B|
/// (checked at every step against a direct evaluation), and the two plants end the orbit close.
#[test]
fn igrf_midpoint_reuse_keeps_the_field_error_below_1e_6() {
    use lorentz_formation::plant::integrator::rk4_step;
    let exact = PlantParams { field_model: 1, start_epoch_jd: JD_2026, ..PlantParams::default() };
    let cached = PlantParams { igrf_midpoint_reuse: true, ..exact };
    let q_m = 3e-3;
    let plant = exact.build(0.0).unwrap();
    let forces = plant.forces;
    let (mut x, h) = (plant.x, 0.1);
    let n = (kepler::period(exact.gravity.mu, exact.chief.a) / h).round() as usize;
    let deputy = |x: &State| x.fixed_rows::<3>(0) + x.fixed_rows::<3>(6);
    let mut worst = 0.0f64;
    for k in 0..n {
        let t = k as f64 * h;
        let k1 = forces.derivative(t, q_m, &x);
        let x2 = x + k1 * (0.5 * h);
        let k2 = forces.derivative(t + 0.5 * h, q_m, &x2);
        let x3 = x + k2 * (0.5 * h);
        let (b2, b3) =
            (forces.field.field(t + 0.5 * h, &deputy(&x2)), forces.field.field(t + 0.5 * h, &deputy(&x3)));
        worst = worst.max((b2 - b3).norm() / b3.norm());
        x = rk4_step(&forces, q_m, t, &x, h);
    }
    let gap = position_gap(&propagate(&exact, q_m, 1.0), &propagate(&cached, q_m, 1.0));
    eprintln!(
        "midpoint reuse: worst relative field error {worst:.2e}, positions {gap:.2e} m apart after an orbit"
    );
    assert!(worst < 1e-6, "relative field error {worst:e}");
    assert!(worst > 0.0, "the two midpoint points coincide: the check is moot");
    assert!(gap < 1e-3, "cached and direct plants {gap} m apart after an orbit");
    // It caches IGRF between RK4 stages only.
    for params in [
        &[("igrf_midpoint_reuse", 1.0)][..],
        &[
            ("igrf_midpoint_reuse", 1.0),
            ("field_model", 1.0),
            ("start_epoch_jd", JD_2026),
            ("integrator", 1.0),
        ][..],
    ] {
        let e = plant_error(params).expect("refused");
        assert!(e.contains("igrf_midpoint_reuse") && e.contains("does not apply"), "{e}");
    }
}
