//! `maglev-fmu`: the FMI 2.0 Co-Simulation C ABI over every generated model.
//!
//! One shared library serves all models: `fmi2Instantiate` picks the model
//! by its GUID, so the same binary is packaged as
//! `binaries/linux64/<modelIdentifier>.so` in every FMU (`maglev fmu build`),
//! and the same source built for Windows as `binaries/win64/<modelIdentifier>.dll`
//! (`scripts/build-win64`). Nothing here depends on the platform but the
//! decoding of resource URIs ([`uri`]); serialised states are little-endian
//! with fixed-width fields, so a state saved on one platform restores on the other.
//! Every exported function checks its pointers, catches panics and reports
//! errors through the importer's logger; Model Exchange functions return
//! fmi2Error.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

pub mod instance;
pub mod status;
pub mod uri;

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use instance::{error, Instance, Message, Outcome};
use maglev::dynamics::model::Model;
use maglev::fmi::LogCategory;
use status::{LogFilter, Status};
use uri::resource_path;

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

/// The largest serialised FMU state this library writes or reads (1 GiB).
pub const MAX_STATE_BYTES: usize = 1 << 30;

/// What `fmi2Component` points to.
struct Component {
    name: CString,
    callbacks: fmi2CallbackFunctions,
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
        log_to(&self.callbacks, &self.name, status, category, text);
    }

    fn finish(&mut self, what: &str, r: Outcome) -> fmi2Status {
        if self.logging_on && self.enabled.is_on(LogCategory::Calls) {
            self.log(Status::Ok, LogCategory::Calls, what);
        }
        match r {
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
fn log_to(callbacks: &fmi2CallbackFunctions, instance: &CStr, status: Status, category: LogCategory, text: &str) {
    let Some(logger) = callbacks.logger else { return };
    let cat = CString::new(category.name()).unwrap_or_default();
    let msg = CString::new(text.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's logger (FMI 2.0, sec. 2.1.5), called with a "%s" format and one
    // NUL-terminated string argument; every pointer lives until the call returns.
    unsafe {
        logger(
            callbacks.componentEnvironment,
            instance.as_ptr(),
            status.code(),
            cat.as_ptr(),
            c"%s".as_ptr(),
            msg.as_ptr(),
        )
    };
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

// ---------------------------------------------------------------- common

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: c_int,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the importer's struct is copied before anything else runs.
    let callbacks = unsafe { *functions };
    // SAFETY: importer strings are NULL or NUL-terminated (FMI 2.0, sec. 2.1.5).
    let (name, guid, resources) = unsafe { (string(instanceName), string(fmuGUID), string(fmuResourceLocation)) };
    let made = quietly(|| instantiate(&callbacks, name, fmuType, guid, resources, loggingOn != 0));
    match made {
        Ok(Ok(comp)) => Box::into_raw(comp) as fmi2Component,
        Ok(Err(msg)) => {
            log_to(
                &callbacks,
                &CString::new(name.unwrap_or("")).unwrap_or_default(),
                Status::Error,
                LogCategory::StatusError,
                &msg,
            );
            std::ptr::null_mut()
        }
        Err(_) => std::ptr::null_mut(),
    }
}

/// A new component, or the message saying why not.
fn instantiate(
    callbacks: &fmi2CallbackFunctions,
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&str>,
    resources: Option<&str>,
    logging_on: bool,
) -> Result<Box<Component>, String> {
    let name = name.filter(|n| !n.is_empty()).ok_or("fmi2Instantiate: instanceName is NULL or empty")?;
    if fmu_type != FMI2_COSIMULATION {
        return Err(format!("fmi2Instantiate: fmuType {fmu_type} requested; this FMU supports Co-Simulation (1) only"));
    }
    let guid = guid.ok_or("fmi2Instantiate: fmuGUID is NULL")?;
    let resources = match resources {
        Some(loc) => match resource_path(loc) {
            Ok(p) if p.is_dir() => Some(p),
            Ok(p) => {
                return Err(format!(
                    "fmi2Instantiate: resourceLocation {loc} decodes to {}, which is not a directory",
                    p.display()
                ))
            }
            Err(e) => return Err(format!("fmi2Instantiate: {e}")),
        },
        None => None,
    };
    let model = match maglev::dynamics::models::ALL.iter().copied().find(|m| m.info().guid == guid) {
        Some(m) => m,
        None => model_from_resources(resources.as_deref(), guid)?,
    };
    Ok(Box::new(Component {
        name: CString::new(name).unwrap_or_default(),
        callbacks: *callbacks,
        logging_on,
        enabled: LogFilter::default_on(),
        inst: Instance::new(model),
    }))
}

/// A model file in the FMU's `resources/` whose model has the GUID (an FMU
/// built from a user's model file, evaluated at run time).
fn model_from_resources(resources: Option<&std::path::Path>, guid: &str) -> Result<&'static dyn Model, String> {
    let wrong = |why: String| {
        format!("fmi2Instantiate: wrong GUID {guid}: it matches no model of this binary and {why} (rebuild the FMU with `maglev fmu build`)")
    };
    let dir = resources.ok_or_else(|| wrong("no resourceLocation was given".into()))?;
    let files = std::fs::read_dir(dir).map_err(|e| wrong(format!("resources/ cannot be read ({e})")))?;
    let mut tried = Vec::new();
    for entry in files.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|x| x == "toml") {
            match maglev::dynamics::runtime::load(&path) {
                Ok(models) => {
                    if let Some(m) = models.into_iter().find(|m| m.info().guid == guid) {
                        return Ok(m);
                    }
                    tried.push(format!("{} (other GUIDs)", path.display()));
                }
                Err(e) => tried.push(format!("{} ({e})", path.display())),
            }
        }
    }
    Err(wrong(if tried.is_empty() {
        "resources/ holds no model file".into()
    } else {
        format!("none of {} has it", tried.join(", "))
    }))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: a non-null component was made by Box::into_raw in fmi2Instantiate and is freed once
    // (FMI 2.0: no call on the instance follows fmi2FreeInstance).
    let comp = unsafe { Box::from_raw(c as *mut Component) };
    let _ = quietly(move || drop(comp));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `categories` is NULL or an array of nCategories strings, each NULL or NUL-terminated.
    let names: Result<Vec<Option<&str>>, Message> = unsafe { slice(categories, nCategories, "categories") }
        .map(|cs| cs.iter().map(|&p| unsafe { string(p) }).collect());
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2SetDebugLogging", |comp| {
            let mut chosen = Vec::new();
            for name in names? {
                let name = name.ok_or_else(|| error("fmi2SetDebugLogging: a category is NULL"))?;
                chosen.push(
                    LogCategory::from_name(name)
                        .ok_or_else(|| error(format!("fmi2SetDebugLogging: unknown log category `{name}`")))?,
                );
            }
            let on = loggingOn != 0;
            comp.logging_on = on;
            if chosen.is_empty() {
                comp.enabled = LogFilter::all(on);
            } else {
                for cat in chosen {
                    comp.enabled.set(cat, on);
                }
            }
            Ok(Status::Ok)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let tolerance = (toleranceDefined != 0).then_some(tolerance);
    let stop = (stopTimeDefined != 0).then_some(stopTime);
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2SetupExperiment", |comp| comp.inst.setup_experiment(tolerance, startTime, stop)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2EnterInitializationMode", |comp| comp.inst.enter_initialization()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2ExitInitializationMode", |comp| comp.inst.exit_initialization()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2Terminate", |comp| comp.inst.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2Reset", |comp| comp.inst.reset()) }
}

