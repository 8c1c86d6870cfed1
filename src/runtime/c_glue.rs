//! The C-facing glue both skins share, generic over the model: the panic firewall around
//! every call, instantiation and freeing, debug logging, and the FMU-state functions. A skin
//! passes its C arguments through and maps the returned [`Status`] to its C enum.

use super::c_args::{c_str, panic_message, slice, slice_mut, snapshot_ref, store};
use super::{Category, Error, Instance, LogSink, Logger, Model, Outcome, StateNames, StateSet, Status};
use std::os::raw::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// The instance behind a C handle (None for NULL).
///
/// # Safety
/// `c` is NULL or a handle [`instantiate`] returned for `M` and [`free`] has not freed; the
/// master calls one instance from one thread at a time.
pub unsafe fn instance<'a, M: Model>(c: *mut c_void) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        None
    } else {
        // SAFETY: per this function's contract.
        Some(unsafe { &mut *(c as *mut Instance<M>) })
    }
}

/// Runs one call on an instance behind the panic firewall: the runtime's state check, call
/// log and status. NULL is Error; a panic is Fatal, logged, and leaves the instance unusable.
///
/// # Safety
/// As [`instance`].
pub unsafe fn run<M: Model, R: Into<Outcome>>(
    c: *mut c_void,
    name: &str,
    allowed: StateSet,
    details: impl FnOnce() -> String,
    body: impl FnOnce(&mut Instance<M>) -> Result<R, Error>,
) -> Status {
    // SAFETY: per this function's contract.
    let inst = match unsafe { instance::<M>(c) } {
        Some(inst) => inst,
        None => return Status::Error,
    };
    match catch_unwind(AssertUnwindSafe(|| inst.call(name, allowed, details, body))) {
        Ok(status) => status,
        Err(payload) => {
            let message = format!("{name}: internal error (panic): {}", panic_message(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.fatal(&message)));
            Status::Fatal
        }
    }
}

/// A new instance handle, or NULL with the reason logged; never panics. Checks the instance
/// name, then the skin's `checks` of its own arguments (which give the resources folder and
/// the details of the call log line), then instantiates the model. `sink(shown_name)` makes
/// the master's logger; `function` is the skin's instantiate function, for the messages.
pub fn instantiate<M: Model, S: LogSink + 'static>(
    function: &str,
    instance_name: Option<&str>,
    logging_on: bool,
    state_names: StateNames,
    sink: impl Fn(&str) -> S,
    checks: impl FnOnce() -> Result<(PathBuf, String), String>,
) -> *mut c_void {
    catch_unwind(AssertUnwindSafe(|| {
        let name = instance_name.unwrap_or("");
        let shown = if name.is_empty() { "(unnamed)" } else { name };
        let fail = |message: String| {
            let line = format!("{function}: {message}");
            Logger::new(Box::new(sink(shown)), shown, false).log(Status::Error, Category::Error, &line);
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName is NULL or empty".into());
        }
        let (resources, details) = match checks() {
            Ok(checked) => checked,
            Err(message) => return fail(message),
        };
        let model = match M::instantiate(&resources) {
            Ok(m) => m,
            Err(e) => return fail(e.message().to_string()),
        };
        let inst = Box::new(Instance::new(Box::new(sink(shown)), state_names, name, logging_on, model));
        if inst.logger().logs_calls() {
            let line = format!("{function}(instanceName={name}, {details})");
            inst.logger().log(Status::Ok, Category::Calls, &line);
        }
        Box::into_raw(inst) as *mut c_void
    }))
    .unwrap_or(std::ptr::null_mut())
}

/// Frees an instance; NULL is a no-op. `function` is the skin's free function, for the log.
///
/// # Safety
/// `c` is NULL or a handle [`instantiate`] returned for `M`, freed once.
pub unsafe fn free<M: Model>(c: *mut c_void, function: &str) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per this function's contract (Box::into_raw in `instantiate`).
        let inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
        if inst.logger().logs_calls() {
            inst.logger().log(Status::Ok, Category::Calls, &format!("{function}()"));
        }
    }));
}

/// The set-debug-logging call: `categories` are the master's `n` C strings (none: all).
///
/// # Safety
/// As [`slice()`] and [`c_str`].
pub unsafe fn set_debug_logging<M: Model>(
    inst: &mut Instance<M>,
    on: bool,
    categories: *const *const c_char,
    n: usize,
) -> Result<(), Error> {
    // SAFETY: per this function's contract.
    let ptrs = unsafe { slice(categories, n, "categories") }?;
    let names: Vec<&str> = ptrs
        .iter()
        // SAFETY: per this function's contract.
        .map(|&p| unsafe { c_str(p) }.ok_or_else(|| Error::Refused("a category is NULL or not UTF-8".into())))
        .collect::<Result<_, _>>()?;
    inst.logger_mut().set_categories(on, &names).map_err(|bad| Error::Refused(format!("unknown log category `{bad}`")))
}

// ---------------------------------------------------------------- FMU states
// `slot` is the master's FMU-state pointer to write (`what` is its name in the standard);
// `state` one it got from a get or deserialize call.

/// Get-FMU-state: the instance's state into the master's slot (a new one or over the old).
///
/// # Safety
/// As [`slice_mut`] and [`store`].
pub unsafe fn get_state<M: Model>(inst: &Instance<M>, slot: *mut *mut c_void, what: &str) -> Result<(), Error> {
    // SAFETY: per this function's contract.
    unsafe { store(&mut slice_mut(slot, 1, what)?[0], inst.snapshot()) };
    Ok(())
}

/// # Safety
/// As [`snapshot_ref`].
pub unsafe fn set_state<M: Model>(inst: &mut Instance<M>, state: *mut c_void) -> Result<(), Error> {
    // SAFETY: per this function's contract.
    inst.restore(unsafe { snapshot_ref(state) }?);
    Ok(())
}

/// The size of a state serialized.
///
/// # Safety
/// As [`snapshot_ref`].
pub unsafe fn state_size<M: Model>(inst: &Instance<M>, state: *mut c_void) -> Result<usize, Error> {
    // SAFETY: per this function's contract.
    Ok(inst.serialize(unsafe { snapshot_ref(state) }?).len())
}

/// # Safety
/// As [`snapshot_ref`] and [`slice_mut`] (`bytes` has room for `size` bytes).
pub unsafe fn serialize_state<M: Model>(
    inst: &Instance<M>,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Result<(), Error> {
    // SAFETY: per this function's contract.
    let data = inst.serialize(unsafe { snapshot_ref(state) }?);
    if size < data.len() {
        return Err(Error::Refused(format!("buffer of {size} bytes is too small: {} needed", data.len())));
    }
    // SAFETY: per this function's contract.
    unsafe { slice_mut(bytes, data.len(), "serializedState") }?.copy_from_slice(&data);
    Ok(())
}

/// # Safety
/// As [`slice()`], [`slice_mut`] and [`store`].
pub unsafe fn deserialize_state<M: Model>(
    inst: &Instance<M>,
    bytes: *const u8,
    size: usize,
    slot: *mut *mut c_void,
    what: &str,
) -> Result<(), Error> {
    // SAFETY: per this function's contract.
    let (data, slot) = unsafe { (slice(bytes, size, "serializedState")?, &mut slice_mut(slot, 1, what)?[0]) };
    let snapshot = inst.deserialize(data)?;
    // SAFETY: per this function's contract.
    unsafe { store(slot, snapshot) };
    Ok(())
}
