//! One FMU instance: the state machine, the communication time grid, logging, FMU states.

use super::logging::{Category, LogSink, Logger};
use super::snapshot::{self, Writer};
use super::{Error, Model, Outcome, Phase, Status};
use std::ffi::CString;

/// States of a co-simulation instance. The FMU is synchronous: no step is ever in progress.
/// Messages name them as the skin's standard does ([`StateNames`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    /// Stepping, the last step completed.
    StepComplete,
    /// Stepping, the last step was discarded.
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
}

/// What the skin's standard calls each state, for the messages its master receives: the
/// runtime names no standard's states itself.
pub type StateNames = fn(State) -> &'static str;

/// The states a call is allowed in (one row of a standard's table of permitted calls).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateSet(u16);

impl StateSet {
    pub const NONE: StateSet = StateSet(0);

    pub const fn of(list: &[State]) -> StateSet {
        let mut bits = 0;
        let mut i = 0;
        while i < list.len() {
            bits |= 1 << list[i] as u16;
            i += 1;
        }
        StateSet(bits)
    }

    pub fn contains(self, state: State) -> bool {
        self.0 & (1 << state as u16) != 0
    }
}

/// Relative tolerance on the time grid: masters accumulate round-off over long runs.
const TIME_TOLERANCE: f64 = 1e-9;

/// What evolves, by value: an FMU state (the skin's get-FMU-state call) is a copy of it.
/// In declaration order (`repr(C)`): what every call reads, then the model, so that a call
/// begins on the cache lines the model's own hot fields continue (`Instance`).
#[derive(Clone, Debug)]
#[repr(C)]
pub struct Snapshot<M> {
    state: State,
    last_step_status: Status,
    time: f64,
    stop_time: Option<f64>,
    start_time: f64,
    model: M,
}

/// One FMU instance over a model. In declaration order (`repr(C)`): the logger's flags and
/// the state every call checks, the time, then the model's fields, adjacent; a master
/// stepping a thousand instances finds few of them in cache (docs/benchmarks.md, "cache
/// lines per connection-step").
#[repr(C)]
pub struct Instance<M: Model> {
    logger: Logger,
    state_names: StateNames,
    now: Snapshot<M>,
    /// The model as instantiated, for reset.
    initial_model: M,
    /// Strings handed out by the last string getter (valid until the next one).
    returned_strings: Vec<CString>,
}

impl<M: Model> Instance<M> {
    pub fn new(
        sink: Box<dyn LogSink>,
        state_names: StateNames,
        instance_name: &str,
        logging_on: bool,
        model: M,
    ) -> Instance<M> {
        Instance {
            logger: Logger::new(sink, instance_name, logging_on),
            state_names,
            now: Snapshot {
                state: State::Instantiated,
                time: 0.0,
                start_time: 0.0,
                stop_time: None,
                last_step_status: Status::Ok,
                model: model.clone(),
            },
            initial_model: model,
            returned_strings: Vec::new(),
        }
    }

    pub fn state(&self) -> State {
        self.now.state
    }

    /// Communication time reached \[s\].
    pub fn time(&self) -> f64 {
        self.now.time
    }

    /// Status of the last step.
    pub fn last_step_status(&self) -> Status {
        self.now.last_step_status
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    pub fn logger_mut(&mut self) -> &mut Logger {
        &mut self.logger
    }

    fn phase(&self) -> Phase {
        match self.now.state {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            _ => Phase::Stepping,
        }
    }

    /// Runs one call: the state check, the call log, the body, then the status to return
    /// with its message logged.
    pub fn call<R: Into<Outcome>>(
        &mut self,
        name: &str,
        allowed: StateSet,
        details: impl FnOnce() -> String,
        body: impl FnOnce(&mut Self) -> Result<R, Error>,
    ) -> Status {
        if self.logger.logs_calls() {
            self.logger.log(Status::Ok, Category::Calls, &format!("{name}({})", details()));
        }
        let result = if self.now.state == State::Fatal {
            Err(Error::Fatal(format!("{name} refused: the instance had a fatal error")))
        } else if !allowed.contains(self.now.state) {
            Err(Error::Refused(format!("{name} is not allowed in state {}", (self.state_names)(self.now.state))))
        } else {
            body(self).map(Into::into)
        };
        let status = Status::of(result.as_ref());
        let message = match &result {
            Ok(Outcome::Ok) => return status,
            Ok(Outcome::Warning(m)) => m.as_str(),
            Err(e) => e.message(),
        };
        self.logger.log(status, Category::for_status(status), &format!("{name}: {message}"));
        if status == Status::Fatal {
            self.now.state = State::Fatal;
        }
        status
    }

    /// A panic caught by the skin: logged, and the instance is unusable from now on.
    pub fn fatal(&mut self, message: &str) {
        self.now.state = State::Fatal;
        self.logger.log(Status::Fatal, Category::Fatal, message);
    }

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), Error> {
        if !start_time.is_finite() {
            return Err(Error::Refused(format!("startTime {start_time} is not finite")));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(Error::Refused(format!("stopTime {stop} is not a finite time >= startTime {start_time}")));
            }
        }
        self.now.start_time = start_time;
        self.now.time = start_time;
        self.now.stop_time = stop_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        self.now.model.enter_initialization()?;
        self.now.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<Outcome, Error> {
        let outcome = self.now.model.exit_initialization()?;
        self.now.state = State::StepComplete;
        Ok(outcome)
    }

