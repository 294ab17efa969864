//! The version-neutral instance core under the fmi2 and fmi3 skins (Reference-FMUs'
//! `cosimulation.c` and `model.c` glue): the interface (co-simulation or model exchange), the
//! state machine's phase, time and stop time, event-mode flags, the early return at a model's
//! event, the continuous states, the FMU-state bytes, and the logging sink. No FFI here.

use super::bytes::{ByteReader, ByteWriter, fnv1a};
use super::log::LogSink;
use super::slave::{SetScope, Slave};
use super::status::{ModelError, Status};

/// The phases of the FMI state machine (the union of FMI 2 and FMI 3 co-simulation states), as
/// bits so each version's functions can list the phases they are allowed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum Phase {
    /// After instantiation or reset.
    Instantiated = 1,
    /// Between Enter- and ExitInitializationMode.
    Initialization = 2,
    /// FMI 3 event mode (co-simulation with eventModeUsed).
    Event = 4,
    /// Stepping (FMI 2 stepComplete, FMI 3 Step Mode).
    Step = 8,
    /// Model Exchange: the importer integrates the continuous states.
    ContinuousTime = 128,
    /// After Terminate.
    Terminated = 16,
    /// After a call returned Error: only Get, Reset, FMU-state calls and Free are allowed.
    Error = 32,
    /// After an internal error: only Free is allowed.
    Fatal = 64,
    /// After a step was discarded (FMI 2 stepFailed, FMI 3 StepDiscarded): the model is still at
    /// the last successful time; Get, Terminate, Reset and FMU-state calls are allowed.
    StepFailed = 256,
}

impl Phase {
    /// This phase as a bit of an allowed-state mask.
    pub fn bit(self) -> u32 {
        self as u32
    }

    fn from_byte(b: u8) -> Option<Phase> {
        use Phase::*;
        [Instantiated, Initialization, Event, Step, ContinuousTime, Terminated, Error]
            .into_iter()
            .find(|p| p.byte() == b)
    }

    /// The phase byte of the FMU-state format. A discarded step left the model at its last
    /// successful point, so its state is saved as a step-mode one (restoring it allows stepping).
    fn byte(self) -> u8 {
        match self {
            Phase::StepFailed => Phase::Step as u8,
            p => p as u8,
        }
    }
}

/// Which FMI interface an instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// The FMU integrates itself (DoStep).
    CoSimulation,
    /// The importer integrates the continuous states.
    ModelExchange,
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// Time reached (the event time when the step returned early).
    pub time: f64,
    /// The step stopped before t + h, at a model event.
    pub early_return: bool,
    /// An event is due at `time`: the importer should enter event mode (event mode only).
    pub event_due: bool,
}

/// One FMU instance: the model behind its [`Slave`] and what the FMI state machine adds.
pub struct Instance {
    /// Messages to the importer.
    pub sink: LogSink,
    /// Current phase of the state machine.
    pub phase: Phase,
    /// The model.
    pub slave: Box<dyn Slave>,
    /// Co-simulation or model exchange.
    pub interface: Interface,
    /// Start time of the experiment [s].
    pub start_time: f64,
    /// Stop time, if the importer gave one [s].
    pub stop_time: Option<f64>,
    /// Current time [s].
    pub time: f64,
    /// FMI 3: the importer handles events (event mode after initialization and at events).
    pub event_mode_used: bool,
    /// FMI 3: the importer accepts a step that returns before t + h.
    pub early_return_allowed: bool,
}

/// Bytes of every FMU state begin with this.
const MAGIC: &[u8; 8] = b"LFMUSTAT";
/// Layout version of the FMU-state bytes (2: one format for the instance and the model).
const FORMAT_VERSION: u32 = 2;

impl Instance {
    /// A new instance in the Instantiated phase; Model Exchange only for a model with states.
    pub fn new(
        sink: LogSink,
        slave: Box<dyn Slave>,
        interface: Interface,
    ) -> Result<Self, (LogSink, String)> {
        if interface == Interface::ModelExchange && slave.me_sizes().0 == 0 {
            let msg =
                format!("{} has no continuous states: it supports co-simulation only", slave.identifier());
            return Err((sink, msg));
        }
        Ok(Self {
            sink,
            phase: Phase::Instantiated,
            slave,
            interface,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            event_mode_used: false,
            early_return_allowed: false,
        })
    }

