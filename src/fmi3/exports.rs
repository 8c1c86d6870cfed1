//! The extern "C" functions of fmi3Functions.h: every FMI 3.0 function, for a co-simulation
//! FMU (docs/model.md §6).
//!
//! Mechanical glue only: check pointers and array sizes, turn C arrays into slices, map the
//! FMI 3.0 value references to the model's variables, catch every panic so none crosses the C
//! boundary, and hand over to the runtime. The functions of interface types and capabilities
//! this FMU does not provide (Model Exchange, Scheduled Execution, event mode, clocks,
//! configuration mode, adjoint derivatives, per-element dependencies) exist and refuse with
//! fmi3Error and a log line saying why.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::instance::*;
use super::types::*;
use super::{lookup, Variable, INSTANTIATION_TOKEN};
use crate::coupler::Coupler;
use crate::runtime::c_args::{c_str, free_state, panic_message, slice, slice_mut, snapshot_ref, store};
use crate::runtime::{Category, Error, Instance, Logger, Model, StateSet, Status};
use crate::variables::Causality;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// The model this FMU exports.
type Fmu = Instance<Coupler>;

type CallResult = Result<(), Error>;

fn refused(message: impl Into<String>) -> Error {
    Error::Refused(message.into())
}

/// The instance behind a handle (None for NULL).
unsafe fn instance<'a>(c: Fmi3Instance) -> Option<&'a mut Fmu> {
    if c.is_null() {
        None
    } else {
        // SAFETY: a non-NULL handle is one fmi3InstantiateCoSimulation returned and
        // fmi3FreeInstance has not freed; the master calls one instance from one thread at a time.
        Some(unsafe { &mut *(c as *mut Fmu) })
    }
}

/// Runs one call on an instance: the runtime's state check, call log and status, inside a
/// panic catch.
unsafe fn run(
    c: Fmi3Instance,
    name: &str,
    allowed: StateSet,
    details: impl FnOnce() -> String,
    body: impl FnOnce(&mut Fmu) -> CallResult,
) -> Fmi3Status {
    // SAFETY: see `instance`.
    let inst = match unsafe { instance(c) } {
        Some(inst) => inst,
        None => return Fmi3Status::Error,
    };
    match catch_unwind(AssertUnwindSafe(|| inst.call(name, allowed, details, body))) {
        Ok(status) => fmi3_status(status),
        Err(payload) => {
            let message = format!("{name}: internal error (panic): {}", panic_message(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.fatal(&message)));
            Fmi3Status::Fatal
        }
    }
}

/// A function of an interface type or capability this FMU does not provide: fmi3Error, and
/// the reason logged, in every state.
unsafe fn unsupported(c: Fmi3Instance, name: &str, reason: &str) -> Fmi3Status {
    // SAFETY: see `instance`.
    if let Some(inst) = unsafe { instance(c) } {
        let message = format!("{name} refused: {reason}");
        let _ = catch_unwind(AssertUnwindSafe(|| inst.logger().log(Status::Error, Category::Error, &message)));
    }
    Fmi3Status::Error
}

/// A function that refuses in every state: `$reason` says what the FMU does not provide.
macro_rules! refusing_function {
    ($reason:expr, $name:ident($($arg:ident: $t:ty),*)) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, $($arg: $t),*) -> Fmi3Status {
            let _ = ($($arg),*);
            // SAFETY: see `unsupported`.
            unsafe { unsupported(c, stringify!($name), $reason) }
        }
    };
}

const NOT_MODEL_EXCHANGE: &str = "this FMU implements FMI 3.0 co-simulation only, not Model Exchange";
const NO_EVENT_MODE: &str = super::HAS_EVENT_MODE_REFUSAL;
const NO_CLOCKS: &str = "this FMU has no clocks";
const NO_STRUCTURAL_PARAMETERS: &str = "this FMU has no structural parameters (no configuration mode)";

/// One output argument.
unsafe fn out<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, Error> {
    // SAFETY: see `slice_mut`.
    Ok(&mut unsafe { slice_mut(ptr, 1, what) }?[0])
}

