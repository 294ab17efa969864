//! Monte Carlo dispersions as data: the scenario's `[dispersions]` table names FMU parameters
//! (`plant.NAME`, `controller.NAME`, or `shared.NAME` for one value set in both, e.g. the
//! Greenwich angle the controller also designs with) and the deputy's initial offset
//! (`deputy_offset.x` … `.vz`),
//! each with a distribution (normal, uniform, or a list of values), optionally correlated groups
//! of normal ones, and a master seed. Run K's draws depend on (seed, K) only: one ChaCha20
//! stream per run (`set_stream(K)`), drawn in a fixed order (the correlated groups in file order,
//! then the other parameters by name), so any run can be rerun alone and gives the same values bit
//! for bit on any machine.

use crate::scenario::Value;
use nalgebra::DMatrix;
use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The `[dispersions]` table as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersions {
    /// Master seed.
    pub seed: u64,
    /// Runs of a sweep when the command line gives none.
    #[serde(default)]
    pub runs: Option<u64>,
    /// Dispersed quantity → distribution.
    #[serde(default)]
    pub parameters: BTreeMap<String, Spec>,
    /// Groups of normal dispersions drawn together with a correlation matrix.
    #[serde(default)]
    pub correlated: Vec<Group>,
}

/// One dispersion as written: `{ dist = "normal", sigma = … }`, `{ dist = "uniform", low = …,
/// high = … }` or `{ dist = "choice", values = [...] }`, with `mode`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `normal`, `uniform` or `choice`.
    pub dist: String,
    /// Normal: standard deviation (in the quantity's unit, or relative with `mode = "scale"`).
    pub sigma: Option<f64>,
    /// Normal: mean of the draw (default 0).
    pub mean: Option<f64>,
    /// Uniform: lower bound.
    pub low: Option<f64>,
    /// Uniform: upper bound.
    pub high: Option<f64>,
    /// Choice: the values, drawn with equal probability.
    pub values: Option<Vec<Value>>,
    /// `add` (default: nominal + draw), `scale` (nominal × (1 + draw)) or `set` (the draw).
    pub mode: Option<String>,
}

/// A correlated group: `names` (normal dispersions of `parameters`) and their correlation matrix.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Members, keys of `parameters`.
    pub names: Vec<String>,
    /// Correlation matrix (symmetric, unit diagonal, positive definite), rows in `names` order.
    pub correlation: Vec<Vec<f64>>,
}

/// What a dispersion changes.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Target {
    /// A plant FMU variable.
    Plant(String),
    /// A controller FMU variable.
    Controller(String),
    /// A variable of both FMUs, set to the same value (nominal: the plant's).
    Shared(String),
    /// Component k of the deputy's initial offset [δρ_H0 (m); δρ̇_H0 (m/s)].
    Offset(usize),
}

/// The offset components' names, in `deputy_offset` order.
pub const OFFSET_AXES: [&str; 6] = ["x", "y", "z", "vx", "vy", "vz"];

impl Target {
    /// Parses `plant.NAME`, `controller.NAME` or `deputy_offset.AXIS`.
    pub fn parse(key: &str) -> Result<Target, String> {
        match key.split_once('.') {
            Some(("plant", n)) if !n.is_empty() => Ok(Target::Plant(n.to_string())),
            Some(("controller", n)) if !n.is_empty() => Ok(Target::Controller(n.to_string())),
            Some(("shared", n)) if !n.is_empty() => Ok(Target::Shared(n.to_string())),
            Some(("deputy_offset", a)) => {
                OFFSET_AXES.iter().position(|x| *x == a).map(Target::Offset).ok_or_else(|| {
                    format!("dispersion {key}: deputy_offset axes are {}", OFFSET_AXES.join(", "))
                })
            }
            _ => Err(format!(
                "dispersion {key}: the name must be plant.NAME, controller.NAME, shared.NAME or deputy_offset.AXIS"
            )),
        }
    }
}

/// How a draw combines with the nominal value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// nominal + draw.
    Add,
    /// nominal × (1 + draw).
    Scale,
    /// The draw replaces the nominal.
    Set,
}