/// The get functions: value references in, values out.
macro_rules! getter {
    ($name:ident, $ty:ty, |$comp:ident, $vr:ident, $out:ident| $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            // SAFETY: `vr` and `value` are NULL or arrays of nvr elements (FMI 2.0, sec. 2.1.7).
            let (vrs, outs) = unsafe {
                (
                    slice(vr, nvr, concat!(stringify!($name), ": vr")),
                    slice_mut(value, nvr, concat!(stringify!($name), ": value")),
                )
            };
            // SAFETY: `c` is NULL or a live component.
            unsafe {
                with(c, stringify!($name), |$comp| {
                    let ($vr, $out) = (vrs?, outs?);
                    $body
                })
            }
        }
    };
}

/// The set functions: value references and values in.
macro_rules! setter {
    ($name:ident, $ty:ty, |$comp:ident, $vr:ident, $val:ident| $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> fmi2Status {
            // SAFETY: `vr` and `value` are NULL or arrays of nvr elements (FMI 2.0, sec. 2.1.7).
            let (vrs, vals) = unsafe {
                (
                    slice(vr, nvr, concat!(stringify!($name), ": vr")),
                    slice(value, nvr, concat!(stringify!($name), ": value")),
                )
            };
            // SAFETY: `c` is NULL or a live component.
            unsafe {
                with(c, stringify!($name), |$comp| {
                    let ($vr, $val) = (vrs?, vals?);
                    $body
                })
            }
        }
    };
}

