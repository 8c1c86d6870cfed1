//! The FMI 3.0 co-simulation skin's side of the runtime: which runtime states each function
//! is allowed in (the FMI 3.0 state machine), the status mapping, the logMessage callback as
//! the runtime's log sink, and the array handling the getters and setters share.

use super::types::Fmi3ValueReference;
use super::types::{Fmi3Instance, Fmi3InstanceEnvironment, Fmi3LogMessageCallback, Fmi3Status, Fmi3String};
use crate::runtime::c_args::{c_str, slice, slice_mut};
use crate::runtime::c_glue;
use crate::runtime::{
    Category, Error, Fmi3Variable, Instance, LogSink, Logger, Model, Outcome, State, StateSet, Status,
};
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

// The FMI 3.0 co-simulation states over the runtime's: Step Mode is the runtime's StepComplete,
// and StepFailed after a discarded step (FMI 3.0 has no state of its own for it: the FMU stays
// in Step Mode); Terminated is Terminated. Without event mode, structural parameters, clocks or
// intermediate update, Event, Configuration, Reconfiguration, Clock Activation and
// Intermediate Update Mode are never entered.
use State::{InitializationMode, Instantiated, StepComplete, StepFailed, Terminated};
pub const ANY: StateSet = StateSet::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated]);
pub const READABLE: StateSet = StateSet::of(&[InitializationMode, StepComplete, StepFailed, Terminated]);
pub const SETTABLE: StateSet = StateSet::of(&[Instantiated, InitializationMode, StepComplete, StepFailed]);
pub const INSTANTIATED: StateSet = StateSet::of(&[Instantiated]);
pub const INITIALIZATION: StateSet = StateSet::of(&[InitializationMode]);
pub const STEP: StateSet = StateSet::of(&[StepComplete, StepFailed]);
pub const STEP_OR_TERMINATED: StateSet = StateSet::of(&[StepComplete, StepFailed, Terminated]);

/// The states as the FMI 3.0 state machine names them.
pub fn state_name(state: State) -> &'static str {
    match state {
        Instantiated => "Instantiated",
        InitializationMode => "Initialization Mode",
        StepComplete | StepFailed => "Step Mode",
        Terminated => "Terminated",
        // Not FMI 3.0 states (an fmi3Fatal ends the state machine), and never named in a
        // refusal: the runtime never enters Error (a refused call leaves the state as it was)
        // and refuses every call after a fatal error as such.
        State::Error => "Error",
        State::Fatal => "Fatal",
    }
}

pub fn fmi3_status(status: Status) -> Fmi3Status {
    match status {
        Status::Ok => Fmi3Status::Ok,
        Status::Warning => Fmi3Status::Warning,
        Status::Discard => Fmi3Status::Discard,
        Status::Error => Fmi3Status::Error,
        Status::Fatal => Fmi3Status::Fatal,
    }
}

/// The master's logMessage callback (FMI 3.0: no instance name, no printf arguments; the
/// runtime puts `[instanceName] ` before every message).
pub struct CallbackSink {
    pub callback: unsafe extern "C" fn(Fmi3InstanceEnvironment, Fmi3Status, Fmi3String, Fmi3String),
    pub environment: Fmi3InstanceEnvironment,
}

impl LogSink for CallbackSink {
    fn log(&self, status: Status, category: &str, message: &str) {
        let text = |s: &str| CString::new(s.replace('\0', "\\0")).expect("NULs were replaced");
        let (category, message) = (text(category), text(message));
        // SAFETY: the master gave this callback for this environment at instantiation and
        // keeps it valid while the instance lives; both strings live until the call returns.
        unsafe { (self.callback)(self.environment, fmi3_status(status), category.as_ptr(), message.as_ptr()) };
    }
}

pub const NOT_MODEL_EXCHANGE: &str = "this FMU implements FMI 3.0 co-simulation only, not Model Exchange";
pub const NOT_SCHEDULED_EXECUTION: &str = "this FMU implements FMI 3.0 co-simulation only, not Scheduled Execution";
// The refusals of capabilities the model description declares false come from its
// declaration (variables.toml's [fmi3] table), so the message and the XML agree.
pub const NO_EVENT_MODE: &str = super::HAS_EVENT_MODE_REFUSAL;
pub const NO_CLOCKS: &str = "this FMU has no clocks";
pub const NO_STRUCTURAL_PARAMETERS: &str = "this FMU has no structural parameters (no configuration mode)";
pub const NO_PER_ELEMENT_DEPENDENCIES: &str = super::PROVIDES_PER_ELEMENT_DEPENDENCIES_REFUSAL;
pub const NO_INTERMEDIATE_UPDATE: &str = super::PROVIDES_INTERMEDIATE_UPDATE_REFUSAL;
pub const NO_ADJOINT_DERIVATIVES: &str = super::PROVIDES_ADJOINT_DERIVATIVES_REFUSAL;

pub fn refused(message: impl Into<String>) -> Error {
    Error::Refused(message.into())
}