/// A checked distribution.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    /// mean + σ·N(0, 1).
    Normal { mean: f64, sigma: f64 },
    /// U[low, high).
    Uniform { low: f64, high: f64 },
    /// One of the values, each with probability 1/n.
    Choice(Vec<Value>),
}

/// A checked dispersion.
#[derive(Clone, Debug, PartialEq)]
pub struct Dispersion {
    /// What it changes.
    pub target: Target,
    /// Its distribution.
    pub dist: Dist,
    /// How the draw combines with the nominal.
    pub mode: Mode,
}

/// The checked dispersions of a scenario, in drawing order.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Master seed.
    pub seed: u64,
    /// Correlated groups: the members (index into `items`, mean, σ) and the Cholesky factor L of
    /// the correlation (C = L Lᵀ).
    groups: Vec<CorrelatedDraw>,
    /// Every dispersion; the ungrouped ones are drawn in this (name) order after the groups.
    items: Vec<(String, Dispersion)>,
    grouped: Vec<bool>,
}

/// A correlated group ready to draw: the members (index into the plan's items, mean, σ) and the
/// Cholesky factor L of the correlation (C = L Lᵀ).
#[derive(Clone, Debug)]
struct CorrelatedDraw {
    members: Vec<(usize, f64, f64)>,
    l: DMatrix<f64>,
}

/// One drawn value: the dispersion's key, the target and how it combines.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// The key as written (`plant.B0`).
    pub key: String,
    /// What it changes.
    pub target: Target,
    /// How it combines with the nominal.
    pub mode: Mode,
    /// The draw.
    pub value: Value,
}

impl Draw {
    /// The dispersed value from the nominal one.
    pub fn apply(&self, nominal: Option<&Value>) -> Result<Value, String> {
        let key = &self.key;
        match (self.mode, &self.value, nominal) {
            (Mode::Set, v, _) => Ok(v.clone()),
            (_, _, None) => Err(format!("dispersion {key}: no nominal value to add to or scale")),
            (_, _, Some(Value::Bool(_) | Value::Int(_))) => Err(format!(
                "dispersion {key}: only Real parameters can be added to or scaled; use dist = \"choice\""
            )),
            (Mode::Add, d, Some(Value::Real(x))) => Ok(Value::Real(x + d.as_f64())),
            (Mode::Scale, d, Some(Value::Real(x))) => Ok(Value::Real(x * (1.0 + d.as_f64()))),
        }
    }
}

fn check_spec(key: &str, s: &Spec) -> Result<Dispersion, String> {
    let target = Target::parse(key)?;
    let bad = |what: &str| format!("dispersion {key}: {what}");
    let finite = |name: &str, v: Option<f64>| -> Result<f64, String> {
        let v = v.ok_or_else(|| bad(&format!("{} needs {name}", s.dist)))?;
        if v.is_finite() { Ok(v) } else { Err(bad(&format!("{name} = {v} must be finite"))) }
    };
    let allowed: &[&str] = match s.dist.as_str() {
        "normal" => &["sigma", "mean"],
        "uniform" => &["low", "high"],
        "choice" => &["values"],
        other => return Err(bad(&format!("dist = \"{other}\": normal, uniform or choice"))),
    };
    for (name, present) in [
        ("sigma", s.sigma.is_some()),
        ("mean", s.mean.is_some()),
        ("low", s.low.is_some()),
        ("high", s.high.is_some()),
        ("values", s.values.is_some()),
    ] {
        if present && !allowed.contains(&name) {
            return Err(bad(&format!("{name} does not apply to dist = \"{}\"", s.dist)));
        }
    }
    let dist = match s.dist.as_str() {
        "normal" => {
            let sigma = finite("sigma", s.sigma)?;
            if sigma < 0.0 {
                return Err(bad(&format!("sigma = {sigma} must not be negative")));
            }
            Dist::Normal { mean: s.mean.map_or(Ok(0.0), |m| finite("mean", Some(m)))?, sigma }
        }
        "uniform" => {
            let (low, high) = (finite("low", s.low)?, finite("high", s.high)?);
            if low > high {
                return Err(bad(&format!("low = {low} exceeds high = {high}")));
            }
            Dist::Uniform { low, high }
        }
        _ => {
            let values = s.values.clone().unwrap_or_default();
            if values.is_empty() {
                return Err(bad("choice needs a non-empty values list"));
            }
            Dist::Choice(values)
        }
    };
    let mode = match s.mode.as_deref() {
        None | Some("add") => Mode::Add,
        Some("scale") => Mode::Scale,
        Some("set") => Mode::Set,
        Some(other) => return Err(bad(&format!("mode = \"{other}\": add, scale or set"))),
    };
    if matches!(dist, Dist::Choice(_)) && s.mode.is_some() && mode != Mode::Set {
        return Err(bad("a choice sets the value: leave out mode or write mode = \"set\""));
    }
    let mode = if matches!(dist, Dist::Choice(_)) { Mode::Set } else { mode };
    if let (Target::Offset(_), Mode::Scale) = (&target, mode) {
        return Err(bad("the deputy offset is added to or set, not scaled (its nominal is often 0)"));
    }
    Ok(Dispersion { target, dist, mode })
}