/// All variables here are scalars: nValues must equal nValueReferences.
fn scalars(nvr: usize, n_values: usize) -> CallResult {
    if nvr == n_values {
        Ok(())
    } else {
        Err(refused(format!(
            "nValues = {n_values} but nValueReferences = {nvr}: every variable of this FMU is a scalar"
        )))
    }
}

fn unknown_vr(kind: &str, vr: u32) -> Error {
    refused(format!("no {kind} variable has value reference {vr}"))
}

fn vr_list(vr: *const Fmi3ValueReference, n: usize) -> String {
    // SAFETY: only called while logging calls, with the same arguments the call checks.
    match unsafe { slice(vr, n, "valueReferences") } {
        Ok(v) => format!("nValueReferences={n}, valueReferences={v:?}"),
        Err(_) => format!("nValueReferences={n}, valueReferences=NULL"),
    }
}

// ---------------------------------------------------------------- version, logging

// A byte string, not a c"" literal: those need Rust 1.77, the library builds with 1.63.
#[allow(clippy::manual_c_str_literals)]
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    b"3.0\0".as_ptr() as *const c_char
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n_categories: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    let details = || format!("loggingOn={logging_on}, nCategories={n_categories}");
    // SAFETY (the closures): the pointers are the master's arguments of this call.
    unsafe {
        run(c, "fmi3SetDebugLogging", ANY, details, |inst| {
            let ptrs = slice(categories, n_categories, "categories")?;
            let names: Vec<&str> = ptrs
                .iter()
                .map(|&p| c_str(p).ok_or_else(|| refused("a category is NULL or not UTF-8")))
                .collect::<Result<_, _>>()?;
            inst.logger_mut()
                .set_categories(logging_on != FMI3_FALSE, &names)
                .map_err(|bad| refused(format!("unknown log category `{bad}`")))
        })
    }
}

// ---------------------------------------------------------------- instantiation

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    // SAFETY: the master's arguments of this call.
    unsafe {
        refuse_instantiation(
            instance_name,
            environment,
            log_message,
            "fmi3InstantiateModelExchange",
            NOT_MODEL_EXCHANGE,
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _clock_update: Fmi3ClockUpdateCallback,
    _lock_preemption: Fmi3LockPreemptionCallback,
    _unlock_preemption: Fmi3UnlockPreemptionCallback,
) -> Fmi3Instance {
    let reason = "this FMU implements FMI 3.0 co-simulation only, not Scheduled Execution";
    // SAFETY: the master's arguments of this call.
    unsafe {
        refuse_instantiation(instance_name, environment, log_message, "fmi3InstantiateScheduledExecution", reason)
    }
}

unsafe fn refuse_instantiation(
    instance_name: Fmi3String,
    environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    function: &str,
    reason: &str,
) -> Fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a NUL-terminated string or NULL.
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

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize,
    environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _intermediate_update: Fmi3IntermediateUpdateCallback,
) -> Fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        // Without a logger there is nobody to tell why: refuse silently.
        let callback = match log_message {
            Some(callback) => callback,
            None => return std::ptr::null_mut(),
        };
        // SAFETY: NUL-terminated strings or NULL.
        let (name, token, resources) =
            unsafe { (c_str(instance_name), c_str(instantiation_token), c_str(resource_path)) };
        let name = name.unwrap_or("");
        let shown_name = if name.is_empty() { "(unnamed)" } else { name };
        let sink = || Box::new(CallbackSink { callback, environment });
        let fail = |message: String| {
            let line = format!("fmi3InstantiateCoSimulation: {message}");
            Logger::new(sink(), shown_name, false).log(Status::Error, Category::Error, &line);
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName is NULL or empty".into());
        }
        match token {
            Some(t) if t == INSTANTIATION_TOKEN => {}
            Some(t) => return fail(format!("instantiationToken {t} does not match this FMU's {INSTANTIATION_TOKEN}")),
            None => return fail("instantiationToken is NULL".into()),
        }
        if event_mode_used != FMI3_FALSE {
            return fail(format!("eventModeUsed = true refused: {NO_EVENT_MODE}"));
        }
        if n_required_intermediate_variables != 0 {
            return fail(format!(
                "requiredIntermediateVariables refused: {}",
                super::PROVIDES_INTERMEDIATE_UPDATE_REFUSAL
            ));
        }
        let resources = match resources {
            Some(r) if !r.is_empty() => Path::new(r),
            _ => return fail("resourcePath is NULL or empty: the FMU needs its resources/presets".into()),
        };
        let model = match Coupler::instantiate(resources) {
            Ok(m) => m,
            Err(e) => return fail(e.message().to_string()),
        };
        let inst = Box::new(Fmu::new(sink(), state_name, name, logging_on != FMI3_FALSE, model));
        if inst.logger().logs_calls() {
            let line =
                format!("fmi3InstantiateCoSimulation(instanceName={name}, resourcePath={})", resources.display());
            inst.logger().log(Status::Ok, Category::Calls, &line);
        }
        Box::into_raw(inst) as Fmi3Instance
    }))
    .unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: c came from fmi3InstantiateCoSimulation (Box::into_raw) and is freed once.
        let inst = unsafe { Box::from_raw(c as *mut Fmu) };
        if inst.logger().logs_calls() {
            inst.logger().log(Status::Ok, Category::Calls, "fmi3FreeInstance()");
        }
    }));
}

