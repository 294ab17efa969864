//! The `Model` trait every FMU model implements, and its variable table: the single source of
//! truth for value references, the modelDescription and get/set dispatch.
//!
//! Nothing here is FMI-version specific: the FMI 2.0 and FMI 3.0 layers are written over it.

use super::bytes::{ByteReader, ByteWriter};
use super::log::Logger;
use super::status::ModelError;

/// Causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Fixed before the run (set before or during initialization).
    Parameter,
    /// Set by the master at communication points.
    Input,
    /// Computed by the model.
    Output,
    /// Computed by the model, not meant for wiring (continuous states and their derivatives).
    Local,
}

impl Causality {
    /// Parameters and inputs: what an importer sets, and what an FMU state stores.
    pub fn is_settable(self) -> bool {
        matches!(self, Causality::Parameter | Causality::Input)
    }
}

/// Which inputs an output depends on at the same communication point (direct feedthrough).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Feedthrough {
    /// Depends on the model's internal state only.
    None,
    /// Depends on these inputs (by name).
    Inputs(&'static [&'static str]),
    /// Depends on every input.
    All,
}

/// Which outputs a change of a variable makes out of date (derived from the table's
/// [`Feedthrough`] declarations when it is built, so the lazy refresh follows the dependencies the
/// modelDescription publishes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stale {
    /// None: no output depends on the variable at the same point (e.g. an impulse command that
    /// acts only when the next step or event applies it).
    Nothing,
    /// The direct-feedthrough outputs ([`Model::update_feedthrough`]).
    Feedthrough,
    /// Every output ([`Model::update_outputs`]): parameters, and variables that are not inputs.
    All,
}

/// Getter of a Real variable: component `usize` of the quantity.
pub type GetReal<M> = fn(&M, usize) -> f64;
/// Setter of a Real variable.
pub type SetReal<M> = fn(&mut M, usize, f64);
/// Getter of an Integer or Boolean variable.
pub type GetInt<M> = fn(&M) -> i64;
/// Setter of an Integer or Boolean variable.
pub type SetInt<M> = fn(&mut M, i64);
/// Getter of a [`Run`]: the model's storage of all its values, in value-reference order.
pub type GetRun<M> = fn(&M) -> &[f64];
/// Setter of a [`Run`]: the same storage, writable.
pub type SetRun<M> = fn(&mut M) -> &mut [f64];

/// A run of consecutive Real value references that the model stores together as one slice (e.g.
/// the x/y/z components of one vector field). A get or set of several of them in value-reference
/// order is then one access and one copy instead of one getter or setter call per value; the
/// per-value accessors of [`Kind::Real`] stay the reference (modelDescription start values, FMU
/// states, [`Variable::value`]) and give the same values.
pub struct Run<M> {
    /// The run's values.
    pub get: GetRun<M>,
    /// The run's values, writable (None: the variables are not settable).
    pub set: Option<SetRun<M>>,
    /// Position of this variable in the run (its value reference minus the run's first).
    pub offset: usize,
    /// Number of variables in the run.
    pub len: usize,
}

impl<M> Clone for Run<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Run<M> {}

/// Type-specific part of a variable.
pub enum Kind<M> {
    /// fmi2Real / fmi3Float64.
    Real {
        unit: &'static str,
        min: Option<f64>,
        max: Option<f64>,
        get: GetReal<M>,
        set: Option<SetReal<M>>,
        index: usize,
        /// The run of value references this variable belongs to, if the model stores them
        /// together (declared with [`Table::run`]).
        run: Option<Run<M>>,
    },
    /// fmi2Integer / fmi3Int64.
    Integer { min: Option<i64>, max: Option<i64>, get: GetInt<M>, set: Option<SetInt<M>> },
    /// fmi2Boolean / fmi3Boolean.
    Boolean { get: GetInt<M>, set: Option<SetInt<M>> },
}

/// Base type of a variable, for type-checked access by value reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseType {
    /// Real.
    Real,
    /// Integer.
    Integer,
    /// Boolean.
    Boolean,
}