getter!(fmi2GetReal, fmi2Real, |comp, vr, out| comp.inst.get_real(vr, out));
getter!(fmi2GetInteger, fmi2Integer, |comp, vr, out| comp.inst.get_integer(vr, out));
getter!(fmi2GetBoolean, fmi2Boolean, |comp, vr, _out| comp.inst.no_variables("Boolean", vr));
getter!(fmi2GetString, fmi2String, |comp, vr, _out| comp.inst.no_variables("String", vr));
setter!(fmi2SetReal, fmi2Real, |comp, vr, v| comp.inst.set_real(vr, v));
setter!(fmi2SetInteger, fmi2Integer, |comp, vr, v| comp.inst.set_integer(vr, v));
setter!(fmi2SetBoolean, fmi2Boolean, |comp, vr, _v| comp.inst.no_variables("Boolean", vr));
setter!(fmi2SetString, fmi2String, |comp, vr, _v| comp.inst.no_variables("String", vr));

// ---------------------------------------------------------------- FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2GetFMUstate: FMUstate") };
    let call = |comp: &mut Component| -> Outcome {
        let slot = slot?;
        let bytes = comp.inst.save();
        // SAFETY: a non-null handle in the slot was made by this library (FMI 2.0, sec. 2.1.8).
        unsafe { store_state(slot, bytes) };
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2GetFMUstate", call) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: a non-null `state` is a live handle from fmi2GetFMUstate or fmi2DeSerializeFMUstate.
    let bytes = (!state.is_null()).then(|| unsafe { state_bytes(state) });
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2SetFMUstate", |comp| {
            let bytes = bytes.ok_or_else(|| error("fmi2SetFMUstate: FMUstate is NULL"))?;
            comp.inst.restore(bytes).map_err(|e| error(format!("fmi2SetFMUstate: {e}")))?;
            Ok(Status::Ok)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2FreeFMUstate: FMUstate") };
    let call = |_: &mut Component| -> Outcome {
        let slot = slot?;
        // SAFETY: the handle was made by this library and is not used after this call.
        unsafe { free_state(*slot) };
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2FreeFMUstate", call) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: a non-null `state` is a live handle of ours; `size` is NULL or writable.
    let (bytes, size) =
        unsafe { ((!state.is_null()).then(|| state_bytes(state)), out(size, "fmi2SerializedFMUstateSize: size")) };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2SerializedFMUstateSize", |_| {
            let bytes = bytes.ok_or_else(|| error("fmi2SerializedFMUstateSize: FMUstate or size is NULL"))?;
            *size.map_err(|_| error("fmi2SerializedFMUstateSize: FMUstate or size is NULL"))? = bytes.len();
            Ok(Status::Ok)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: a non-null `state` is a live handle of ours.
    let bytes = (!state.is_null()).then(|| unsafe { state_bytes(state) });
    // SAFETY: `serializedState` is NULL or a buffer of `size` bytes.
    let buffer = unsafe { slice_mut(serializedState as *mut u8, size, "fmi2SerializeFMUstate: serializedState") };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2SerializeFMUstate", |_| {
            let data = bytes.ok_or_else(|| error("fmi2SerializeFMUstate: FMUstate is NULL"))?;
            if size < data.len() {
                return Err(error(format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes is smaller than the state ({} bytes)",
                    data.len()
                )));
            }
            buffer?[..data.len()].copy_from_slice(data);
            Ok(Status::Ok)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // a size beyond the state format's maximum is refused before the bytes are touched
    let data = if size > MAX_STATE_BYTES {
        Err(error(format!(
            "fmi2DeSerializeFMUstate: a state of {size} bytes is beyond the format's maximum of {MAX_STATE_BYTES} bytes"
        )))
    } else {
        // SAFETY: `serializedState` is NULL or `size` readable bytes (FMI 2.0, sec. 2.1.8).
        unsafe { slice(serializedState as *const u8, size, "fmi2DeSerializeFMUstate: serializedState") }
    };
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2DeSerializeFMUstate: FMUstate") };
    let call = |comp: &mut Component| -> Outcome {
        let slot = slot?;
        let data = data?.to_vec();
        // check before handing out: restore into a scratch instance of the same model
        let mut probe = Instance::new(comp.inst.model);
        probe.restore(&data).map_err(|e| error(format!("fmi2DeSerializeFMUstate: {e}")))?;
        // SAFETY: a non-null handle in the slot was made by this library.
        unsafe { store_state(slot, data) };
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2DeSerializeFMUstate", call) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: every pointer is NULL or an array of the given length.
    let (u, k, dk, du) = unsafe {
        (
            slice(vUnknown_ref, nUnknown, "vUnknown_ref"),
            slice(vKnown_ref, nKnown, "vKnown_ref"),
            slice(dvKnown, nKnown, "dvKnown"),
            slice_mut(dvUnknown, nUnknown, "dvUnknown"),
        )
    };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetDirectionalDerivative", |comp| {
            let (u, k, dk) = (u?, k?, dk?);
            if let Some(v) = dk.iter().find(|v| !v.is_finite()) {
                return Err(error(format!("fmi2GetDirectionalDerivative: dvKnown contains {v}")));
            }
            comp.inst.directional_derivative(u, k, dk, du?)
        })
    }
}

