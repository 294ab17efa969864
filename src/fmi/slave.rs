//! A model behind a version-neutral, object-safe interface: typed get/set by value reference,
//! lazy output refresh, and the body of its FMU-state bytes (parameters, inputs, internal state).

use super::bytes::{ByteReader, ByteWriter};
use super::log::Logger;
use super::model::{BaseType, Causality, DiscreteUpdate, Kind, Model, Run, Stale, Variable};
use super::status::ModelError;
use std::sync::Arc;

/// Which variables may be set now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetScope {
    /// Before the end of initialization: parameters and inputs.
    ParametersAndInputs,
    /// While stepping or in event mode: inputs only.
    InputsOnly,
    /// Model Exchange continuous-time mode: continuous inputs only (discrete ones change at events).
    ContinuousInputs,
}

/// What the instance core calls on a model instance.
pub trait Slave: Send {
    /// modelIdentifier.
    fn identifier(&self) -> &'static str;
    /// The GUID / instantiation token of the model's modelDescriptions.
    fn guid(&self) -> &str;
    /// Number of variables in the table (value references are 0..count).
    fn variable_count(&self) -> usize;
    /// Reads Reals (one dynamic dispatch for the whole call).
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ModelError>;
    /// Writes Reals (NaN and infinities refused).
    fn set_reals(&mut self, vrs: &[u32], values: &[f64], scope: SetScope) -> Result<(), ModelError>;
    /// Reads Integers or Booleans (as 0/1).
    fn get_ints(&mut self, vrs: &[u32], out: &mut [i64], ty: BaseType) -> Result<(), ModelError>;
    /// Writes Integers or Booleans.
    fn set_ints(
        &mut self,
        vrs: &[u32],
        values: &[i64],
        ty: BaseType,
        scope: SetScope,
    ) -> Result<(), ModelError>;
    /// Validates parameters and prepares the run (skipped when nothing changed since last time).
    fn initialize(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &dyn Logger,
    ) -> Result<(), ModelError>;
    /// Advances one communication step.
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError>;
    /// Event mode: acts on discrete inputs and events due now.
    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError>;
    /// Time of the next event after the current point.
    fn next_event_time(&mut self) -> Option<f64>;
    /// Model Exchange: number of continuous states and of event indicators.
    fn me_sizes(&self) -> (usize, usize);
    /// Model Exchange: reads the continuous states.
    fn continuous_states(&mut self, x: &mut [f64]) -> Result<(), ModelError>;
    /// Model Exchange: sets the continuous states.
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError>;
    /// Model Exchange: sets the time.
    fn set_time(&mut self, t: f64) -> Result<(), ModelError>;
    /// Model Exchange: the state derivatives.
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError>;
    /// Model Exchange: nominal magnitudes of the states.
    fn nominals(&self, x: &mut [f64]);
    /// Model Exchange: the event indicators.
    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), ModelError>;
    /// Back to the state right after instantiation.
    fn reset(&mut self);
    /// A fresh instance of the same model (to validate state bytes without touching this one).
    fn fresh(&self) -> Box<dyn Slave>;
    /// Serializes parameters, inputs and internal state (the body of an FMU state).
    fn save(&self, w: &mut ByteWriter);
    /// Restores what `save` wrote (all of `r`); on error the instance is unchanged.
    fn load(&mut self, r: &mut ByteReader) -> Result<(), ModelError>;
}

fn non_finite(name: &str, value: f64) -> ModelError {
    format!(
        "{name} = {value} is not finite: the model cannot compute it from the current parameters, inputs and state (e.g. a measured orbit that is not bound)"
    )
    .into()
}

fn finite_vector(what: &str, x: &[f64]) -> Result<(), ModelError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(non_finite(&format!("{what} {k}"), x[k])),
        None => Ok(()),
    }
}

/// The [`Slave`] over a concrete [`Model`].
pub struct ModelSlave<M: Model> {
    model: M,
    vars: &'static [Variable<M>],
    /// The modelDescriptions' GUID (stamped into every state; computed once per model).
    guid: Arc<str>,
    /// Which outputs changed since the last refresh (the largest [`Variable::on_set`] of what
    /// was set; every output after a step, an event or a state change).
    stale: Stale,
    prepared: bool,
}

