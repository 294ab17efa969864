//! A model behind a version-neutral, object-safe interface: typed get/set by value reference,
//! lazy output refresh, and the checked byte format of its state.

use super::bytes::{ByteReader, ByteWriter, fnv1a};
use super::model::{BaseType, Causality, Kind, Model, Variable};
use super::model_description;

/// Which variables may be set now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetScope {
    /// Before the end of initialization: parameters and inputs.
    ParametersAndInputs,
    /// While stepping: inputs only.
    InputsOnly,
}

/// What the FMI layers call on a model instance.
pub trait Slave: Send {
    /// modelIdentifier.
    fn identifier(&self) -> &'static str;
    /// Reads a Real.
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    /// Writes a Real (NaN and infinities refused).
    fn set_real(&mut self, vr: u32, value: f64, scope: SetScope) -> Result<(), String>;
    /// Reads several Reals (one dynamic dispatch for the whole call).
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    /// Writes several Reals.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64], scope: SetScope) -> Result<(), String>;
    /// Reads an Integer or Boolean (as 0/1).
    fn get_int(&mut self, vr: u32, ty: BaseType) -> Result<i64, String>;
    /// Writes an Integer or Boolean.
    fn set_int(&mut self, vr: u32, value: i64, ty: BaseType, scope: SetScope) -> Result<(), String>;
    /// Validates parameters and prepares the run (skipped when nothing changed since last time).
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;
    /// Advances one communication step.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;
    /// Back to the state right after instantiation.
    fn reset(&mut self);
    /// Serializes parameters, inputs and internal state.
    fn save(&self) -> Vec<u8>;
    /// Restores a serialized state; on error the instance is unchanged.
    fn load(&mut self, bytes: &[u8]) -> Result<(), String>;
    /// Next time the model wants a communication point at.
    fn next_event_time(&self) -> Option<f64>;
}

/// The [`Slave`] over a concrete [`Model`].
pub struct ModelSlave<M: Model> {
    model: M,
    vars: &'static [Variable<M>],
    /// The modelDescription's GUID (stamped into every state; computed once per instance).
    guid: std::sync::Arc<str>,
    outputs_stale: bool,
    prepared: bool,
}

impl<M: Model> ModelSlave<M> {
    /// A fresh instance at the default values.
    pub fn new() -> Self {
        Self::with_guid(model_description::guid::<M>().into())
    }

    fn with_guid(guid: std::sync::Arc<str>) -> Self {
        Self { model: M::new(), vars: M::variables(), guid, outputs_stale: true, prepared: false }
    }