    /// Refuses a call that belongs to the other interface.
    pub fn require(&self, interface: Interface, func: &str) -> Result<(), ModelError> {
        if self.interface != interface {
            return Err(format!(
                "{func} is a {interface:?} function; this instance was created for {:?}",
                self.interface
            )
            .into());
        }
        Ok(())
    }

    /// Which variables may be set now.
    pub fn scope(&self) -> SetScope {
        match self.phase {
            Phase::Instantiated | Phase::Initialization => SetScope::ParametersAndInputs,
            Phase::ContinuousTime => SetScope::ContinuousInputs,
            _ => SetScope::InputsOnly,
        }
    }

    /// Sets the experiment's start and stop time (fmi2SetupExperiment, fmi3EnterInitializationMode).
    pub fn set_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), ModelError> {
        if !start.is_finite() {
            return Err(format!("startTime = {start} is not finite").into());
        }
        if let Some(stop) = stop
            && (stop.is_nan() || stop < start)
        {
            return Err(format!("stopTime = {stop} is before startTime = {start}").into());
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    /// Before a get in initialization mode the model is prepared, so outputs are defined.
    pub fn prepare_for_get(&mut self) -> Result<(), ModelError> {
        if self.phase == Phase::Initialization {
            self.slave.initialize(self.start_time, self.stop_time, &self.sink)?;
        }
        Ok(())
    }

    /// ExitInitializationMode: validates and prepares the model; then step mode, or event mode
    /// when the importer uses it.
    pub fn exit_initialization(&mut self) -> Result<(), ModelError> {
        let t0 = self.start_time;
        self.slave.initialize(t0, self.stop_time, &self.sink)?;
        let events = self.event_mode_used || self.interface == Interface::ModelExchange;
        self.phase = if events { Phase::Event } else { Phase::Step };
        self.sink.log(Status::Ok, "logEvents", &format!("initialized at t = {t0} s"));
        Ok(())
    }

    /// One communication step from `t` by `h`. In event mode with early return allowed, the step
    /// ends at the model's next event when that comes first.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        // Comparisons against the largest double: `is_finite` takes some 15 instructions here.
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(format!("communicationStepSize = {h} must be positive and finite").into());
        }
        let tol = 1e-9 * (1.0 + t.abs());
        if !(t.abs() <= f64::MAX && (t - self.time).abs() <= tol) {
            return Err(
                format!("currentCommunicationPoint = {t} s but the FMU is at t = {} s", self.time).into()
            );
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + tol
        {
            return Err(format!("step to {} s goes past stopTime = {stop} s", t + h).into());
        }
        let mut out = StepOutcome { time: t + h, early_return: false, event_due: false };
        if self.event_mode_used
            && let Some(te) = self.slave.next_event_time()
            && te <= t + h + tol
        {
            out.event_due = true;
            if self.early_return_allowed && te > t + tol && te < t + h - tol {
                out = StepOutcome { time: te, early_return: true, event_due: true };
            }
        }
        if let Err(e) = self.slave.do_step(t, out.time - t, &self.sink) {
            if e.status() == Status::Discard {
                self.phase = Phase::StepFailed;
            }
            return Err(e);
        }
        self.time = out.time;
        Ok(out)
    }

    /// Event mode: the model's discrete update, and the time of its next event.
    pub fn update_discrete_states(
        &mut self,
    ) -> Result<(super::model::DiscreteUpdate, Option<f64>), ModelError> {
        let update = self.slave.update_discrete_states(&self.sink)?;
        Ok((update, self.slave.next_event_time()))
    }

    /// Model Exchange: sets the time (finite, not before the start time).
    pub fn set_time(&mut self, t: f64) -> Result<(), ModelError> {
        if !t.is_finite() || t < self.start_time {
            return Err(format!(
                "time = {t} s must be finite and not before startTime = {} s",
                self.start_time
            )
            .into());
        }
        self.slave.set_time(t)?;
        self.time = t;
        Ok(())
    }

    /// Model Exchange: checks the length of a state vector from the importer.
    pub fn check_states_len(&self, n: usize, what: &str) -> Result<(), ModelError> {
        let nx = self.slave.me_sizes().0;
        if n != nx {
            return Err(format!("{what}: {n} values given, the model has {nx} continuous states").into());
        }
        Ok(())
    }

    /// Model Exchange: checks the length of an event-indicator vector from the importer.
    pub fn check_indicators_len(&self, n: usize) -> Result<(), ModelError> {
        let nz = self.slave.me_sizes().1;
        if n != nz {
            return Err(format!("{n} event indicators requested, the model has {nz}").into());
        }
        Ok(())
    }

    /// Model Exchange: sets the continuous states (all finite).
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.check_states_len(x.len(), "continuous states")?;
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!("continuous state {k} = {} refused: not a finite number", x[k]).into());
        }
        self.slave.set_continuous_states(x)
    }

    /// Back to the Instantiated phase with every variable at its start value.
    pub fn reset(&mut self) {
        self.slave.reset();
        self.phase = Phase::Instantiated;
        self.start_time = 0.0;
        self.time = 0.0;
        self.stop_time = None;
    }

    /// The FMU state as bytes: one versioned, checksummed layout for the model and the FMI phase.
    pub fn snapshot(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        w.buf.extend_from_slice(MAGIC);
        w.u32(FORMAT_VERSION);
        w.str(self.slave.identifier());
        w.str(self.slave.guid());
        w.buf.push(self.phase.byte());
        w.f64(self.time);
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::NAN));
        let mut body = ByteWriter::default();
        self.slave.save(&mut body);
        w.u32(body.buf.len() as u32);
        w.buf.extend_from_slice(&body.buf);
        let sum = fnv1a(&w.buf);
        w.buf.extend_from_slice(&sum.to_le_bytes());
        w.buf
    }

    /// Checks the envelope of state bytes (checksum, version, model, phase, times) and returns
    /// what restoring them sets, with the model's body.
    fn parse<'a>(&self, bytes: &'a [u8]) -> Result<(Phase, [f64; 3], &'a [u8]), ModelError> {
        if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
            return Err("FMU state: not a serialized state of this project".into());
        }
        let (content, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(content).to_le_bytes() != sum {
            return Err("FMU state: checksum mismatch (corrupted bytes)".into());
        }
        let mut r = ByteReader::new(&content[MAGIC.len()..]);
        let version = r.u32()?;
        if version != FORMAT_VERSION {
            return Err(
                format!("FMU state: format version {version}, this FMU reads {FORMAT_VERSION}").into()
            );
        }
        let (id, guid) = (r.str()?, r.str()?);
        if id != self.slave.identifier() || guid != self.slave.guid() {
            return Err(
                format!("FMU state belongs to {id} {guid}, not to this {}", self.slave.identifier()).into()
            );
        }
        let byte = r.bytes(1)?[0];
        let phase = Phase::from_byte(byte).ok_or_else(|| format!("FMU state: invalid phase byte {byte}"))?;
        let me = self.interface == Interface::ModelExchange;
        let fits = match phase {
            Phase::Event => me || self.event_mode_used,
            Phase::Step => !me,
            Phase::ContinuousTime => me,
            _ => true,
        };
        if !fits {
            let why =
                format!("FMU state was saved in phase {phase:?}, which this {:?} instance", self.interface);
            return Err(format!("{why} (eventModeUsed = {}) cannot be in", self.event_mode_used).into());
        }
        let (time, start, stop) = (r.f64()?, r.f64()?, r.f64()?);
        if !(time.is_finite() && start.is_finite() && start <= time && (stop.is_nan() || time <= stop)) {
            return Err(
                format!("FMU state: inconsistent times (start {start}, time {time}, stop {stop})").into()
            );
        }
        let n = r.u32()? as usize;
        let body = r.bytes(n)?;
        if !r.at_end() {
            return Err("FMU state: trailing bytes after the model state".into());
        }
        Ok((phase, [time, start, stop], body))
    }

    fn load_body(slave: &mut dyn Slave, body: &[u8]) -> Result<(), ModelError> {
        slave.load(&mut ByteReader::new(body))
    }

    /// Validates state bytes completely, by a trial load into a fresh model, without changing
    /// the instance (DeserializeFMUState).
    pub fn check_snapshot(&self, bytes: &[u8]) -> Result<(), ModelError> {
        let (_, _, body) = self.parse(bytes)?;
        Self::load_body(self.slave.fresh().as_mut(), body)
    }

    /// Restores state bytes; on error the instance is unchanged.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let (phase, [time, start, stop], body) = self.parse(bytes)?;
        Self::load_body(self.slave.as_mut(), body)?;
        self.phase = phase;
        self.time = time;
        self.start_time = start;
        self.stop_time = (!stop.is_nan()).then_some(stop);
        Ok(())
    }
}