/// The error of a value reference that is out of range or of another type (off the hot path).
#[cold]
#[inline(never)]
fn bad_reference<M>(vars: &[Variable<M>], vr: u32, ty: BaseType) -> ModelError {
    match vars.get(vr as usize) {
        None => format!("unknown value reference {vr}").into(),
        Some(v) => format!("value reference {vr} ({}) is a {:?}, not a {ty:?}", v.name, v.base_type()).into(),
    }
}

/// Why `v` cannot be set in `scope` (off the hot path; only called when it cannot).
#[cold]
#[inline(never)]
fn not_settable<M>(v: &Variable<M>, scope: SetScope) -> ModelError {
    match (v.causality, scope) {
        (Causality::Output, _) => format!("{} is an output and cannot be set", v.name).into(),
        (Causality::Local, _) => {
            format!("{} is a local variable of the model and cannot be set", v.name).into()
        }
        (Causality::Input, SetScope::ContinuousInputs) if v.discrete => {
            format!("{} is a discrete input: set it in event mode, not in continuous-time mode", v.name)
                .into()
        }
        (Causality::Parameter, SetScope::InputsOnly | SetScope::ContinuousInputs) => {
            format!("{} is a fixed parameter and cannot be set after initialization", v.name).into()
        }
        _ => format!("{} cannot be set", v.name).into(),
    }
}

/// A non-finite value given for `v` (off the hot path).
#[cold]
#[inline(never)]
fn refused<M>(v: &Variable<M>, value: f64) -> ModelError {
    format!("{} = {value} refused: not a finite number", v.name).into()
}

/// A non-finite value computed for `v` (off the hot path).
#[cold]
#[inline(never)]
fn non_finite_output<M>(v: &Variable<M>, value: f64) -> ModelError {
    non_finite(&v.name, value)
}

/// Whether `v` may be set in `scope`: parameters before the end of initialization, inputs
/// always except discrete ones in continuous-time mode; outputs and locals never.
#[inline]
fn settable<M>(v: &Variable<M>, scope: SetScope) -> bool {
    match v.causality {
        Causality::Input => !(v.discrete && scope == SetScope::ContinuousInputs),
        Causality::Parameter => scope == SetScope::ParametersAndInputs,
        Causality::Output | Causality::Local => false,
    }
}

impl<M: Model> ModelSlave<M> {
    /// A fresh instance at the default values.
    pub fn new(guid: Arc<str>) -> Self {
        Self { model: M::new(), vars: M::variables(), guid, stale: Stale::All, prepared: false }
    }

    /// Brings the outputs up to date: all of them after a step or state change, the
    /// feedthrough ones after an input change they depend on, nothing otherwise.
    fn refresh(&mut self) {
        match std::mem::replace(&mut self.stale, Stale::Nothing) {
            Stale::All => self.model.update_outputs(),
            Stale::Feedthrough => self.model.update_feedthrough(),
            Stale::Nothing => {}
        }
    }

    /// Sets `values` in value-reference order, each value reference looked up and checked once
    /// (range, type, causality in `scope`, then `set`'s own checks); what was set before an
    /// error stays set and is marked, as after an error the importer must treat the values as
    /// undefined. `set` gets the variable of `vrs[0]` with the rest of the call (`vrs`, `values`
    /// from that one on) and sets as many of them as it can in one go (one, or what the call
    /// holds of a [`Run`]): it returns how many it set, and the error that stopped it, if any.
    fn set_each<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        ty: BaseType,
        scope: SetScope,
        mut set: impl FnMut(&mut M, &'static Variable<M>, &[u32], &[T]) -> (usize, Result<(), ModelError>),
    ) -> Result<(), ModelError> {
        let vars = self.vars;
        let n = vrs.len().min(values.len());
        let (mut stale, mut parameter) = (Stale::Nothing, false);
        let mut result = Ok(());
        let mut i = 0;
        while i < n {
            let vr = vrs[i];
            let v = match vars.get(vr as usize) {
                Some(v) if v.base_type() == ty => v,
                _ => {
                    result = Err(bad_reference(vars, vr, ty));
                    break;
                }
            };
            // The variables of a run share causality, variability and what setting them makes
            // stale (checked when the table is built): this check holds for all that `set` sets.
            if !settable(v, scope) {
                result = Err(not_settable(v, scope));
                break;
            }
            let (done, r) = set(&mut self.model, v, &vrs[i..n], &values[i..n]);
            if done > 0 {
                stale = stale.max(v.on_set);
                parameter |= v.causality == Causality::Parameter;
            }
            if let Err(e) = r {
                result = Err(e);
                break;
            }
            debug_assert!(done > 0, "a set without error sets at least one value");
            i += done.max(1);
        }
        self.stale = self.stale.max(stale);
        if parameter {
            self.prepared = false;
        }
        result
    }
}