/// One scalar variable. Its value reference is its position in the table.
pub struct Variable<M> {
    /// Name as it appears in the modelDescription.
    pub name: String,
    /// One-line description with the meaning and frame.
    pub description: String,
    /// Causality.
    pub causality: Causality,
    /// Continuous (Real inputs and outputs) or discrete.
    pub discrete: bool,
    /// For outputs: which inputs feed through.
    pub feedthrough: Feedthrough,
    /// For a state derivative: the value reference of its continuous state.
    pub derivative_of: Option<usize>,
    /// Scale of a continuous state for the importer's error control.
    pub nominal: Option<f64>,
    /// Type, unit, range and accessors.
    pub kind: Kind<M>,
    /// What setting this variable makes out of date (set by [`Table::build`]).
    pub on_set: Stale,
}

impl<M> Variable<M> {
    /// The value in `m` as f64 (Integer and Boolean converted).
    pub fn value(&self, m: &M) -> f64 {
        match self.kind {
            Kind::Real { get, index, .. } => get(m, index),
            Kind::Integer { get, .. } | Kind::Boolean { get, .. } => get(m) as f64,
        }
    }

    /// Sets the value in `m` from an f64 (Integer and Boolean truncated; no range check, which
    /// is the model's at initialization); false for a variable without a setter.
    pub fn set_value(&self, m: &mut M, v: f64) -> bool {
        match self.kind {
            Kind::Real { set: Some(set), index, .. } => set(m, index, v),
            Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => set(m, v as i64),
            _ => return false,
        }
        true
    }

    /// Base type of the variable.
    pub fn base_type(&self) -> BaseType {
        match self.kind {
            Kind::Real { .. } => BaseType::Real,
            Kind::Integer { .. } => BaseType::Integer,
            Kind::Boolean { .. } => BaseType::Boolean,
        }
    }
}

/// Default experiment written into the modelDescription.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    /// Start time [s].
    pub start: f64,
    /// Stop time [s].
    pub stop: f64,
    /// Communication step [s].
    pub step: f64,
}

/// What an event-mode update of a model's discrete states did (fmi3UpdateDiscreteStates).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DiscreteUpdate {
    /// Outputs that other units read changed discretely: the importer should iterate again.
    pub needs_update: bool,
    /// The continuous state jumped (e.g. an impulse was applied).
    pub state_jumped: bool,
    /// The model cannot go on (e.g. a spacecraft hit the Earth); it logged why.
    pub terminate: bool,
}

/// A co-simulation model: plain Rust, no FFI. The FMI layer drives it through this trait.
pub trait Model: Sized + Send + 'static {
    /// modelIdentifier (also the shared library's file name inside the FMU).
    const IDENTIFIER: &'static str;
    /// One-line description of the model.
    const DESCRIPTION: &'static str;
    /// Default experiment.
    const EXPERIMENT: DefaultExperiment;

    /// A model with every parameter and input at its start value.
    fn new() -> Self;
    /// The variable table (built once).
    fn variables() -> &'static [Variable<Self>];
    /// The variable of this name.
    fn variable(name: &str) -> Option<&'static Variable<Self>> {
        Self::variables().iter().find(|v| v.name == name)
    }
    /// Validates the parameters and prepares the run from `start_time` to `stop_time` (None: not
    /// known). Errors name the offending variable.
    fn initialize(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &dyn Logger,
    ) -> Result<(), ModelError>;
    /// Advances from t to t + h with the current inputs; the outputs of t are current when it is called.
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError>;
    /// Recomputes outputs after parameters or the state changed (called lazily before a get, at
    /// most once per change).
    fn update_outputs(&mut self) {}
    /// Recomputes the direct-feedthrough outputs after an input they depend on changed (called
    /// lazily before a get instead of [`Model::update_outputs`] when only such inputs changed
    /// since the last full update); must leave every output as `update_outputs` would. Default:
    /// all of them.
    fn update_feedthrough(&mut self) {
        self.update_outputs()
    }
    /// Event mode at the current time: acts on the discrete inputs and events due now (the
    /// outputs are current when it is called).
    fn update_discrete_states(&mut self, _log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        Ok(DiscreteUpdate::default())
    }
    /// Time of the next event after the current point (e.g. an impulse), if any; the outputs are
    /// current when it is called.
    fn next_event_time(&self) -> Option<f64> {
        None
    }
    /// Model Exchange: the number of continuous states (0: a co-simulation-only model). Their
    /// order is the order of the derivative variables in the table.
    const CONTINUOUS_STATES: usize = 0;
    /// Model Exchange: the number of event indicators.
    const EVENT_INDICATORS: usize = 0;
    /// Model Exchange: the value references of the event-indicator variables (FMI 3).
    fn event_indicator_variables() -> &'static [&'static str] {
        &[]
    }
    /// Model Exchange: writes the continuous states (initialized model).
    fn continuous_states(&self, _x: &mut [f64]) -> Result<(), ModelError> {
        Err("this model has no continuous states".into())
    }
    /// Model Exchange: sets the continuous states (finite, checked by the caller).
    fn set_continuous_states(&mut self, _x: &[f64]) -> Result<(), ModelError> {
        Err("this model has no continuous states".into())
    }
    /// Model Exchange: sets the time.
    fn set_time(&mut self, _t: f64) -> Result<(), ModelError> {
        Err("this model has no continuous states".into())
    }
    /// Model Exchange: the state derivatives at the current time, states and inputs.
    fn derivatives(&self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Err("this model has no continuous states".into())
    }
    /// Model Exchange: the event indicators (an event where one changes sign).
    fn event_indicators(&self, _z: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    /// Writes the internal state that the parameters and inputs do not determine.
    fn save_internal(&self, w: &mut ByteWriter);
    /// Restores what `save_internal` wrote (parameters and inputs are already set).
    /// `previous` is the instance being overwritten: a model may take expensive derived data from
    /// it when its parameters are the same (e.g. a Riccati solution).
    fn load_internal(&mut self, r: &mut ByteReader, previous: &mut Self) -> Result<(), ModelError>;
}