/// Runs one call on an instance (see `c_glue::run`), with the FMI 3.0 status.
///
/// # Safety
/// As `c_glue::run`.
pub unsafe fn run<M: Model, R: Into<Outcome>>(
    c: Fmi3Instance,
    name: &str,
    allowed: StateSet,
    details: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<M>) -> Result<R, Error>,
) -> Fmi3Status {
    // SAFETY: per this function's contract.
    fmi3_status(unsafe { c_glue::run(c, name, allowed, details, body) })
}

/// A function of an interface type or capability this FMU does not provide: fmi3Error, and
/// the reason logged, in every state.
///
/// # Safety
/// As `c_glue::instance`.
pub unsafe fn unsupported<M: Model>(c: Fmi3Instance, name: &str, reason: &str) -> Fmi3Status {
    // SAFETY: per this function's contract.
    if let Some(inst) = unsafe { c_glue::instance::<M>(c) } {
        let message = format!("{name} refused: {reason}");
        let _ = catch_unwind(AssertUnwindSafe(|| inst.logger().log(Status::Error, Category::Error, &message)));
    }
    Fmi3Status::Error
}

/// An instantiate function of an interface type this FMU does not provide: NULL, and the
/// reason logged.
///
/// # Safety
/// `instance_name` is NULL or a NUL-terminated string; `log_message` the master's callback.
pub unsafe fn refuse_instantiation(
    instance_name: Fmi3String,
    environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    function: &str,
    reason: &str,
) -> Fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per this function's contract.
        let name = unsafe { c_str(instance_name) }.unwrap_or("(unnamed)");
        if let Some(callback) = log_message {
            Logger::new(Box::new(CallbackSink { callback, environment }), name, false).log(
                Status::Error,
                Category::Error,
                &format!("{function} refused: {reason}"),
            );
        }
    }));
    std::ptr::null_mut()
}

/// One output argument.
///
/// # Safety
/// As `slice_mut`.
pub unsafe fn out<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, Error> {
    // SAFETY: per this function's contract.
    Ok(&mut unsafe { slice_mut(ptr, 1, what) }?[0])
}

/// All variables here are scalars: nValues must equal nValueReferences.
pub fn scalars(nvr: usize, n_values: usize) -> Result<(), Error> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(refused(format!(
            "nValues = {n_values} but nValueReferences = {nvr}: every variable of this FMU is a scalar"
        )))
    }
}

pub fn unknown_vr(kind: &str, vr: u32) -> Error {
    refused(format!("no {kind} variable has value reference {vr}"))
}

/// The value references of a call, for its log line.
///
/// # Safety
/// As `slice`.
pub unsafe fn vr_list(vr: *const Fmi3ValueReference, n: usize) -> String {
    // SAFETY: the caller passes the arguments the call itself checks.
    match unsafe { slice(vr, n, "valueReferences") } {
        Ok(v) => format!("nValueReferences={n}, valueReferences={v:?}"),
        Err(_) => format!("nValueReferences={n}, valueReferences=NULL"),
    }
}

/// A getter of scalars: checks the arrays, then `each` writes the value of one value
/// reference; a warning does not stop the others (the last one is the call's).
///
/// # Safety
/// As `c_glue::run`, `slice` and `slice_mut`.
pub unsafe fn get<M: Model, T, R: Into<Outcome>>(
    c: Fmi3Instance,
    name: &'static str,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*mut T, usize),
    mut each: impl FnMut(&mut Instance<M>, u32, &mut T) -> Result<R, Error>,
) -> Fmi3Status {
    // SAFETY: per this function's contract.
    unsafe {
        run(
            c,
            name,
            READABLE,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let (vrs, out) = (slice(vr, nvr, "valueReferences")?, slice_mut(values, nvr, "values")?);
                vrs.iter()
                    .zip(out.iter_mut())
                    .try_fold(Outcome::Ok, |outcome, (&r, slot)| Ok(outcome.and(each(inst, r, slot)?.into())))
            },
        )
    }
}

/// A setter of scalars: checks the arrays, then `each` sets one value.
///
/// # Safety
/// As `c_glue::run` and `slice`.
pub unsafe fn set<M: Model, T: Copy>(
    c: Fmi3Instance,
    name: &'static str,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*const T, usize),
    mut each: impl FnMut(&mut Instance<M>, u32, T) -> Result<(), Error>,
) -> Fmi3Status {
    // SAFETY: per this function's contract.
    unsafe {
        run(
            c,
            name,
            SETTABLE,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let (vrs, values) = (slice(vr, nvr, "valueReferences")?, slice(values, nvr, "values")?);
                vrs.iter().zip(values).try_for_each(|(&r, &v)| each(inst, r, v))
            },
        )
    }
}

/// The model's value references of Float64 variables (knowns, unknowns, outputs).
pub fn float64_vrs<M: Model>(vrs: &[Fmi3ValueReference]) -> Result<Vec<u32>, Error> {
    vrs.iter()
        .map(|&r| match M::fmi3_variable(r) {
            Some(Fmi3Variable::Float64(var)) => Ok(var.vr),
            _ => Err(unknown_vr("Float64", r)),
        })
        .collect()
}