    pub fn terminate(&mut self) -> Result<(), Error> {
        self.now.state = State::Terminated;
        Ok(())
    }

    /// Back to the just-instantiated state, every value its start value.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.now = Snapshot {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_step_status: Status::Ok,
            model: self.initial_model.clone(),
        };
        Ok(())
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> Result<(), Error> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::Refused(format!("communicationStepSize {step} must be > 0")));
        }
        let tolerance = TIME_TOLERANCE * self.now.time.abs().max(1.0);
        if !current.is_finite() || (current - self.now.time).abs() > tolerance {
            return Err(Error::Refused(format!(
                "currentCommunicationPoint {current} does not match the FMU's time {}",
                self.now.time
            )));
        }
        let end = current + step;
        if let Some(stop) = self.now.stop_time {
            if end > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return Err(Error::Refused(format!("step to {end} passes the stop time {stop} of the experiment")));
            }
        }
        match self.now.model.step(step) {
            Ok(()) => {
                self.now.time = end;
                self.now.last_step_status = Status::Ok;
                Ok(())
            }
            Err(e) => {
                self.now.last_step_status = e.status();
                if e.status() == Status::Discard {
                    self.now.state = State::StepFailed;
                }
                Err(e)
            }
        }
    }

    // ------------------------------------------------------------ values

    pub fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Outcome, Error> {
        self.now.model.get_reals(vrs, values)
    }

    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        let phase = self.phase();
        self.now.model.set_reals(vrs, values, phase)
    }

    /// fmi2SetReal: `Model::set_reals_held`.
    pub fn set_reals_held(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        let phase = self.phase();
        self.now.model.set_reals_held(vrs, values, phase)
    }

    pub fn get_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        self.now.model.get_integers(vrs, values)
    }

    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        let phase = self.phase();
        self.now.model.set_integers(vrs, values, phase)
    }

    pub fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), Error> {
        self.now.model.get_booleans(vrs, values)
    }

    pub fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        let phase = self.phase();
        self.now.model.set_booleans(vrs, values, phase)
    }

    /// The strings as NUL-terminated C strings, valid until the next call of this function.
    pub fn get_strings(&mut self, vrs: &[u32]) -> Result<&[CString], Error> {
        self.returned_strings.clear();
        for &vr in vrs {
            let text = self.now.model.get_string(vr)?;
            self.returned_strings.push(CString::new(text).unwrap_or_default());
        }
        Ok(&self.returned_strings)
    }

    pub fn set_strings(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), Error> {
        let phase = self.phase();
        for (&vr, value) in vrs.iter().zip(values) {
            self.now.model.set_string(vr, value, phase)?;
        }
        Ok(())
    }

    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        values: &mut [f64],
    ) -> Result<Outcome, Error> {
        self.now.model.directional_derivative(unknowns, knowns, seed, values)
    }

    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<(), Error> {
        self.now.model.set_input_derivatives(vrs, orders, values)
    }

    pub fn get_input_derivatives(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        self.now.model.get_input_derivatives(vrs, values)
    }

    pub fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), Error> {
        self.now.model.output_derivatives(vrs, orders, values)
    }

    // ------------------------------------------------------------ FMU states

    pub fn snapshot(&self) -> Snapshot<M> {
        self.now.clone()
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.now = s.clone();
    }

    pub fn serialize(&self, s: &Snapshot<M>) -> Vec<u8> {
        let mut w = Writer::default();
        w.u8(State::ALL.iter().position(|&x| x == s.state).expect("listed") as u8);
        w.f64(s.time);
        w.f64(s.start_time);
        w.bool(s.stop_time.is_some());
        w.f64(s.stop_time.unwrap_or(0.0));
        w.u8(STATUSES.iter().position(|&x| x == s.last_step_status).expect("listed") as u8);
        s.model.encode(&mut w);
        snapshot::seal(w, M::INSTANTIATION_TOKEN, M::STATE_FORMAT_VERSION)
    }

    /// Reads a serialized state; refuses corrupt, truncated or foreign buffers.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, Error> {
        let mut r = snapshot::open(bytes, M::INSTANTIATION_TOKEN, M::STATE_FORMAT_VERSION).map_err(Error::Refused)?;
        let bad = |what: &str| Error::Refused(format!("serialized FMU state: bad {what}"));
        let state = *State::ALL
            .get(r.u8().map_err(Error::Refused)? as usize)
            .filter(|&&s| s != State::Fatal)
            .ok_or_else(|| bad("state machine state"))?;
        let time = r.finite("time").map_err(Error::Refused)?;
        let start_time = r.finite("start time").map_err(Error::Refused)?;
        let has_stop = r.bool().map_err(Error::Refused)?;
        let stop = r.finite("stop time").map_err(Error::Refused)?;
        let last_step_status = *STATUSES.get(r.u8().map_err(Error::Refused)? as usize).ok_or_else(|| bad("status"))?;
        let model = self.now.model.decode(&mut r)?;
        r.finish().map_err(Error::Refused)?;
        Ok(Snapshot {
            state,
            time,
            start_time,
            stop_time: if has_stop { Some(stop) } else { None },
            last_step_status,
            model,
        })
    }
}

const STATUSES: [Status; 5] = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal];