// ---------------------------------------------------------------- life cycle

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: Fmi3Float64,
    start_time: Fmi3Float64,
    stop_time_defined: Fmi3Boolean,
    stop_time: Fmi3Float64,
) -> Fmi3Status {
    let details = || format!("startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time}");
    // SAFETY: see `run`.
    unsafe {
        run(c, "fmi3EnterInitializationMode", INSTANTIATED, details, |inst| {
            let stop = if stop_time_defined != FMI3_FALSE { Some(stop_time) } else { None };
            inst.setup_experiment(start_time, stop)?;
            inst.enter_initialization_mode()
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: see `run`.
    unsafe { run(c, "fmi3ExitInitializationMode", INITIALIZATION, String::new, |inst| inst.exit_initialization_mode()) }
}

refusing_function!(NO_EVENT_MODE, fmi3EnterEventMode());

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: see `run`.
    unsafe { run(c, "fmi3Terminate", STEP, String::new, |inst| inst.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: see `run`.
    unsafe { run(c, "fmi3Reset", ANY, String::new, |inst| inst.reset()) }
}

// ---------------------------------------------------------------- get / set

/// Runs `each` on every (value reference, value) pair; a warning (a usable value with a
/// caveat) does not stop the others, and is returned at the end.
fn each_value<A, B>(pairs: impl Iterator<Item = (A, B)>, mut each: impl FnMut(A, B) -> CallResult) -> CallResult {
    let mut warning = Ok(());
    for (a, b) in pairs {
        match each(a, b) {
            Err(Error::Warning(m)) => warning = Err(Error::Warning(m)),
            other => other?,
        }
    }
    warning
}

/// A getter of scalars: checks the arrays, then `each` writes the value of one value reference.
unsafe fn get<T>(
    c: Fmi3Instance,
    name: &'static str,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*mut T, usize),
    mut each: impl FnMut(&mut Fmu, u32, &mut T) -> CallResult,
) -> Fmi3Status {
    // SAFETY: see `run`; the arrays are the master's arguments of this call.
    unsafe {
        run(
            c,
            name,
            READABLE,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let (vrs, out) = (slice(vr, nvr, "valueReferences")?, slice_mut(values, nvr, "values")?);
                each_value(vrs.iter().zip(out.iter_mut()), |&r, slot| each(inst, r, slot))
            },
        )
    }
}

/// A setter of scalars: checks the arrays, then `each` sets one value.
unsafe fn set<T: Copy>(
    c: Fmi3Instance,
    name: &'static str,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*const T, usize),
    mut each: impl FnMut(&mut Fmu, u32, T) -> CallResult,
) -> Fmi3Status {
    // SAFETY: see `run`; the arrays are the master's arguments of this call.
    unsafe {
        run(
            c,
            name,
            SETTABLE,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let (vrs, values) = (slice(vr, nvr, "valueReferences")?, slice(values, nvr, "values")?);
                each_value(vrs.iter().zip(values), |&r, &v| each(inst, r, v))
            },
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Float64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `get`.
    unsafe {
        get(c, "fmi3GetFloat64", (vr, nvr), (values, n_values), |inst, r, slot| match lookup(r) {
            Some(Variable::Float64(var)) => inst.get_reals(&[var.info().vr], std::slice::from_mut(slot)),
            Some(Variable::InputDerivative(var)) => {
                inst.get_input_derivatives(&[var.info().vr], std::slice::from_mut(slot))
            }
            Some(Variable::Time) => {
                *slot = inst.time();
                Ok(())
            }
            _ => Err(unknown_vr("Float64", r)),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Float64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `set`.
    unsafe {
        set(c, "fmi3SetFloat64", (vr, nvr), (values, n_values), |inst, r, v| match lookup(r) {
            Some(Variable::Float64(var)) if var.info().causality == Causality::Input => {
                // der(u) is a variable of its own in FMI 3.0: setting u keeps it (the runtime
                // would hold u over the next step).
                let (u, mut rate) = ([var.info().vr], [0.0]);
                inst.get_input_derivatives(&u, &mut rate)?;
                inst.set_reals(&u, &[v])?;
                inst.set_input_derivatives(&u, &[1], &rate)
            }
            Some(Variable::Float64(var)) => inst.set_reals(&[var.info().vr], &[v]),
            Some(Variable::InputDerivative(var)) => inst
                .set_input_derivatives(&[var.info().vr], &[1], &[v])
                .map_err(|e| e.context(&format!("der({})", var.info().name))),
            Some(Variable::Time) => Err(refused("`time` is the independent variable: fmi3DoStep advances it")),
            _ => Err(unknown_vr("Float64", r)),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Int64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `get`.
    unsafe {
        get(c, "fmi3GetInt64", (vr, nvr), (values, n_values), |inst, r, slot| match lookup(r) {
            Some(Variable::Enumeration(var)) => {
                let mut code = [0];
                let result = inst.get_integers(&[var.info().vr], &mut code);
                *slot = i64::from(code[0]);
                result
            }
            _ => Err(unknown_vr("Int64 (Enumeration)", r)),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Int64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `set`.
    unsafe {
        set(c, "fmi3SetInt64", (vr, nvr), (values, n_values), |inst, r, v| match lookup(r) {
            // Out of i32 range is out of every enumeration's range: the model's check names the items.
            Some(Variable::Enumeration(var)) => {
                inst.set_integers(&[var.info().vr], &[i32::try_from(v).unwrap_or(i32::MIN)])
            }
            _ => Err(unknown_vr("Int64 (Enumeration)", r)),
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3String,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `run`; the arrays are the master's arguments of this call.
    unsafe {
        run(
            c,
            "fmi3GetString",
            READABLE,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let (vrs, out) = (slice(vr, nvr, "valueReferences")?, slice_mut(values, nvr, "values")?);
                let model_vrs = vrs
                    .iter()
                    .map(|&r| match lookup(r) {
                        Some(Variable::String(var)) => Ok(var.info().vr),
                        _ => Err(unknown_vr("String", r)),
                    })
                    .collect::<Result<Vec<u32>, Error>>()?;
                // The runtime keeps the strings until the next fmi3GetString on this instance.
                for (slot, text) in out.iter_mut().zip(inst.get_strings(&model_vrs)?) {
                    *slot = text.as_ptr();
                }
                Ok(())
            },
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3String,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `set`; `c_str` reads the master's NUL-terminated strings.
    unsafe {
        set(c, "fmi3SetString", (vr, nvr), (values, n_values), |inst, r, p| {
            let var = match lookup(r) {
                Some(Variable::String(var)) => var,
                _ => return Err(unknown_vr("String", r)),
            };
            let text = c_str(p).ok_or_else(|| refused(format!("`{}`: value is NULL or not UTF-8", var.info().name)))?;
            inst.set_strings(&[var.info().vr], &[text])
        })
    }
}

/// Getters and setters of the types this FMU has no variable of: empty calls succeed (in the
/// states where the call is allowed), any value reference is unknown.
macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $kind:literal) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: see `get`.
            unsafe { get(c, stringify!($get), (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr($kind, r))) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *const $t,
            n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: see `set`.
            unsafe { set(c, stringify!($set), (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr($kind, r))) }
        }
    };
}

no_variables_of_type!(fmi3GetFloat32, fmi3SetFloat32, Fmi3Float32, "Float32");
no_variables_of_type!(fmi3GetInt8, fmi3SetInt8, Fmi3Int8, "Int8");
no_variables_of_type!(fmi3GetUInt8, fmi3SetUInt8, Fmi3UInt8, "UInt8");
no_variables_of_type!(fmi3GetInt16, fmi3SetInt16, Fmi3Int16, "Int16");
no_variables_of_type!(fmi3GetUInt16, fmi3SetUInt16, Fmi3UInt16, "UInt16");
no_variables_of_type!(fmi3GetInt32, fmi3SetInt32, Fmi3Int32, "Int32");
no_variables_of_type!(fmi3GetUInt32, fmi3SetUInt32, Fmi3UInt32, "UInt32");
no_variables_of_type!(fmi3GetUInt64, fmi3SetUInt64, Fmi3UInt64, "UInt64");
no_variables_of_type!(fmi3GetBoolean, fmi3SetBoolean, Fmi3Boolean, "Boolean");

// Binary: as above; valueSizes is never read or written, since no value reference is valid.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _value_sizes: *mut usize,
    values: *mut Fmi3Binary,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `get`.
    unsafe { get(c, "fmi3GetBinary", (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr("Binary", r))) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _value_sizes: *const usize,
    values: *const Fmi3Binary,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `set`.
    unsafe { set(c, "fmi3SetBinary", (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr("Binary", r))) }
}

refusing_function!(NO_CLOCKS, fmi3GetClock(_vr: *const Fmi3ValueReference, _nvr: usize, _values: *mut Fmi3Clock));

refusing_function!(NO_CLOCKS, fmi3SetClock(_vr: *const Fmi3ValueReference, _nvr: usize, _values: *const Fmi3Clock));

// ---------------------------------------------------------------- dependencies

const NO_PER_ELEMENT_DEPENDENCIES: &str = super::PROVIDES_PER_ELEMENT_DEPENDENCIES_REFUSAL;

refusing_function!(NO_PER_ELEMENT_DEPENDENCIES, fmi3GetNumberOfVariableDependencies(_vr: Fmi3ValueReference, _n: *mut usize));

refusing_function!(NO_PER_ELEMENT_DEPENDENCIES, fmi3GetVariableDependencies(_dependent: Fmi3ValueReference, _element_indices_of_dependent: *mut usize, _independents: *mut Fmi3ValueReference, _element_indices_of_independents: *mut usize, _dependency_kinds: *mut Fmi3DependencyKind, _n_dependencies: usize));

// ---------------------------------------------------------------- FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    // SAFETY: see `run`, `out` and `store`.
    unsafe {
        run(c, "fmi3GetFMUState", ANY, String::new, |inst| {
            store(out(state, "FMUState")?, inst.snapshot());
            Ok(())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    // SAFETY: see `run` and `snapshot_ref`.
    unsafe {
        run(c, "fmi3SetFMUState", ANY, String::new, |inst| {
            inst.restore(snapshot_ref(state)?);
            Ok(())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    // SAFETY: see `run`.
    unsafe {
        run(c, "fmi3FreeFMUState", ANY, String::new, |_| {
            free_state::<Coupler>(state);
            Ok(())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    // SAFETY: see `run`, `out` and `snapshot_ref`.
    unsafe {
        run(c, "fmi3SerializedFMUStateSize", ANY, String::new, |inst| {
            *out(size, "size")? = inst.serialize(snapshot_ref(state)?).len();
            Ok(())
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    bytes: *mut Fmi3Byte,
    size: usize,
) -> Fmi3Status {
    // SAFETY: see `run`, `slice_mut` and `snapshot_ref`.
    unsafe {
        run(
            c,
            "fmi3SerializeFMUState",
            ANY,
            || format!("size={size}"),
            |inst| {
                let data = inst.serialize(snapshot_ref(state)?);
                if size < data.len() {
                    return Err(refused(format!("buffer of {size} bytes is too small: {} needed", data.len())));
                }
                slice_mut(bytes, data.len(), "serializedState")?.copy_from_slice(&data);
                Ok(())
            },
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    bytes: *const Fmi3Byte,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: see `run`, `slice`, `out` and `store`.
    unsafe {
        run(
            c,
            "fmi3DeserializeFMUState",
            ANY,
            || format!("size={size}"),
            |inst| {
                let data = slice(bytes, size, "serializedState")?;
                let slot = out(state, "FMUState")?;
                store(slot, inst.deserialize(data)?);
                Ok(())
            },
        )
    }
}

// ---------------------------------------------------------------- derivatives

/// The model's value references of Float64 variables (knowns, unknowns, outputs).
fn float64_vrs(vrs: &[Fmi3ValueReference]) -> Result<Vec<u32>, Error> {
    vrs.iter()
        .map(|&r| match lookup(r) {
            Some(Variable::Float64(var)) => Ok(var.info().vr),
            _ => Err(unknown_vr("Float64", r)),
        })
        .collect()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: Fmi3Instance,
    unknowns: *const Fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const Fmi3ValueReference,
    n_knowns: usize,
    seed: *const Fmi3Float64,
    n_seed: usize,
    sensitivity: *mut Fmi3Float64,
    n_sensitivity: usize,
) -> Fmi3Status {
    let details = || format!("nUnknowns={n_unknowns}, nKnowns={n_knowns}");
    // SAFETY: see `run`; the arrays are the master's arguments of this call.
    unsafe {
        run(c, "fmi3GetDirectionalDerivative", READABLE, details, |inst| {
            if n_seed != n_knowns || n_sensitivity != n_unknowns {
                return Err(refused(format!(
                    "nSeed = {n_seed} must equal nKnowns = {n_knowns} and nSensitivity = {n_sensitivity} nUnknowns = {n_unknowns} (scalars)"
                )));
            }
            let unknown_vrs = float64_vrs(slice(unknowns, n_unknowns, "unknowns")?)?;
            let known_vrs = float64_vrs(slice(knowns, n_knowns, "knowns")?)?;
            let seed = slice(seed, n_seed, "seed")?;
            let out = slice_mut(sensitivity, n_sensitivity, "sensitivity")?;
            inst.directional_derivative(&unknown_vrs, &known_vrs, seed, out)
        })
    }
}

refusing_function!(super::PROVIDES_ADJOINT_DERIVATIVES_REFUSAL, fmi3GetAdjointDerivative(_unknowns: *const Fmi3ValueReference, _n_unknowns: usize, _knowns: *const Fmi3ValueReference, _n_knowns: usize, _seed: *const Fmi3Float64, _n_seed: usize, _sensitivity: *mut Fmi3Float64, _n_sensitivity: usize));

#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    orders: *const Fmi3Int32,
    values: *mut Fmi3Float64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: see `run`; the arrays are the master's arguments of this call.
    unsafe {
        run(
            c,
            "fmi3GetOutputDerivatives",
            STEP_OR_TERMINATED,
            || vr_list(vr, nvr),
            |inst| {
                scalars(nvr, n_values)?;
                let model_vrs = float64_vrs(slice(vr, nvr, "valueReferences")?)?;
                let (orders, out) = (slice(orders, nvr, "orders")?, slice_mut(values, nvr, "values")?);
                inst.output_derivatives(&model_vrs, orders, out)
            },
        )
    }
}

// ---------------------------------------------------------------- configuration, clocks, events

refusing_function!(NO_STRUCTURAL_PARAMETERS, fmi3EnterConfigurationMode());

refusing_function!(NO_STRUCTURAL_PARAMETERS, fmi3ExitConfigurationMode());

// The clock interval and shift functions.
refusing_function!(NO_CLOCKS, fmi3GetIntervalDecimal(
    _vr: *const Fmi3ValueReference,
    _nvr: usize,
    _intervals: *mut Fmi3Float64,
    _qualifiers: *mut Fmi3IntervalQualifier
));
refusing_function!(NO_CLOCKS, fmi3GetIntervalFraction(
    _vr: *const Fmi3ValueReference,
    _nvr: usize,
    _counters: *mut Fmi3UInt64,
    _resolutions: *mut Fmi3UInt64,
    _qualifiers: *mut Fmi3IntervalQualifier
));
refusing_function!(NO_CLOCKS, fmi3GetShiftDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _shifts: *mut Fmi3Float64));
refusing_function!(NO_CLOCKS, fmi3GetShiftFraction(
    _vr: *const Fmi3ValueReference,
    _nvr: usize,
    _counters: *mut Fmi3UInt64,
    _resolutions: *mut Fmi3UInt64
));
refusing_function!(NO_CLOCKS, fmi3SetIntervalDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _intervals: *const Fmi3Float64));
refusing_function!(NO_CLOCKS, fmi3SetIntervalFraction(
    _vr: *const Fmi3ValueReference,
    _nvr: usize,
    _counters: *const Fmi3UInt64,
    _resolutions: *const Fmi3UInt64
));
refusing_function!(NO_CLOCKS, fmi3SetShiftDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _shifts: *const Fmi3Float64));
refusing_function!(NO_CLOCKS, fmi3SetShiftFraction(
    _vr: *const Fmi3ValueReference,
    _nvr: usize,
    _counters: *const Fmi3UInt64,
    _resolutions: *const Fmi3UInt64
));

refusing_function!("providesEvaluateDiscreteStates = false: this FMU has no clocks", fmi3EvaluateDiscreteStates());

refusing_function!(NO_EVENT_MODE, fmi3UpdateDiscreteStates(_discrete_states_need_update: *mut Fmi3Boolean, _terminate_simulation: *mut Fmi3Boolean, _nominals_changed: *mut Fmi3Boolean, _values_changed: *mut Fmi3Boolean, _next_event_time_defined: *mut Fmi3Boolean, _next_event_time: *mut Fmi3Float64));

// ---------------------------------------------------------------- Model Exchange

refusing_function!(NOT_MODEL_EXCHANGE, fmi3EnterContinuousTimeMode());
refusing_function!(NOT_MODEL_EXCHANGE, fmi3CompletedIntegratorStep(
    _no_set_fmu_state_prior: Fmi3Boolean,
    _enter_event_mode: *mut Fmi3Boolean,
    _terminate_simulation: *mut Fmi3Boolean
));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3SetTime(_time: Fmi3Float64));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3SetContinuousStates(_states: *const Fmi3Float64, _n: usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetContinuousStateDerivatives(_derivatives: *mut Fmi3Float64, _n: usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetEventIndicators(_indicators: *mut Fmi3Float64, _n: usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetContinuousStates(_states: *mut Fmi3Float64, _n: usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetNominalsOfContinuousStates(_nominals: *mut Fmi3Float64, _n: usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetNumberOfEventIndicators(_n: *mut usize));
refusing_function!(NOT_MODEL_EXCHANGE, fmi3GetNumberOfContinuousStates(_n: *mut usize));

// ---------------------------------------------------------------- co-simulation

refusing_function!(
    "Step Mode is entered by fmi3ExitInitializationMode: this FMU has no event mode (hasEventMode = false)",
    fmi3EnterStepMode()
);

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    current_communication_point: Fmi3Float64,
    communication_step_size: Fmi3Float64,
    _no_set_fmu_state_prior: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut Fmi3Float64,
) -> Fmi3Status {
    let details = || {
        format!(
            "currentCommunicationPoint={current_communication_point}, communicationStepSize={communication_step_size}"
        )
    };
    // SAFETY: see `run` and `out`.
    unsafe {
        run(c, "fmi3DoStep", STEP, details, |inst| {
            let flags = [
                (event_handling_needed, "eventHandlingNeeded"),
                (terminate_simulation, "terminateSimulation"),
                (early_return, "earlyReturn"),
            ];
            for (ptr, what) in flags {
                if ptr.is_null() {
                    return Err(refused(format!("{what} is NULL")));
                }
            }
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            // Never an event, never a request to stop, never an early return. Raw writes: the
            // master may pass one flag variable for several of them.
            for (ptr, _) in flags {
                *ptr = FMI3_FALSE;
            }
            let result = inst.do_step(current_communication_point, communication_step_size);
            *last = inst.time();
            result
        })
    }
}

// ---------------------------------------------------------------- Scheduled Execution

refusing_function!("this FMU implements FMI 3.0 co-simulation only, not Scheduled Execution", fmi3ActivateModelPartition(_clock_reference: Fmi3ValueReference, _activation_time: Fmi3Float64));
