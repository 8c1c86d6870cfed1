//! The FMI 2.0 co-simulation skin's side of the runtime: which runtime states each function
//! is allowed in (the standard's table, 4.2.4, less stepInProgress), the status mapping, and
//! the master's logger callback as the runtime's log sink.

use super::types::*;
use crate::runtime::c_args::slice;
use crate::runtime::{Error, LogSink, State, StateSet, Status};
use std::ffi::CString;
use std::os::raw::c_int;

use State::{Error as ErrorState, InitializationMode, Instantiated, StepComplete, StepFailed, Terminated};
pub const CONFIGURED: StateSet =
    StateSet::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, ErrorState]);
pub const READABLE: StateSet = StateSet::of(&[InitializationMode, StepComplete, StepFailed, Terminated, ErrorState]);
pub const SETTABLE: StateSet = StateSet::of(&[Instantiated, InitializationMode, StepComplete]);
pub const AFTER_INITIALIZATION: StateSet = StateSet::of(&[StepComplete, StepFailed, Terminated, ErrorState]);
pub const STATUS_QUERIES: StateSet = StateSet::of(&[StepComplete, StepFailed, Terminated]);
pub const INSTANTIATED: StateSet = StateSet::of(&[Instantiated]);
pub const INITIALIZATION: StateSet = StateSet::of(&[InitializationMode]);
pub const STEP_COMPLETE: StateSet = StateSet::of(&[StepComplete]);
pub const STEPPING: StateSet = StateSet::of(&[StepComplete, StepFailed]);

/// The states as the FMI 2.0 co-simulation state machine (4.2.4) names them.
pub fn state_name(state: State) -> &'static str {
    match state {
        Instantiated => "instantiated",
        InitializationMode => "initializationMode",
        StepComplete => "stepComplete",
        StepFailed => "stepFailed",
        Terminated => "terminated",
        ErrorState => "error",
        State::Fatal => "fatal",
    }
}

pub fn fmi2_status(status: Status) -> Fmi2Status {
    match status {
        Status::Ok => Fmi2Status::Ok,
        Status::Warning => Fmi2Status::Warning,
        Status::Discard => Fmi2Status::Discard,
        Status::Error => Fmi2Status::Error,
        Status::Fatal => Fmi2Status::Fatal,
    }
}

/// The master's logger callback, for the runtime.
pub struct CallbackLogger {
    pub callback: unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2String, Fmi2Status, Fmi2String, Fmi2String, ...),
    pub environment: Fmi2ComponentEnvironment,
    pub instance_name: CString,
}

/// '%' would be read as a printf conversion by C loggers.
fn printf_safe(message: &str) -> CString {
    CString::new(message.replace('%', "%%").replace('\0', "\\0")).expect("NULs were replaced")
}

impl LogSink for CallbackLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = printf_safe(category);
        let message = printf_safe(message);
        // SAFETY: the master gave this callback for this environment at instantiation and
        // keeps it valid while the instance lives; every pointer passed lives until the call
        // returns, and the message has no printf conversions left.
        unsafe {
            (self.callback)(
                self.environment,
                self.instance_name.as_ptr(),
                fmi2_status(status),
                category.as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

/// The value references of a call, for its log line.
///
/// # Safety
/// As `slice`.
pub unsafe fn vr_list(vr: *const Fmi2ValueReference, n: usize) -> String {
    // SAFETY: the caller passes the arguments the call itself checks.
    match unsafe { slice(vr, n, "vr") } {
        Ok(v) => format!("nvr={n}, vr={v:?}"),
        Err(_) => format!("nvr={n}, vr=NULL"),
    }
}

pub fn booleans(values: &[Fmi2Boolean]) -> Vec<bool> {
    values.iter().map(|&b| b != FMI2_FALSE).collect()
}

/// fmi2Discard for a status kind this synchronous FMU has no information on.
pub fn no_such_status(kind: c_int) -> Result<(), Error> {
    Err(Error::Unavailable(format!("status kind {kind} is not available: the FMU is synchronous")))
}