/// Builds a variable table with the naming and description conventions of the project.
pub struct Table<M> {
    vars: Vec<Variable<M>>,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl<M> Default for Table<M> {
    fn default() -> Self {
        Self { vars: Vec::new() }
    }
}

impl<M> Table<M> {
    /// The finished table, with [`Variable::on_set`] derived from the feedthrough declarations:
    /// an input no variable depends on (by name or through [`Feedthrough::All`]) makes nothing
    /// stale, one that some depend on the feedthrough outputs, anything else every output.
    pub fn build(mut self) -> Vec<Variable<M>> {
        let all = self.vars.iter().any(|v| v.feedthrough == Feedthrough::All);
        let named: Vec<&'static str> = self
            .vars
            .iter()
            .flat_map(|v| match v.feedthrough {
                Feedthrough::Inputs(names) => names,
                _ => &[],
            })
            .copied()
            .collect();
        for v in &mut self.vars {
            v.on_set = match v.causality {
                Causality::Input if all || named.contains(&v.name.as_str()) => Stale::Feedthrough,
                Causality::Input => Stale::Nothing,
                _ => Stale::All,
            };
        }
        // The block path checks the first variable of a run for all of it: what setting one
        // makes stale must be the same for each.
        for w in self.vars.windows(2) {
            if let (Kind::Real { run: Some(a), .. }, Kind::Real { run: Some(b), .. }) =
                (&w[0].kind, &w[1].kind)
                && b.offset == a.offset + 1
            {
                assert_eq!(
                    w[0].on_set, w[1].on_set,
                    "run: {} and {} make different outputs stale",
                    w[0].name, w[1].name
                );
            }
        }
        self.vars
    }

    fn push(
        &mut self,
        name: String,
        description: String,
        causality: Causality,
        discrete: bool,
        kind: Kind<M>,
    ) {
        assert!(self.vars.iter().all(|v| v.name != name), "duplicate variable {name}");
        self.vars.push(Variable {
            name,
            description,
            causality,
            discrete,
            feedthrough: Feedthrough::None,
            derivative_of: None,
            nominal: None,
            kind,
            on_set: Stale::All,
        });
    }

    /// A Real parameter with optional range.
    #[allow(clippy::too_many_arguments)]
    pub fn real_param(
        &mut self,
        name: &str,
        unit: &'static str,
        description: &str,
        min: Option<f64>,
        max: Option<f64>,
        get: GetReal<M>,
        set: SetReal<M>,
    ) -> &mut Self {
        let kind = Kind::Real { unit, min, max, get, set: Some(set), index: 0, run: None };
        self.push(name.into(), description.into(), Causality::Parameter, false, kind);
        self
    }

