//! `maglev-fmu`: the FMI 2.0 and FMI 3.0 Co-Simulation C ABIs over every
//! generated model.
//!
//! One shared library serves all models and both versions (their functions
//! are named `fmi2*` and `fmi3*` and cannot clash): instantiation picks the
//! model by its GUID (FMI 3.0: its instantiation token), so the same binary is
//! packaged as `binaries/linux64/<modelIdentifier>.so` in every FMI 2.0 FMU
//! and as `binaries/x86_64-linux/<modelIdentifier>.so` in every FMI 3.0 one
//! (`maglev fmu build --fmi 2|3`), and the same source built for Windows as
//! the `.dll` (`scripts/build-win64`). Both versions drive one state machine
//! ([`instance`]); [`fmi2`] and [`fmi3`] only translate the calls. Nothing
//! here depends on the platform but the decoding of FMI 2.0's resource URIs
//! ([`uri`]); serialised states are little-endian with fixed-width fields, so
//! a state saved on one platform (or by one version) restores on the other.
//! Every exported function checks its pointers, catches panics and reports
//! errors through the importer's logger; Model Exchange (and FMI 3.0's
//! Scheduled Execution) functions return an error.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

mod calls;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod status;
pub mod uri;

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use instance::{error, Instance, Message, Outcome};
use maglev::fmi::LogCategory;
use status::{LogFilter, Status};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2String = *const c_char;
pub type fmi2Byte = c_char;
pub type fmi2Status = c_int;

pub type fmi2CallbackLogger =
    Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...)>;

#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

const FMI2_COSIMULATION: c_int = 1;

/// FMI 3.0's logger (fmi3LogMessageCallback).
pub type fmi3LogMessageCallback = Option<unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>;

/// Where an instance's messages go: the importer's logger of either version.
#[derive(Clone, Copy)]
enum Logger {
    Fmi2(fmi2CallbackFunctions),
    Fmi3 { environment: *mut c_void, log: fmi3LogMessageCallback },
}

/// The largest serialised FMU state this library writes or reads (1 GiB).
pub const MAX_STATE_BYTES: usize = 1 << 30;

/// What `fmi2Component` points to.
struct Component {
    name: CString,
    logger: Logger,
    logging_on: bool,
    /// Categories enabled by fmi2SetDebugLogging.
    enabled: LogFilter,
    inst: Instance,
}

impl Component {
    fn log(&self, status: Status, category: LogCategory, text: &str) {
        // warnings and worse always reach the importer; the rest only when asked for
        let always = status >= Status::Warning;
        if !(always || (self.logging_on && self.enabled.is_on(category))) {
            return;
        }
        log_to(&self.logger, &self.name, status, category, text);
    }

    fn finish(&mut self, what: &str, r: Outcome) -> fmi2Status {
        if self.logging_on && self.enabled.is_on(LogCategory::Calls) {
            self.log(Status::Ok, LogCategory::Calls, what);
        }
        // the call's warnings (a stability output that cannot be had, say)
        let notes = std::mem::take(&mut self.inst.notes);
        for n in &notes {
            self.log(n.status, n.category, &n.text);
        }
        match r {
            Ok(Status::Ok) if !notes.is_empty() => Status::Warning.code(),
            Ok(s) => s.code(),
            Err(m) => {
                // A physical fault (fmi2Discard) is logged with status fmi2Warning: importers
                // rank a message by its status, and libcosim prints discard-status messages at
                // debug level only (ok: trace, warning: warning, error: error), where a user
                // never sees why the step failed. The call itself still returns fmi2Discard.
                let shown = if m.status == Status::Discard { Status::Warning } else { m.status };
                self.log(shown, m.category, &m.text);
                m.status.code()
            }
        }
    }
}

