//! The model-independent runtime: the FMI 2.0 co-simulation state machine, the time grid,
//! logging, and the instance that holds the model.

use super::logging::{Category, Logger};
use super::model::Model;
use super::snapshot::{self, Writer};
use super::types::Fmi2Status;

/// States of the FMI 2.0 co-simulation state machine. The FMU is synchronous, so
/// stepInProgress never occurs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 8] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// Every function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

const fn states(list: &[State]) -> u16 {
    let mut bits = 0;
    let mut i = 0;
    while i < list.len() {
        bits |= 1 << list[i] as u16;
        i += 1;
    }
    bits
}

use State::*;
const CONFIGURED: u16 =
    states(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
const READABLE: u16 = states(&[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
const SETTABLE: u16 = states(&[Instantiated, InitializationMode, StepComplete]);

impl Call {
    /// The standard's table of permitted calls (FMI 2.0, 4.2.4), less stepInProgress.
    pub fn allowed_states(self) -> u16 {
        match self {
            Call::SetDebugLogging | Call::FreeInstance | Call::Reset => CONFIGURED,
            Call::SetupExperiment | Call::EnterInitializationMode => states(&[Instantiated]),
            Call::ExitInitializationMode => states(&[InitializationMode]),
            Call::Terminate => states(&[StepComplete, StepFailed]),
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => READABLE,
            Call::SetReal | Call::SetInteger | Call::SetBoolean | Call::SetString => SETTABLE,
            Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializedFmuStateSize
            | Call::SerializeFmuState
            | Call::DeSerializeFmuState => CONFIGURED,
            Call::GetDirectionalDerivative => READABLE,
            Call::SetRealInputDerivatives => SETTABLE,
            Call::GetRealOutputDerivatives => states(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
            Call::DoStep => states(&[StepComplete]),
            // Synchronous: there is never a step in progress to cancel.
            Call::CancelStep => 0,
            Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => states(&[StepComplete, StepFailed, Terminated]),
        }
    }

    pub fn allowed_in(self, state: State) -> bool {
        self.allowed_states() & state.bit() != 0
    }

    pub fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "fmi2SetDebugLogging",
            Call::FreeInstance => "fmi2FreeInstance",
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::Reset => "fmi2Reset",
            Call::GetReal => "fmi2GetReal",
            Call::GetInteger => "fmi2GetInteger",
            Call::GetBoolean => "fmi2GetBoolean",
            Call::GetString => "fmi2GetString",
            Call::SetReal => "fmi2SetReal",
            Call::SetInteger => "fmi2SetInteger",
            Call::SetBoolean => "fmi2SetBoolean",
            Call::SetString => "fmi2SetString",
            Call::GetFmuState => "fmi2GetFMUstate",
            Call::SetFmuState => "fmi2SetFMUstate",
            Call::FreeFmuState => "fmi2FreeFMUstate",
            Call::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Call::SerializeFmuState => "fmi2SerializeFMUstate",
            Call::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Call::DoStep => "fmi2DoStep",
            Call::CancelStep => "fmi2CancelStep",
            Call::GetStatus => "fmi2GetStatus",
            Call::GetRealStatus => "fmi2GetRealStatus",
            Call::GetIntegerStatus => "fmi2GetIntegerStatus",
            Call::GetBooleanStatus => "fmi2GetBooleanStatus",
            Call::GetStringStatus => "fmi2GetStringStatus",
        }
    }
}

/// A refused call: the status to return and the message to log.
pub struct Refusal {
    pub status: Fmi2Status,
    pub message: String,
}

impl Refusal {
    pub fn error(message: impl Into<String>) -> Refusal {
        Refusal { status: Fmi2Status::Error, message: message.into() }
    }

    pub fn discard(message: impl Into<String>) -> Refusal {
        Refusal { status: Fmi2Status::Discard, message: message.into() }
    }
}

pub type CallResult<T = ()> = Result<T, Refusal>;

/// One FMU instance.
pub struct Instance {
    pub logger: Logger,
    pub state: State,
    /// Communication time reached [s].
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Status of the last doStep (for fmi2GetStatus).
    pub last_step_status: Fmi2Status,
    pub model: Model,
    /// Strings handed out by the last fmi2GetString (valid until the next one).
    pub returned_strings: Vec<std::ffi::CString>,
    /// The model as instantiated, for fmi2Reset.
    initial_model: Model,
}

/// Relative tolerance on the time grid: masters accumulate round-off over long runs.
const TIME_TOLERANCE: f64 = 1e-9;

impl Instance {
    pub fn new(logger: Logger, model: Model) -> Instance {
        Instance {
            logger,
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_step_status: Fmi2Status::Ok,
            initial_model: model.clone(),
            model,
            returned_strings: Vec::new(),
        }
    }

    /// Checks the state machine; logs the call when call logging is on.
    pub fn begin(&mut self, call: Call, details: impl FnOnce() -> String) -> CallResult {
        if self.logger.logs_calls() {
            self.logger.log(Fmi2Status::Ok, Category::Calls, &format!("{}({})", call.name(), details()));
        }
        if self.state == State::Fatal && call != Call::FreeInstance {
            return Err(Refusal {
                status: Fmi2Status::Fatal,
                message: format!("{} refused: the instance had a fatal error", call.name()),
            });
        }
        if !call.allowed_in(self.state) {
            return Err(Refusal::error(format!("{} is not allowed in state {:?}", call.name(), self.state)));
        }
        Ok(())
    }

    /// Logs a refusal and turns it into the status to return.
    pub fn finish(&mut self, call: Call, result: CallResult) -> Fmi2Status {
        match result {
            Ok(()) => Fmi2Status::Ok,
            Err(r) => {
                self.logger.log(r.status, Category::for_status(r.status), &format!("{}: {}", call.name(), r.message));
                if r.status == Fmi2Status::Fatal {
                    self.state = State::Fatal;
                }
                r.status
            }
        }
    }

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> CallResult {
        if !start_time.is_finite() {
            return Err(Refusal::error(format!("startTime {start_time} is not finite")));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(Refusal::error(format!("stopTime {stop} is not a finite time >= startTime {start_time}")));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.model.enter_initialization().map_err(Refusal::error)?;
        self.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.model.exit_initialization().map_err(Refusal::error)?;
        self.state = State::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> CallResult {
        self.state = State::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> CallResult {
        self.model = self.initial_model.clone();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_step_status = Fmi2Status::Ok;
        Ok(())
    }

    fn tolerance(&self) -> f64 {
        TIME_TOLERANCE * self.time.abs().max(1.0)
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> CallResult {
        if !(step.is_finite() && step > 0.0) {
            return Err(Refusal::error(format!("communicationStepSize {step} must be > 0")));
        }
        if !current.is_finite() || (current - self.time).abs() > self.tolerance() {
            return Err(Refusal::error(format!(
                "currentCommunicationPoint {current} does not match the FMU's time {}",
                self.time
            )));
        }
        let end = current + step;
        if let Some(stop) = self.stop_time {
            if end > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return Err(Refusal::error(format!(
                    "step to {end} passes the stop time {stop} set in fmi2SetupExperiment"
                )));
            }
        }
        match self.model.step(step) {
            Ok(()) => {
                self.time = end;
                self.last_step_status = Fmi2Status::Ok;
                Ok(())
            }
            Err(message) => {
                // Impossible geometry: the master may retry from a saved state or with
                // other inputs; the instance itself stays consistent.
                self.last_step_status = Fmi2Status::Discard;
                self.state = State::StepFailed;
                Err(Refusal::discard(message))
            }
        }
    }
}

/// An FMU state (fmi2GetFMUstate): everything that evolves, by value.
#[derive(Clone, Debug)]
pub struct Snapshot {
    state: State,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_step_status: Fmi2Status,
    model: Model,
}

const STATUSES: [Fmi2Status; 5] =
    [Fmi2Status::Ok, Fmi2Status::Warning, Fmi2Status::Discard, Fmi2Status::Error, Fmi2Status::Fatal];

impl Instance {
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_step_status: self.last_step_status,
            model: self.model.clone(),
        }
    }

    pub fn restore(&mut self, s: &Snapshot) {
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.last_step_status = s.last_step_status;
        self.model = s.model.clone();
    }

    pub fn serialize(&self, s: &Snapshot) -> Vec<u8> {
        let mut w = Writer::default();
        w.u8(State::ALL.iter().position(|&x| x == s.state).expect("listed") as u8);
        w.f64(s.time);
        w.f64(s.start_time);
        w.bool(s.stop_time.is_some());
        w.f64(s.stop_time.unwrap_or(0.0));
        w.u8(STATUSES.iter().position(|&x| x == s.last_step_status).unwrap_or(0) as u8);
        s.model.encode(&mut w);
        snapshot::seal(w)
    }

    /// Reads a serialized state; refuses corrupt, truncated or foreign buffers.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, String> {
        let mut r = snapshot::open(bytes)?;
        let state = *State::ALL
            .get(r.u8()? as usize)
            .filter(|&&s| s != State::Fatal)
            .ok_or("serialized FMU state: bad state machine state")?;
        let time = r.finite("time")?;
        let start_time = r.finite("start time")?;
        let has_stop = r.bool()?;
        let stop = r.finite("stop time")?;
        let last_step_status = *STATUSES.get(r.u8()? as usize).ok_or("serialized FMU state: bad status")?;
        let model = self.model.decode(&mut r)?;
        r.finish()?;
        Ok(Snapshot { state, time, start_time, stop_time: has_stop.then_some(stop), last_step_status, model })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_matches_the_standard_on_key_cells() {
        assert!(Call::DoStep.allowed_in(State::StepComplete));
        assert!(!Call::DoStep.allowed_in(State::InitializationMode));
        assert!(!Call::GetReal.allowed_in(State::Instantiated));
        assert!(Call::SetReal.allowed_in(State::Instantiated));
        assert!(!Call::SetReal.allowed_in(State::Terminated));
        assert!(Call::FreeInstance.allowed_in(State::Error));
        assert!(!Call::CancelStep.allowed_in(State::StepComplete));
        for s in State::ALL {
            assert!(!Call::SetupExperiment.allowed_in(s) || s == State::Instantiated);
            assert!(!Call::DoStep.allowed_in(s) || s == State::StepComplete);
        }
    }
}