    /// Three Real components `<name>_x/_y/_z` of one vector quantity.
    #[allow(clippy::too_many_arguments)]
    pub fn real_vec3(
        &mut self,
        name: &str,
        unit: &'static str,
        description: &str,
        causality: Causality,
        discrete: bool,
        get: GetReal<M>,
        set: Option<SetReal<M>>,
    ) -> &mut Self {
        for (k, axis) in AXES.iter().enumerate() {
            let kind = Kind::Real { unit, min: None, max: None, get, set, index: k, run: None };
            self.push(
                format!("{name}_{axis}"),
                format!("{description}, {axis} component"),
                causality,
                discrete,
                kind,
            );
        }
        self
    }

    /// A scalar Real input or output.
    pub fn real(
        &mut self,
        name: &str,
        unit: &'static str,
        description: &str,
        causality: Causality,
        get: GetReal<M>,
        set: Option<SetReal<M>>,
    ) -> &mut Self {
        let kind = Kind::Real { unit, min: None, max: None, get, set, index: 0, run: None };
        self.push(name.into(), description.into(), causality, false, kind);
        self
    }

    /// An Integer variable.
    #[allow(clippy::too_many_arguments)]
    pub fn integer(
        &mut self,
        name: &str,
        description: &str,
        causality: Causality,
        min: Option<i64>,
        max: Option<i64>,
        get: GetInt<M>,
        set: Option<SetInt<M>>,
    ) -> &mut Self {
        self.push(name.into(), description.into(), causality, true, Kind::Integer { min, max, get, set });
        self
    }

    /// A Boolean variable.
    pub fn boolean(
        &mut self,
        name: &str,
        description: &str,
        causality: Causality,
        get: GetInt<M>,
        set: Option<SetInt<M>>,
    ) -> &mut Self {
        self.push(name.into(), description.into(), causality, true, Kind::Boolean { get, set });
        self
    }

    /// Marks the variables added last (`count` of them) as discrete-time.
    pub fn discrete(&mut self, count: usize) -> &mut Self {
        let n = self.vars.len();
        for v in &mut self.vars[n - count..] {
            v.discrete = true;
        }
        self
    }

    /// Declares the variables added last (`count` of them) as the derivatives of the `count`
    /// variables that start with `state` (e.g. `der(r_c_x)` of `r_c_x`).
    pub fn derivatives_of(&mut self, count: usize, state: &str) -> &mut Self {
        let first = self
            .vars
            .iter()
            .position(|v| v.name.starts_with(state))
            .unwrap_or_else(|| panic!("no state {state}"));
        let n = self.vars.len();
        for (k, v) in self.vars[n - count..].iter_mut().enumerate() {
            v.derivative_of = Some(first + k);
        }
        self
    }

    /// Declares the nominal magnitude of the variables added last (`count` of them).
    pub fn nominal(&mut self, count: usize, value: f64) -> &mut Self {
        let n = self.vars.len();
        for v in &mut self.vars[n - count..] {
            v.nominal = Some(value);
        }
        self
    }

    /// Declares the Real variables added last (`count` of them, consecutive value references) as
    /// one [`Run`] stored in the model as the slice `get` returns (writable through `set`), for
    /// the block path of get and set. They must share causality and variability, and be settable
    /// exactly when `set` is given; element k of the slice must be the value the k-th variable's
    /// own getter returns (tests/fmi_runs.rs checks every run of both models).
    pub fn run(&mut self, count: usize, get: GetRun<M>, set: Option<SetRun<M>>) -> &mut Self {
        let n = self.vars.len();
        assert!(count >= 1 && count <= n, "a run of {count} variables");
        let first = &self.vars[n - count];
        let (causality, discrete, name) = (first.causality, first.discrete, first.name.clone());
        for (offset, v) in self.vars[n - count..].iter_mut().enumerate() {
            assert!(
                v.causality == causality && v.discrete == discrete,
                "run from {name}: {} has another causality or variability",
                v.name
            );
            match &mut v.kind {
                Kind::Real { set: each, run, .. } => {
                    assert_eq!(each.is_some(), set.is_some(), "run: {} settable one way only", v.name);
                    *run = Some(Run { get, set, offset, len: count });
                }
                _ => panic!("run: {} is not a Real", v.name),
            }
        }
        self
    }

    /// Declares the feedthrough of the variables added last (`count` of them).
    pub fn feedthrough(&mut self, count: usize, f: Feedthrough) -> &mut Self {
        let n = self.vars.len();
        for v in &mut self.vars[n - count..] {
            v.feedthrough = f.clone();
        }
        self
    }
}