/// One message through the importer's logger, if it gave one.
fn log_to(logger: &Logger, instance: &CStr, status: Status, category: LogCategory, text: &str) {
    let cat = CString::new(category.name()).unwrap_or_default();
    let msg = CString::new(text.replace('\0', " ")).unwrap_or_default();
    match *logger {
        Logger::Fmi2(callbacks) => {
            let Some(log) = callbacks.logger else { return };
            // SAFETY: the importer's logger (FMI 2.0, sec. 2.1.5), called with a "%s" format and
            // one NUL-terminated string argument; every pointer lives until the call returns.
            unsafe {
                log(
                    callbacks.componentEnvironment,
                    instance.as_ptr(),
                    status.code(),
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
        Logger::Fmi3 { environment, log } => {
            let Some(log) = log else { return };
            // SAFETY: the importer's logger (FMI 3.0, sec. 2.3.1): the message is plain text, not
            // a format; every pointer lives until the call returns.
            unsafe { log(environment, status.code(), cat.as_ptr(), msg.as_ptr()) };
        }
    }
}

thread_local! {
    /// Inside an FMI call on this thread: a panic is caught and logged through
    /// the importer's callback, and its message must not reach the host's stderr.
    static IN_CALL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    /// The message of the last panic caught in a call.
    static PANIC_TEXT: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
}

/// Runs `f` with panics kept quiet (their text kept for the log): the
/// library's panic hook (its own std's, not the host's) stays silent inside
/// FMI calls and defers to the default hook elsewhere.
fn quietly<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_CALL.with(|c| c.get()) {
                PANIC_TEXT.with(|t| *t.borrow_mut() = info.to_string());
            } else {
                default(info)
            }
        }));
    });
    let outer = IN_CALL.with(|c| c.replace(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    IN_CALL.with(|c| c.set(outer));
    r
}

/// Runs `f` on a live component, catching panics.
///
/// # Safety
/// `c` is NULL or a component made by [`fmi2Instantiate`] and not yet freed.
unsafe fn with(c: fmi2Component, what: &str, f: impl FnOnce(&mut Component) -> Outcome) -> fmi2Status {
    if c.is_null() {
        return Status::Error.code();
    }
    // SAFETY: non-null components come from fmi2Instantiate (Box::into_raw) and live until
    // fmi2FreeInstance; FMI 2.0 forbids concurrent calls on one instance.
    let comp = unsafe { &mut *(c as *mut Component) };
    match quietly(|| f(&mut *comp)) {
        Ok(r) => comp.finish(what, r),
        Err(_) => {
            comp.inst.phase = instance::Phase::Error;
            let why = PANIC_TEXT.with(|t| t.borrow().clone());
            let text = format!("{what}: internal error (panic: {why}); the instance is unusable");
            comp.log(Status::Fatal, LogCategory::StatusFatal, &text);
            Status::Fatal.code()
        }
    }
}

/// The `n` elements at `p`, or an error naming `what` when `p` is NULL.
///
/// # Safety
/// A non-null `p` points to `n` initialised elements that outlive the call.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Message> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(error(format!("{what} is NULL")));
    }
    // SAFETY: the caller's contract: the importer passes arrays of n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The `n` writable elements at `p`, or an error naming `what` when `p` is NULL.
///
/// # Safety
/// A non-null `p` points to `n` writable elements, not aliased during the call.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Message> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(error(format!("{what} is NULL")));
    }
    // SAFETY: the caller's contract: the importer passes arrays of n elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The one writable value at `p` (an out-parameter), or an error naming `what`.
///
/// # Safety
/// A non-null `p` points to a writable value.
unsafe fn out<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, Message> {
    // SAFETY: the caller's contract, with n = 1.
    Ok(&mut unsafe { slice_mut(p, 1, what) }?[0])
}

/// A NUL-terminated UTF-8 string from the importer, `None` for NULL or invalid UTF-8.
///
/// # Safety
/// A non-null `p` points to a NUL-terminated string.
unsafe fn string<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the caller's contract: importer strings are NUL-terminated.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

// ---------------------------------------------------------------- FMU state handles

/// An FMU state handle owning the saved bytes.
fn new_state(bytes: Vec<u8>) -> fmi2FMUstate {
    Box::into_raw(Box::new(bytes)) as fmi2FMUstate
}

/// The bytes behind a state handle.
///
/// # Safety
/// `state` is non-null and was made by [`new_state`] and not yet freed.
unsafe fn state_bytes<'a>(state: fmi2FMUstate) -> &'a [u8] {
    // SAFETY: the caller's contract: a live handle from new_state points to a Vec<u8>.
    unsafe { &*(state as *const Vec<u8>) }
}

/// Frees a state handle (NULL is allowed).
///
/// # Safety
/// A non-null `state` was made by [`new_state`] and is not used afterwards.
unsafe fn free_state(state: fmi2FMUstate) {
    if !state.is_null() {
        // SAFETY: the caller's contract: made by Box::into_raw in new_state, freed once.
        drop(unsafe { Box::from_raw(state as *mut Vec<u8>) });
    }
}

/// Puts `bytes` behind the importer's handle `*slot`, freeing a state it held.
///
/// # Safety
/// `*slot` is NULL or a live handle from [`new_state`].
unsafe fn store_state(slot: &mut fmi2FMUstate, bytes: Vec<u8>) {
    // SAFETY: the caller's contract on the old handle.
    unsafe { free_state(*slot) };
    *slot = new_state(bytes);
}