impl Dispersions {
    /// Checks every dispersion and group.
    pub fn plan(&self) -> Result<Plan, String> {
        let mut items = Vec::new();
        for (key, spec) in &self.parameters {
            items.push((key.clone(), check_spec(key, spec)?));
        }
        let mut grouped = vec![false; items.len()];
        let mut groups = Vec::new();
        for (g, group) in self.correlated.iter().enumerate() {
            let n = group.names.len();
            let what = |m: String| format!("dispersions.correlated[{g}]: {m}");
            if n < 2 {
                return Err(what("a group needs at least two names".into()));
            }
            let mut members = Vec::new();
            for name in &group.names {
                let k = items
                    .iter()
                    .position(|(key, _)| key == name)
                    .ok_or_else(|| what(format!("{name} is not in dispersions.parameters")))?;
                let Dist::Normal { mean, sigma } = items[k].1.dist else {
                    return Err(what(format!("{name} must be dist = \"normal\" to be correlated")));
                };
                if grouped[k] {
                    return Err(what(format!("{name} is in two groups (or twice in one)")));
                }
                grouped[k] = true;
                members.push((k, mean, sigma));
            }
            if group.correlation.len() != n || group.correlation.iter().any(|r| r.len() != n) {
                return Err(what(format!("correlation must be {n}×{n}")));
            }
            let c = DMatrix::from_fn(n, n, |i, j| group.correlation[i][j]);
            for i in 0..n {
                if c[(i, i)] != 1.0 {
                    return Err(what(format!("correlation[{i}][{i}] = {} must be 1", c[(i, i)])));
                }
                for j in 0..n {
                    if !c[(i, j)].is_finite() || c[(i, j)] != c[(j, i)] || c[(i, j)].abs() > 1.0 {
                        return Err(what(format!(
                            "correlation[{i}][{j}] = {}: the matrix must be symmetric with entries in [-1, 1]",
                            c[(i, j)]
                        )));
                    }
                }
            }
            let l = c.cholesky().ok_or_else(|| what("correlation is not positive definite".into()))?.l();
            groups.push(CorrelatedDraw { members, l });
        }
        Ok(Plan { seed: self.seed, groups, items, grouped })
    }
}