    fn var(&self, vr: u32, ty: BaseType) -> Result<&'static Variable<M>, String> {
        let v = self.vars.get(vr as usize).ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.base_type() != ty {
            return Err(format!("value reference {vr} ({}) is a {:?}, not a {ty:?}", v.name, v.base_type()));
        }
        Ok(v)
    }

    fn check_settable(v: &Variable<M>, scope: SetScope) -> Result<(), String> {
        match (v.causality, scope) {
            (Causality::Output, _) => Err(format!("{} is an output and cannot be set", v.name)),
            (Causality::Parameter, SetScope::InputsOnly) => {
                Err(format!("{} is a fixed parameter and cannot be set after initialization", v.name))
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

    const MAGIC: &'static [u8; 8] = b"LFMUSTAT";
    const FORMAT_VERSION: u32 = 1;
}

impl<M: Model> Default for ModelSlave<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Model> Slave for ModelSlave<M> {
    fn identifier(&self) -> &'static str {
        M::IDENTIFIER
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let v = self.var(vr, BaseType::Real)?;
        self.refresh();
        match v.kind {
            Kind::Real { get, index, .. } => Ok(get(&self.model, index)),
            _ => unreachable!("type checked"),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64, scope: SetScope) -> Result<(), String> {
        let v = self.var(vr, BaseType::Real)?;
        Self::check_settable(v, scope)?;
        if !value.is_finite() {
            return Err(format!("{} = {value} refused: not a finite number", v.name));
        }
        match v.kind {
            Kind::Real { set: Some(set), index, .. } => set(&mut self.model, index, value),
            _ => return Err(format!("{} cannot be set", v.name)),
        }
        self.mark_set(v);
        Ok(())
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.refresh();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.var(*vr, BaseType::Real)?.kind {
                Kind::Real { get, index, .. } => *o = get(&self.model, index),
                _ => unreachable!("type checked"),
            }
        }
        Ok(())
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64], scope: SetScope) -> Result<(), String> {
        for (vr, v) in vrs.iter().zip(values) {
            self.set_real(*vr, *v, scope)?;
        }
        Ok(())
    }

    fn get_int(&mut self, vr: u32, ty: BaseType) -> Result<i64, String> {
        let v = self.var(vr, ty)?;
        self.refresh();
        match v.kind {
            Kind::Integer { get, .. } | Kind::Boolean { get, .. } => Ok(get(&self.model)),
            _ => unreachable!("type checked"),
        }
    }

    fn set_int(&mut self, vr: u32, value: i64, ty: BaseType, scope: SetScope) -> Result<(), String> {
        let v = self.var(vr, ty)?;
        Self::check_settable(v, scope)?;
        match v.kind {
            Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => {
                set(&mut self.model, value)
            }
            _ => return Err(format!("{} cannot be set", v.name)),
        }
        self.mark_set(v);
        Ok(())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        if !self.prepared {
            self.model.initialize(start_time)?;
            self.prepared = true;
            self.outputs_stale = true;
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        // Models act on the outputs of this point (e.g. the commanded impulse): make them current.
        self.refresh();
        self.outputs_stale = true;
        self.model.do_step(t, h)
    }

    fn reset(&mut self) {
        *self = Self::with_guid(self.guid.clone());
    }

    fn save(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        w.buf.extend_from_slice(Self::MAGIC);
        w.u32(Self::FORMAT_VERSION);
        w.str(M::IDENTIFIER);
        w.str(&self.guid);
        w.bool(self.prepared);
        for v in M::variables().iter().filter(|v| v.causality != Causality::Output) {
            match v.kind {
                Kind::Real { get, index, .. } => w.f64(get(&self.model, index)),
                Kind::Integer { get, .. } | Kind::Boolean { get, .. } => w.i64(get(&self.model)),
            }
        }
        let mut inner = ByteWriter::default();
        self.model.save_internal(&mut inner);
        w.u32(inner.buf.len() as u32);
        w.buf.extend_from_slice(&inner.buf);
        let sum = fnv1a(&w.buf);
        w.buf.extend_from_slice(&sum.to_le_bytes());
        w.buf
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        if bytes.len() < Self::MAGIC.len() + 8 || &bytes[..8] != Self::MAGIC {
            return Err("FMU state: not a serialized state of this project".into());
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err("FMU state: checksum mismatch (corrupted bytes)".into());
        }
        let mut r = ByteReader::new(&body[8..]);
        let version = r.u32()?;
        if version != Self::FORMAT_VERSION {
            return Err(format!(
                "FMU state: format version {version}, this FMU reads {}",
                Self::FORMAT_VERSION
            ));
        }
        let id = r.str()?;
        let guid = r.str()?;
        if id != M::IDENTIFIER || *guid != *self.guid {
            return Err(format!("FMU state belongs to {id} {guid}, not to this {}", M::IDENTIFIER));
        }
        let mut fresh = Self::with_guid(self.guid.clone());
        fresh.prepared = r.bool()?;
        for v in M::variables().iter().filter(|v| v.causality != Causality::Output) {
            match v.kind {
                Kind::Real { set: Some(set), index, .. } => set(&mut fresh.model, index, r.f64()?),
                Kind::Integer { set: Some(set), .. } | Kind::Boolean { set: Some(set), .. } => {
                    set(&mut fresh.model, r.i64()?)
                }
                _ => return Err(format!("FMU state: {} has no setter", v.name)),
            }
        }
        let n = r.u32()? as usize;
        let mut inner = ByteReader::new(r.bytes(n)?);
        if !r.at_end() {
            return Err("FMU state: trailing bytes after the model state".into());
        }
        fresh.model.load_internal(&mut inner, &mut self.model)?;
        if !inner.at_end() {
            return Err("FMU state: trailing bytes after the model state".into());
        }
        *self = fresh;
        Ok(())
    }

    fn next_event_time(&self) -> Option<f64> {
        self.model.next_event_time()
    }
}