// ---------------------------------------------------------------- Co-Simulation

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2SetRealInputDerivatives", |_| {
            Err(error("fmi2SetRealInputDerivatives: inputs cannot be interpolated (canInterpolateInputs = false)"))
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetRealOutputDerivatives", |_| {
            Err(error(
                "fmi2GetRealOutputDerivatives: output derivatives are not provided (maxOutputDerivativeOrder = 0)",
            ))
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2DoStep", |comp| comp.inst.do_step(currentCommunicationPoint, communicationStepSize)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe { with(c, "fmi2CancelStep", |_| Err(error("fmi2CancelStep: steps are never asynchronous"))) }
}

/// fmi2StatusKind (FMI 2.0, sec. 4.2.3).
const FMI2_DO_STEP_STATUS: c_int = 0;
const FMI2_PENDING_STATUS: c_int = 1;
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: c_int, value: *mut fmi2Status) -> fmi2Status {
    // SAFETY: `value` is NULL or writable.
    let value = unsafe { out(value, "fmi2GetStatus: value") };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetStatus", |comp| {
            let value = value?;
            match s {
                FMI2_DO_STEP_STATUS => {
                    *value = comp.inst.last_step_status().code();
                    Ok(Status::Ok)
                }
                _ => Err(error(format!("fmi2GetStatus: status kind {s} has no fmi2Status value"))),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: c_int, value: *mut fmi2Real) -> fmi2Status {
    // SAFETY: `value` is NULL or writable.
    let value = unsafe { out(value, "fmi2GetRealStatus: value") };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetRealStatus", |comp| {
            let value = value?;
            match s {
                FMI2_LAST_SUCCESSFUL_TIME => {
                    *value = comp.inst.time();
                    Ok(Status::Ok)
                }
                _ => Err(error(format!(
                    "fmi2GetRealStatus: status kind {s} has no Real value (use fmi2LastSuccessfulTime = 2)"
                ))),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: c_int, _value: *mut fmi2Integer) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetIntegerStatus", |_| {
            Err(error(format!("fmi2GetIntegerStatus: status kind {s} has no Integer value")))
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: c_int, value: *mut fmi2Boolean) -> fmi2Status {
    // SAFETY: `value` is NULL or writable.
    let value = unsafe { out(value, "fmi2GetBooleanStatus: value") };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetBooleanStatus", |comp| {
            let value = value?;
            match s {
                FMI2_TERMINATED => {
                    *value = comp.inst.terminated() as fmi2Boolean;
                    Ok(Status::Ok)
                }
                _ => Err(error(format!(
                    "fmi2GetBooleanStatus: status kind {s} has no Boolean value (use fmi2Terminated = 3)"
                ))),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: c_int, value: *mut fmi2String) -> fmi2Status {
    // SAFETY: `value` is NULL or writable.
    let value = unsafe { out(value, "fmi2GetStringStatus: value") };
    // SAFETY: `c` is NULL or a live component.
    unsafe {
        with(c, "fmi2GetStringStatus", |_| {
            let value = value?;
            match s {
                FMI2_PENDING_STATUS => {
                    *value = c"no asynchronous step is pending".as_ptr();
                    Ok(Status::Ok)
                }
                _ => Err(error(format!("fmi2GetStringStatus: status kind {s} has no String value"))),
            }
        })
    }
}

// ---------------------------------------------------------------- Model Exchange (not supported)

macro_rules! model_exchange_only {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: fmi2Component $(, $arg: $ty)*) -> fmi2Status {
            $(let _ = $arg;)*
            // SAFETY: `c` is NULL or a live component.
            unsafe {
                with(c, stringify!($name), |_| {
                    Err(error(concat!(stringify!($name), ": Model Exchange is not supported; this FMU is Co-Simulation only")))
                })
            }
        }
    )*};
}

model_exchange_only! {
    fmi2EnterEventMode();
    fmi2NewDiscreteStates(info: *mut c_void);
    fmi2EnterContinuousTimeMode();
    fmi2CompletedIntegratorStep(no_set: fmi2Boolean, enter_event: *mut fmi2Boolean, terminate: *mut fmi2Boolean);
    fmi2SetTime(time: fmi2Real);
    fmi2SetContinuousStates(x: *const fmi2Real, nx: usize);
    fmi2GetDerivatives(dx: *mut fmi2Real, nx: usize);
    fmi2GetEventIndicators(ind: *mut fmi2Real, ni: usize);
    fmi2GetContinuousStates(x: *mut fmi2Real, nx: usize);
    fmi2GetNominalsOfContinuousStates(x: *mut fmi2Real, nx: usize);
}