impl Plan {
    /// The draws of run `run`: a function of (seed, run) only.
    pub fn draw(&self, run: u64) -> Vec<Draw> {
        let mut rng = ChaCha20Rng::seed_from_u64(self.seed);
        rng.set_stream(run);
        let mut values: Vec<Option<Value>> = vec![None; self.items.len()];
        for CorrelatedDraw { members, l } in &self.groups {
            let z: Vec<f64> = members.iter().map(|_| StandardNormal.sample(&mut rng)).collect();
            for (i, &(k, mean, sigma)) in members.iter().enumerate() {
                let x: f64 = (0..=i).map(|j| l[(i, j)] * z[j]).sum();
                values[k] = Some(Value::Real(mean + sigma * x));
            }
        }
        for (k, (_, d)) in self.items.iter().enumerate() {
            if self.grouped[k] {
                continue;
            }
            values[k] = Some(match &d.dist {
                Dist::Normal { mean, sigma } => {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    Value::Real(mean + sigma * z)
                }
                Dist::Uniform { low, high } => {
                    let u: f64 = rand_distr::StandardUniform.sample(&mut rng);
                    Value::Real(low + (high - low) * u)
                }
                Dist::Choice(list) => {
                    let u: f64 = rand_distr::StandardUniform.sample(&mut rng);
                    list[((u * list.len() as f64) as usize).min(list.len() - 1)].clone()
                }
            });
        }
        self.items
            .iter()
            .zip(values)
            .filter_map(|((key, d), v)| {
                v.map(|value| Draw { key: key.clone(), target: d.target.clone(), mode: d.mode, value })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Result<Plan, String> {
        let d: Dispersions = toml::from_str(text).map_err(|e| e.to_string())?;
        d.plan()
    }

    const TYPICAL: &str = r#"
seed = 7
[parameters]
"deputy_offset.x" = { dist = "normal", sigma = 2.0 }
"deputy_offset.y" = { dist = "normal", sigma = 3.0, mean = 1.0 }
"plant.B0" = { dist = "uniform", low = -0.05, high = 0.05, mode = "scale" }
"plant.field_model" = { dist = "choice", values = [0, 1, 2] }
[[correlated]]
names = ["deputy_offset.x", "deputy_offset.y"]
correlation = [[1.0, 0.6], [0.6, 1.0]]
"#;

    fn reals(p: &Plan, run: u64) -> Vec<f64> {
        p.draw(run).iter().map(|d| d.value.as_f64()).collect()
    }

    #[test]
    fn a_run_depends_on_seed_and_index_only() {
        let p = plan(TYPICAL).unwrap();
        assert_eq!(reals(&p, 41), reals(&plan(TYPICAL).unwrap(), 41));
        assert_ne!(reals(&p, 41), reals(&p, 42));
        let other_seed = plan(&TYPICAL.replace("seed = 7", "seed = 8")).unwrap();
        assert_ne!(reals(&p, 41), reals(&other_seed, 41));
    }

    #[test]
    fn moments_and_correlation_follow_the_specification() {
        let p = plan(TYPICAL).unwrap();
        let n = 20_000;
        let draws: Vec<Vec<f64>> = (0..n).map(|k| reals(&p, k)).collect();
        // Keys in name order: deputy_offset.x, deputy_offset.y, plant.B0, plant.field_model.
        let mean = |j: usize| draws.iter().map(|d| d[j]).sum::<f64>() / n as f64;
        let (mx, my) = (mean(0), mean(1));
        let cov = |a: usize, ma: f64, b: usize, mb: f64| {
            draws.iter().map(|d| (d[a] - ma) * (d[b] - mb)).sum::<f64>() / (n as f64 - 1.0)
        };
        let (sx, sy) = (cov(0, mx, 0, mx).sqrt(), cov(1, my, 1, my).sqrt());
        let rho = cov(0, mx, 1, my) / (sx * sy);
        // Sampling errors at n = 20000: σ/√n for means, σ/√(2n) for σ, (1 − ρ²)/√n for ρ; 4 of each.
        let tol = 4.0 / (n as f64).sqrt();
        assert!(mx.abs() < 2.0 * tol && (my - 1.0).abs() < 3.0 * tol, "means {mx} {my}");
        assert!((sx / 2.0 - 1.0).abs() < tol && (sy / 3.0 - 1.0).abs() < tol, "sigmas {sx} {sy}");
        assert!((rho - 0.6).abs() < 0.64 * tol, "correlation {rho}");
        let b: Vec<f64> = draws.iter().map(|d| d[2]).collect();
        assert!(b.iter().all(|x| (-0.05..0.05).contains(x)));
        assert!((b.iter().sum::<f64>() / n as f64).abs() < 0.1 / (12.0 * n as f64).sqrt() * 4.0);
        for v in 0..3 {
            let share = draws.iter().filter(|d| d[3] == v as f64).count() as f64 / n as f64;
            assert!(
                (share - 1.0 / 3.0).abs() < 4.0 * (2.0f64 / 9.0 / n as f64).sqrt(),
                "choice {v}: {share}"
            );
        }
    }

    #[test]
    fn draws_combine_with_the_nominal() {
        let d = |mode, value: f64| Draw {
            key: "plant.B0".into(),
            target: Target::Plant("B0".into()),
            mode,
            value: Value::Real(value),
        };
        assert_eq!(d(Mode::Add, 0.5).apply(Some(&Value::Real(2.0))), Ok(Value::Real(2.5)));
        assert_eq!(d(Mode::Scale, 0.5).apply(Some(&Value::Real(2.0))), Ok(Value::Real(3.0)));
        assert_eq!(d(Mode::Set, 0.5).apply(None), Ok(Value::Real(0.5)));
        assert!(d(Mode::Add, 0.5).apply(None).unwrap_err().contains("plant.B0"));
        assert!(d(Mode::Scale, 0.5).apply(Some(&Value::Int(1))).unwrap_err().contains("choice"));
    }

    #[test]
    fn bad_tables_are_refused_by_name() {
        for (text, needle) in [
            (
                "seed = 1\n[parameters]\n\"plant.B0\" = { dist = \"gauss\", sigma = 1.0 }",
                "normal, uniform or choice",
            ),
            ("seed = 1\n[parameters]\n\"plant.B0\" = { dist = \"normal\" }", "needs sigma"),
            ("seed = 1\n[parameters]\n\"plant.B0\" = { dist = \"normal\", sigma = -1.0 }", "negative"),
            (
                "seed = 1\n[parameters]\n\"plant.B0\" = { dist = \"uniform\", low = 2.0, high = 1.0 }",
                "exceeds",
            ),
            (
                "seed = 1\n[parameters]\n\"plant.B0\" = { dist = \"uniform\", sigma = 1.0, low = 0.0, high = 1.0 }",
                "does not apply",
            ),
            ("seed = 1\n[parameters]\n\"B0\" = { dist = \"normal\", sigma = 1.0 }", "plant.NAME"),
            ("seed = 1\n[parameters]\n\"deputy_offset.w\" = { dist = \"normal\", sigma = 1.0 }", "axes"),
            (
                "seed = 1\n[parameters]\n\"deputy_offset.x\" = { dist = \"normal\", sigma = 1.0, mode = \"scale\" }",
                "not scaled",
            ),
            ("seed = 1\n[parameters]\n\"plant.x\" = { dist = \"choice\", values = [] }", "non-empty"),
            (
                "seed = 1\n[parameters]\n\"plant.a\" = { dist = \"normal\", sigma = 1.0 }\n\"plant.b\" = { dist = \"normal\", sigma = 1.0 }\n[[correlated]]\nnames = [\"plant.a\", \"plant.b\"]\ncorrelation = [[1.0, 1.5], [1.5, 1.0]]",
                "[-1, 1]",
            ),
            (
                "seed = 1\n[parameters]\n\"plant.a\" = { dist = \"normal\", sigma = 1.0 }\n\"plant.b\" = { dist = \"uniform\", low = 0.0, high = 1.0 }\n[[correlated]]\nnames = [\"plant.a\", \"plant.b\"]\ncorrelation = [[1.0, 0.5], [0.5, 1.0]]",
                "plant.b must be dist = \"normal\"",
            ),
            (
                "seed = 1\n[parameters]\n\"plant.a\" = { dist = \"normal\", sigma = 1.0 }\n\"plant.b\" = { dist = \"normal\", sigma = 1.0 }\n\"plant.c\" = { dist = \"normal\", sigma = 1.0 }\n[[correlated]]\nnames = [\"plant.a\", \"plant.b\", \"plant.c\"]\ncorrelation = [[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]]",
                "positive definite",
            ),
        ] {
            let e = plan(text).expect_err(text);
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