/// Whether the value reference after `vrs[i]` (of the call's first `n`) is the next one of the
/// run `vrs[i]` is at `offset` of (`len` long): only then does the block path pay (a value alone
/// takes the per-value path, which is shorter for one).
#[inline]
fn continues(vrs: &[u32], i: usize, n: usize, offset: usize, len: usize) -> bool {
    offset + 1 < len && i + 1 < n && vrs[i + 1] as usize == vrs[i] as usize + 1
}

impl<M: Model> Slave for ModelSlave<M> {
    fn identifier(&self) -> &'static str {
        M::IDENTIFIER
    }

    fn guid(&self) -> &str {
        &self.guid
    }

    fn variable_count(&self) -> usize {
        self.vars.len()
    }

    /// A value the model could not compute (NaN or infinite) is an error, never an OK result.
    /// Value references that continue a [`Run`] are copied from its slice in one go.
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ModelError> {
        self.refresh();
        let (vars, model) = (self.vars, &self.model);
        let n = vrs.len().min(out.len());
        let mut i = 0;
        while i < n {
            let vr = vrs[i];
            let Some(v @ Variable { kind: Kind::Real { get, index, run, .. }, .. }) = vars.get(vr as usize)
            else {
                return Err(bad_reference(vars, vr, BaseType::Real));
            };
            if let Some(Run { get, offset, len, .. }) = run
                && continues(vrs, i, n, *offset, *len)
            {
                // The run from this variable on, copied while the call's value references
                // continue it (each compared once with the one it must be) and the values are
                // finite: one pass, no call per value.
                let (first, mut k) = (vr as usize, 0);
                for ((&r, o), &x) in vrs[i..n].iter().zip(&mut out[i..n]).zip(&get(model)[*offset..*len]) {
                    if r as usize != first + k {
                        break;
                    }
                    if !x.is_finite() {
                        return Err(non_finite_output(&vars[first + k], x));
                    }
                    *o = x;
                    k += 1;
                }
                i += k;
            } else {
                let x = get(model, *index);
                if !x.is_finite() {
                    return Err(non_finite_output(v, x));
                }
                out[i] = x;
                i += 1;
            }
        }
        Ok(())
    }

    /// Values that continue a settable [`Run`] are checked finite and copied into its slice in
    /// one go; a non-finite one is refused by name, the run's values before it set.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64], scope: SetScope) -> Result<(), ModelError> {
        let vars = self.vars;
        self.set_each(vrs, values, BaseType::Real, scope, |m, v, vrs, values| match v.kind {
            Kind::Real { run: Some(Run { set: Some(set), offset, len, .. }), .. }
                if continues(vrs, 0, vrs.len(), offset, len) =>
            {
                // As in get_reals: one pass over the run from this variable on while the call
                // continues it, each value checked finite before it is stored.
                let (first, mut k) = (vrs[0] as usize, 0);
                for ((&r, &x), o) in vrs.iter().zip(values).zip(&mut set(m)[offset..len]) {
                    if r as usize != first + k {
                        break;
                    }
                    if !x.is_finite() {
                        return (k, Err(refused(&vars[first + k], x)));
                    }
                    *o = x;
                    k += 1;
                }
                (k, Ok(()))
            }
            Kind::Real { set: Some(set), index, .. } if values[0].is_finite() => {
                set(m, index, values[0]);
                (1, Ok(()))
            }
            Kind::Real { set: Some(_), .. } => (0, Err(refused(v, values[0]))),
            _ => (0, Err(not_settable(v, scope))),
        })
    }

    fn get_ints(&mut self, vrs: &[u32], out: &mut [i64], ty: BaseType) -> Result<(), ModelError> {
        self.refresh();
        let (vars, model) = (self.vars, &self.model);
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = match vars.get(vr as usize).map(|v| (v.base_type(), &v.kind)) {
                Some((t, Kind::Integer { get, .. } | Kind::Boolean { get, .. })) if t == ty => get(model),
                _ => return Err(bad_reference(vars, vr, ty)),
            };
        }
        Ok(())
    }

    fn set_ints(
        &mut self,
        vrs: &[u32],
        values: &[i64],
        ty: BaseType,
        scope: SetScope,
    ) -> Result<(), ModelError> {
        self.set_each(vrs, values, ty, scope, |m, v, _, values| match v.kind {
            Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => {
                set(m, values[0]);
                (1, Ok(()))
            }
            _ => (0, Err(not_settable(v, scope))),
        })
    }

    fn initialize(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &dyn Logger,
    ) -> Result<(), ModelError> {
        if !self.prepared {
            self.model.initialize(start_time, stop_time, log)?;
            self.prepared = true;
            self.stale = Stale::All;
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError> {
        // Models act on the outputs of this point (e.g. the commanded impulse): make them current.
        self.refresh();
        self.stale = Stale::All;
        self.model.do_step(t, h, log)
    }

    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        self.refresh();
        self.stale = Stale::All;
        self.model.update_discrete_states(log)
    }

    fn next_event_time(&mut self) -> Option<f64> {
        self.refresh();
        self.model.next_event_time()
    }

    fn me_sizes(&self) -> (usize, usize) {
        (M::CONTINUOUS_STATES, M::EVENT_INDICATORS)
    }

    fn continuous_states(&mut self, x: &mut [f64]) -> Result<(), ModelError> {
        self.model.continuous_states(x)?;
        finite_vector("continuous state", x)
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.stale = Stale::All;
        self.model.set_continuous_states(x)
    }

    fn set_time(&mut self, t: f64) -> Result<(), ModelError> {
        self.stale = Stale::All;
        self.model.set_time(t)
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        self.model.derivatives(dx)?;
        finite_vector("state derivative", dx)
    }

    /// From the table: the nominal declared on each state (1 where none is).
    fn nominals(&self, x: &mut [f64]) {
        let states = self.vars.iter().filter_map(|v| v.derivative_of);
        for (o, s) in x.iter_mut().zip(states) {
            *o = self.vars[s].nominal.unwrap_or(1.0);
        }
    }

    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), ModelError> {
        self.model.event_indicators(z)?;
        finite_vector("event indicator", z)
    }

    fn reset(&mut self) {
        *self = Self::new(self.guid.clone());
    }

    fn fresh(&self) -> Box<dyn Slave> {
        Box::new(Self::new(self.guid.clone()))
    }

    fn save(&self, w: &mut ByteWriter) {
        w.bool(self.prepared);
        for v in self.vars.iter().filter(|v| v.causality.is_settable()) {
            match v.kind {
                Kind::Real { get, index, .. } => w.f64(get(&self.model, index)),
                Kind::Integer { get, .. } | Kind::Boolean { get, .. } => w.i64(get(&self.model)),
            }
        }
        let mut inner = ByteWriter::default();
        self.model.save_internal(&mut inner);
        w.u32(inner.buf.len() as u32);
        w.buf.extend_from_slice(&inner.buf);
    }

    fn load(&mut self, r: &mut ByteReader) -> Result<(), ModelError> {
        let mut fresh = Self::new(self.guid.clone());
        fresh.prepared = r.bool()?;
        for v in self.vars.iter().filter(|v| v.causality.is_settable()) {
            match v.kind {
                Kind::Real { set: Some(set), index, .. } => {
                    let x = r.f64()?;
                    if !x.is_finite() {
                        return Err(format!("FMU state: {} = {x} is not a finite number", v.name).into());
                    }
                    set(&mut fresh.model, index, x)
                }
                Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => {
                    set(&mut fresh.model, r.i64()?)
                }
                _ => return Err(format!("FMU state: {} has no setter", v.name).into()),
            }
        }
        let n = r.u32()? as usize;
        let mut inner = ByteReader::new(r.bytes(n)?);
        fresh.model.load_internal(&mut inner, &mut self.model)?;
        if !inner.at_end() || !r.at_end() {
            return Err("FMU state: trailing bytes after the model state".into());
        }
        *self = fresh;
        Ok(())
    }
}
