//! A model behind a version-neutral, object-safe interface: typed get/set by value reference,
//! lazy output refresh, and the body of its FMU-state bytes (parameters, inputs, internal state).

use super::bytes::{ByteReader, ByteWriter};
use super::log::Logger;
use super::model::{BaseType, Causality, DiscreteUpdate, Kind, Model, Variable};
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
    outputs_stale: bool,
    prepared: bool,
}

impl<M: Model> ModelSlave<M> {
    /// A fresh instance at the default values.
    pub fn new(guid: Arc<str>) -> Self {
        Self { model: M::new(), vars: M::variables(), guid, outputs_stale: true, prepared: false }
    }

    fn var(&self, vr: u32, ty: BaseType) -> Result<&'static Variable<M>, ModelError> {
        let v = self.vars.get(vr as usize).ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.base_type() != ty {
            return Err(
                format!("value reference {vr} ({}) is a {:?}, not a {ty:?}", v.name, v.base_type()).into()
            );
        }
        Ok(v)
    }

    fn check_settable(v: &Variable<M>, scope: SetScope) -> Result<(), ModelError> {
        match (v.causality, scope) {
            (Causality::Output, _) => Err(format!("{} is an output and cannot be set", v.name).into()),
            (Causality::Local, _) => {
                Err(format!("{} is a local variable of the model and cannot be set", v.name).into())
            }
            (Causality::Input, SetScope::ContinuousInputs) if v.discrete => Err(format!(
                "{} is a discrete input: set it in event mode, not in continuous-time mode",
                v.name
            )
            .into()),
            (Causality::Parameter, SetScope::InputsOnly | SetScope::ContinuousInputs) => {
                Err(format!("{} is a fixed parameter and cannot be set after initialization", v.name).into())
            }
            _ => Ok(()),
        }
    }

    fn refresh(&mut self) {
        if self.outputs_stale {
            self.model.update_outputs();
            self.outputs_stale = false;
        }
    }

    fn mark_set(&mut self, v: &Variable<M>) {
        self.outputs_stale = true;
        if v.causality == Causality::Parameter {
            self.prepared = false;
        }
    }

    fn set_real(&mut self, vr: u32, value: f64, scope: SetScope) -> Result<(), ModelError> {
        let v = self.var(vr, BaseType::Real)?;
        Self::check_settable(v, scope)?;
        if !value.is_finite() {
            return Err(format!("{} = {value} refused: not a finite number", v.name).into());
        }
        match v.kind {
            Kind::Real { set: Some(set), index, .. } => set(&mut self.model, index, value),
            _ => return Err(format!("{} cannot be set", v.name).into()),
        }
        self.mark_set(v);
        Ok(())
    }

    fn set_int(&mut self, vr: u32, value: i64, ty: BaseType, scope: SetScope) -> Result<(), ModelError> {
        let v = self.var(vr, ty)?;
        Self::check_settable(v, scope)?;
        match v.kind {
            Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => {
                set(&mut self.model, value)
            }
            _ => return Err(format!("{} cannot be set", v.name).into()),
        }
        self.mark_set(v);
        Ok(())
    }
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
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ModelError> {
        self.refresh();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = self.var(*vr, BaseType::Real)?;
            match v.kind {
                Kind::Real { get, index, .. } => *o = get(&self.model, index),
                _ => unreachable!("type checked"),
            }
            if !o.is_finite() {
                return Err(non_finite(&v.name, *o));
            }
        }
        Ok(())
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64], scope: SetScope) -> Result<(), ModelError> {
        for (vr, v) in vrs.iter().zip(values) {
            self.set_real(*vr, *v, scope)?;
        }
        Ok(())
    }

    fn get_ints(&mut self, vrs: &[u32], out: &mut [i64], ty: BaseType) -> Result<(), ModelError> {
        self.refresh();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.var(*vr, ty)?.kind {
                Kind::Integer { get, .. } | Kind::Boolean { get, .. } => *o = get(&self.model),
                _ => unreachable!("type checked"),
            }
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
        for (vr, v) in vrs.iter().zip(values) {
            self.set_int(*vr, *v, ty, scope)?;
        }
        Ok(())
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
            self.outputs_stale = true;
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError> {
        // Models act on the outputs of this point (e.g. the commanded impulse): make them current.
        self.refresh();
        self.outputs_stale = true;
        self.model.do_step(t, h, log)
    }

    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        self.refresh();
        self.outputs_stale = true;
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
        self.outputs_stale = true;
        self.model.set_continuous_states(x)
    }

    fn set_time(&mut self, t: f64) -> Result<(), ModelError> {
        self.outputs_stale = true;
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
