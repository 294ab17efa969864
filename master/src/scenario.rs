//! Scenarios as data: a TOML file names FMU parameter values for the plant and (optionally) the
//! controller, the horizon and the communication step. Masters read it; nothing is compiled in.

use crate::dispersions::{Dispersions, Target};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A parameter value as written in the scenario file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Value {
    /// Boolean parameter.
    Bool(bool),
    /// Integer parameter.
    Int(i64),
    /// Real parameter.
    Real(f64),
}

impl Value {
    /// The value as a Real (integers widen).
    pub fn as_f64(&self) -> f64 {
        match *self {
            Value::Bool(b) => b as i64 as f64,
            Value::Int(i) => i as f64,
            Value::Real(x) => x,
        }
    }
}

/// A co-simulation scenario.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used for output folders).
    pub name: String,
    /// What the scenario reproduces.
    pub description: String,
    /// Horizon in chief orbital periods (Keplerian period of `plant.chief_a`).
    pub orbits: f64,
    /// Communication step [s].
    pub comm_step: f64,
    /// Constant specific charge for open-loop runs [C/kg] (ignored when a controller is present).
    #[serde(default)]
    pub open_loop_q_m: f64,
    /// Plant FMU parameters by variable name.
    #[serde(default)]
    pub plant: BTreeMap<String, Value>,
    /// Controller FMU parameters by variable name; absent for an open-loop run.
    pub controller: Option<BTreeMap<String, Value>>,
    /// With a controller: the deputy starts on the controller's reference plus this offset
    /// [δρ_H0 (m); δρ̇_H0 (m/s)] (paper 2, Sec. 4.1). Without one, the plant's own parameters hold.
    #[serde(default)]
    pub deputy_offset: [f64; 6],
    /// The paper's reported figures, for the side-by-side table (name -> value).
    #[serde(default)]
    pub paper: BTreeMap<String, f64>,
    /// Monte Carlo dispersions (see [`crate::dispersions`]); applied by [`Scenario::disperse`].
    pub dispersions: Option<Dispersions>,
}

impl Scenario {
    /// Parses and checks a scenario file's text.
    pub fn parse(text: &str) -> Result<Scenario, String> {
        let s: Scenario = toml::from_str(text).map_err(|e| e.to_string())?;
        if !(s.orbits > 0.0 && s.orbits.is_finite()) {
            return Err(format!("orbits = {} must be positive", s.orbits));
        }
        if !(s.comm_step > 0.0 && s.comm_step.is_finite()) {
            return Err(format!("comm_step = {} must be positive", s.comm_step));
        }
        if let Some(d) = &s.dispersions {
            d.plan()?;
        }
        Ok(s)
    }

    /// Reads a scenario file.
    pub fn load(path: &std::path::Path) -> Result<Scenario, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Applies `plant.NAME=VALUE` or `controller.NAME=VALUE` (VALUE: true/false, an integer or a
    /// real, as in the scenario file).
    pub fn apply_override(&mut self, text: &str) -> Result<(), String> {
        let (key, value) =
            text.split_once('=').ok_or_else(|| format!("override {text}: expected FMU.NAME=VALUE"))?;
        let value: Value =
            toml::from_str::<std::collections::BTreeMap<String, Value>>(&format!("v = {value}"))
                .map_err(|e| format!("override {text}: {e}"))?
                .remove("v")
                .expect("parsed key");
        match key.split_once('.') {
            Some(("plant", name)) => self.plant.insert(name.to_string(), value),
            Some(("controller", name)) => self
                .controller
                .as_mut()
                .ok_or("override of a controller parameter in an open-loop scenario")?
                .insert(name.to_string(), value),
            _ => return Err(format!("override {text}: the name must start with plant. or controller.")),
        };
        Ok(())
    }

    /// Applies run `run`'s dispersions to the parameters and the deputy offset. `start` gives an
    /// FMU parameter's start value (its modelDescription's) where the scenario sets none. Returns
    /// the dispersed values by key (`plant.B0` → value).
    pub fn disperse(
        &mut self,
        run: u64,
        start: impl Fn(&Target) -> Option<Value>,
    ) -> Result<BTreeMap<String, Value>, String> {
        let plan =
            self.dispersions.as_ref().ok_or("--run needs a [dispersions] table in the scenario")?.plan()?;
        let mut out = BTreeMap::new();
        for d in plan.draw(run) {
            let value = match &d.target {
                Target::Plant(n) => {
                    let v = d.apply(self.plant.get(n).cloned().or_else(|| start(&d.target)).as_ref())?;
                    self.plant.insert(n.clone(), v.clone());
                    v
                }
                Target::Controller(n) => {
                    let c = self
                        .controller
                        .as_mut()
                        .ok_or_else(|| format!("dispersion {}: the scenario has no controller", d.key))?;
                    let v = d.apply(c.get(n).cloned().or_else(|| start(&d.target)).as_ref())?;
                    c.insert(n.clone(), v.clone());
                    v
                }
                Target::Shared(n) => {
                    let c = self
                        .controller
                        .as_mut()
                        .ok_or_else(|| format!("dispersion {}: the scenario has no controller", d.key))?;
                    let (p, q) = (self.plant.get(n), c.get(n));
                    if p.is_some() && q.is_some() && p != q {
                        return Err(format!(
                            "dispersion {}: plant.{n} = {p:?} and controller.{n} = {q:?} differ; disperse each alone",
                            d.key
                        ));
                    }
                    let nominal = p.or(q).cloned().or_else(|| start(&Target::Plant(n.clone())));
                    let v = d.apply(nominal.as_ref())?;
                    c.insert(n.clone(), v.clone());
                    self.plant.insert(n.clone(), v.clone());
                    v
                }
                Target::Offset(k) => {
                    let v = d.apply(Some(&Value::Real(self.deputy_offset[*k])))?;
                    self.deputy_offset[*k] = v.as_f64();
                    v
                }
            };
            out.insert(d.key, value);
        }
        Ok(out)
    }

    /// The chief's Keplerian period from the scenario's plant parameters (defaults otherwise).
    pub fn chief_period(&self) -> f64 {
        let d = lorentz_formation::models::plant::PlantParams::default();
        let a = self.plant.get("chief_a").map_or(d.chief.a, Value::as_f64);
        let mu = self.plant.get("mu").map_or(d.gravity.mu, Value::as_f64);
        lorentz_formation::astro::kepler::period(mu, a)
    }
}
