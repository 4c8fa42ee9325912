//! `maglev-fmu`: the FMI 2.0 Co-Simulation C ABI over every generated model.
//!
//! One shared library serves all models: `fmi2Instantiate` picks the model
//! by its GUID, so the same binary is packaged as
//! `binaries/linux64/<modelIdentifier>.so` in every FMU (`maglev fmu build`).
//! Every exported function checks its pointers, catches panics and reports
//! errors through the importer's logger; Model Exchange functions return
//! fmi2Error.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

pub mod instance;

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use instance::{error, Instance, Message, Outcome, ERROR, FATAL, OK};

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

/// What `fmi2Component` points to.
struct Component {
    name: CString,
    callbacks: fmi2CallbackFunctions,
    logging_on: bool,
    /// Categories enabled by fmi2SetDebugLogging (index into LOG_CATEGORIES).
    enabled: [bool; 5],
    inst: Instance,
}

fn category_index(name: &str) -> Option<usize> {
    maglev::fmi::description::LOG_CATEGORIES.iter().position(|(n, _)| *n == name)
}

impl Component {
    fn log(&self, status: i32, category: &str, text: &str) {
        let always = status >= instance::WARNING && status != OK;
        let enabled = category_index(category).map(|i| self.enabled[i]).unwrap_or(false);
        if !(always || (self.logging_on && enabled)) {
            return;
        }
        if let Some(logger) = self.callbacks.logger {
            let cat = CString::new(category).unwrap_or_default();
            let msg = CString::new(text.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the importer's logger, called with a "%s" format and one string argument.
            unsafe {
                logger(
                    self.callbacks.componentEnvironment,
                    self.name.as_ptr(),
                    status,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
    }

    fn finish(&mut self, what: &str, r: Outcome) -> fmi2Status {
        if self.logging_on && self.enabled[4] {
            self.log(OK, "logCalls", what);
        }
        match r {
            Ok(s) => s,
            Err(m) => {
                self.log(m.status, m.category, &m.text);
                m.status
            }
        }
    }
}

/// Runs `f` on a live component, catching panics.
unsafe fn with(c: fmi2Component, what: &str, f: impl FnOnce(&mut Component) -> Outcome) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: non-null components come from fmi2Instantiate and live until fmi2FreeInstance.
    let comp = unsafe { &mut *(c as *mut Component) };
    match catch_unwind(AssertUnwindSafe(|| f(&mut *comp))) {
        Ok(r) => comp.finish(what, r),
        Err(_) => {
            comp.inst.phase = instance::Phase::Error;
            comp.log(FATAL, "logStatusFatal", &format!("{what}: internal error (panic); the instance is unusable"));
            FATAL
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Message> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(error(format!("{what} is NULL")));
    }
    // SAFETY: the importer passes arrays of n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Message> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(error(format!("{what} is NULL")));
    }
    // SAFETY: the importer passes arrays of n elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn string<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: importer strings are NUL-terminated.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Decodes `file:///path`, `file:/path` and `file://localhost/path`, with percent-escapes.
pub fn resource_path(uri: &str) -> Result<std::path::PathBuf, String> {
    let rest = uri.strip_prefix("file:").ok_or_else(|| format!("resourceLocation `{uri}` is not a file: URI"))?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/').ok_or_else(|| format!("resourceLocation `{uri}` has no path"))?;
        let host = &r[..slash];
        if !host.is_empty() && host != "localhost" {
            return Err(format!("resourceLocation `{uri}` names a remote host `{host}`"));
        }
        &r[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("resourceLocation `{uri}` is not an absolute path"));
    }
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex =
                path.get(i + 1..i + 3).ok_or_else(|| format!("resourceLocation `{uri}` has a broken %-escape"))?;
            let v = u8::from_str_radix(hex, 16)
                .map_err(|_| format!("resourceLocation `{uri}` has a broken %-escape `%{hex}`"))?;
            out.push(v);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).map_err(|_| format!("resourceLocation `{uri}` is not UTF-8 after decoding"))?;
    Ok(std::path::PathBuf::from(s))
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
    let r = catch_unwind(|| unsafe {
        instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, loggingOn)
    });
    r.unwrap_or(std::ptr::null_mut())
}

unsafe fn instantiate(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resources: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the struct is copied.
    let callbacks = unsafe { *functions };
    let name = unsafe { string(instance_name) }.unwrap_or("");
    let fail = |msg: String| {
        if let Some(logger) = callbacks.logger {
            let n = CString::new(name).unwrap_or_default();
            let m = CString::new(msg).unwrap_or_default();
            // SAFETY: the importer's logger with a "%s" format.
            unsafe {
                logger(
                    callbacks.componentEnvironment,
                    n.as_ptr(),
                    ERROR,
                    c"logStatusError".as_ptr(),
                    c"%s".as_ptr(),
                    m.as_ptr(),
                )
            };
        }
        std::ptr::null_mut()
    };
    if instance_name.is_null() || name.is_empty() {
        return fail("fmi2Instantiate: instanceName is NULL or empty".into());
    }
    if fmu_type != FMI2_COSIMULATION {
        return fail(format!(
            "fmi2Instantiate: fmuType {fmu_type} requested; this FMU supports Co-Simulation (1) only"
        ));
    }
    let Some(guid) = (unsafe { string(guid) }) else {
        return fail("fmi2Instantiate: fmuGUID is NULL".into());
    };
    let Some(model) = maglev::dynamics::models::ALL.iter().copied().find(|m| m.info().guid == guid) else {
        return fail(format!("fmi2Instantiate: wrong GUID {guid}: it matches no model of this binary (rebuild the FMU with `maglev fmu build`)"));
    };
    if let Some(loc) = unsafe { string(resources) } {
        match resource_path(loc) {
            Ok(p) if p.is_dir() => {}
            Ok(p) => {
                return fail(format!(
                    "fmi2Instantiate: resourceLocation {loc} decodes to {}, which is not a directory",
                    p.display()
                ))
            }
            Err(e) => return fail(format!("fmi2Instantiate: {e}")),
        }
    }
    let comp = Box::new(Component {
        name: CString::new(name).unwrap_or_default(),
        callbacks,
        logging_on: logging_on != 0,
        enabled: [true; 5],
        inst: Instance::new(model),
    });
    Box::into_raw(comp) as fmi2Component
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: created by Box::into_raw in fmi2Instantiate.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    });
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetDebugLogging", |comp| {
            let cats = slice(categories, nCategories, "categories")?;
            let mut idx = Vec::new();
            for &p in cats {
                let name = string(p).ok_or_else(|| error("fmi2SetDebugLogging: a category is NULL"))?;
                idx.push(
                    category_index(name)
                        .ok_or_else(|| error(format!("fmi2SetDebugLogging: unknown log category `{name}`")))?,
                );
            }
            comp.logging_on = loggingOn != 0;
            if idx.is_empty() {
                comp.enabled = [loggingOn != 0; 5];
            } else {
                for i in idx {
                    comp.enabled[i] = loggingOn != 0;
                }
            }
            Ok(OK)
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
    unsafe {
        with(c, "fmi2SetupExperiment", |comp| {
            comp.inst.setup_experiment(
                (toleranceDefined != 0).then_some(tolerance),
                startTime,
                (stopTimeDefined != 0).then_some(stopTime),
            )
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { with(c, "fmi2EnterInitializationMode", |comp| comp.inst.enter_initialization()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { with(c, "fmi2ExitInitializationMode", |comp| comp.inst.exit_initialization()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { with(c, "fmi2Terminate", |comp| comp.inst.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { with(c, "fmi2Reset", |comp| comp.inst.reset()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetReal", |comp| {
            let vr = slice(vr, nvr, "fmi2GetReal: vr")?;
            let out = slice_mut(value, nvr, "fmi2GetReal: value")?;
            comp.inst.get_real(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetInteger", |comp| {
            let vr = slice(vr, nvr, "fmi2GetInteger: vr")?;
            let out = slice_mut(value, nvr, "fmi2GetInteger: value")?;
            comp.inst.get_integer(vr, out)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetBoolean", |comp| {
            let vr = slice(vr, nvr, "fmi2GetBoolean: vr")?;
            slice_mut(value, nvr, "fmi2GetBoolean: value")?;
            comp.inst.no_variables("Boolean", vr)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetString", |comp| {
            let vr = slice(vr, nvr, "fmi2GetString: vr")?;
            slice_mut(value, nvr, "fmi2GetString: value")?;
            comp.inst.no_variables("String", vr)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetReal", |comp| {
            let vr = slice(vr, nvr, "fmi2SetReal: vr")?;
            let v = slice(value, nvr, "fmi2SetReal: value")?;
            comp.inst.set_real(vr, v)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetInteger", |comp| {
            let vr = slice(vr, nvr, "fmi2SetInteger: vr")?;
            let v = slice(value, nvr, "fmi2SetInteger: value")?;
            comp.inst.set_integer(vr, v)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetBoolean", |comp| {
            let vr = slice(vr, nvr, "fmi2SetBoolean: vr")?;
            slice(value, nvr, "fmi2SetBoolean: value")?;
            comp.inst.no_variables("Boolean", vr)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetString", |comp| {
            let vr = slice(vr, nvr, "fmi2SetString: vr")?;
            slice(value, nvr, "fmi2SetString: value")?;
            comp.inst.no_variables("String", vr)
        })
    }
}

// ---------------------------------------------------------------- FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetFMUstate", |comp| {
            if state.is_null() {
                return Err(error("fmi2GetFMUstate: FMUstate is NULL"));
            }
            let bytes = Box::new(comp.inst.save());
            if !(*state).is_null() {
                // SAFETY: a state returned earlier by this function, to be overwritten.
                drop(Box::from_raw(*state as *mut Vec<u8>));
            }
            *state = Box::into_raw(bytes) as fmi2FMUstate;
            Ok(OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, "fmi2SetFMUstate", |comp| {
            if state.is_null() {
                return Err(error("fmi2SetFMUstate: FMUstate is NULL"));
            }
            // SAFETY: a state made by fmi2GetFMUstate or fmi2DeSerializeFMUstate.
            let bytes = &*(state as *const Vec<u8>);
            comp.inst.restore(bytes).map_err(|e| error(format!("fmi2SetFMUstate: {e}")))?;
            Ok(OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, "fmi2FreeFMUstate", |_| {
            if state.is_null() {
                return Err(error("fmi2FreeFMUstate: FMUstate is NULL"));
            }
            if !(*state).is_null() {
                // SAFETY: made by fmi2GetFMUstate or fmi2DeSerializeFMUstate.
                drop(Box::from_raw(*state as *mut Vec<u8>));
                *state = std::ptr::null_mut();
            }
            Ok(OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SerializedFMUstateSize", |_| {
            if state.is_null() || size.is_null() {
                return Err(error("fmi2SerializedFMUstateSize: FMUstate or size is NULL"));
            }
            *size = (*(state as *const Vec<u8>)).len();
            Ok(OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2SerializeFMUstate", |_| {
            if state.is_null() {
                return Err(error("fmi2SerializeFMUstate: FMUstate is NULL"));
            }
            let data = &*(state as *const Vec<u8>);
            if size < data.len() {
                return Err(error(format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes is smaller than the state ({} bytes)",
                    data.len()
                )));
            }
            let out = slice_mut(bytes as *mut u8, data.len(), "fmi2SerializeFMUstate: serializedState")?;
            out.copy_from_slice(data);
            Ok(OK)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with(c, "fmi2DeSerializeFMUstate", |comp| {
            if state.is_null() {
                return Err(error("fmi2DeSerializeFMUstate: FMUstate is NULL"));
            }
            let data = slice(bytes as *const u8, size, "fmi2DeSerializeFMUstate: serializedState")?.to_vec();
            // check before handing out: restore into a scratch instance of the same model
            let mut probe = Instance::new(comp.inst.model);
            probe.restore(&data).map_err(|e| error(format!("fmi2DeSerializeFMUstate: {e}")))?;
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Vec<u8>));
            }
            *state = Box::into_raw(Box::new(data)) as fmi2FMUstate;
            Ok(OK)
        })
    }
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
    unsafe {
        with(c, "fmi2GetDirectionalDerivative", |comp| {
            let u = slice(vUnknown_ref, nUnknown, "vUnknown_ref")?;
            let k = slice(vKnown_ref, nKnown, "vKnown_ref")?;
            let dk = slice(dvKnown, nKnown, "dvKnown")?;
            if let Some(v) = dk.iter().find(|v| !v.is_finite()) {
                return Err(error(format!("fmi2GetDirectionalDerivative: dvKnown contains {v}")));
            }
            let du = slice_mut(dvUnknown, nUnknown, "dvUnknown")?;
            comp.inst.directional_derivative(u, k, dk, du)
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
    unsafe { with(c, "fmi2DoStep", |comp| comp.inst.do_step(currentCommunicationPoint, communicationStepSize)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe { with(c, "fmi2CancelStep", |_| Err(error("fmi2CancelStep: steps are never asynchronous"))) }
}

const FMI2_DO_STEP_STATUS: c_int = 0;
const FMI2_PENDING_STATUS: c_int = 1;
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: c_int, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetStatus", |comp| {
            if value.is_null() {
                return Err(error("fmi2GetStatus: value is NULL"));
            }
            match s {
                FMI2_DO_STEP_STATUS => {
                    *value = comp.inst.last_step_status();
                    Ok(OK)
                }
                _ => Err(error(format!("fmi2GetStatus: status kind {s} has no fmi2Status value"))),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: c_int, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetRealStatus", |comp| {
            if value.is_null() {
                return Err(error("fmi2GetRealStatus: value is NULL"));
            }
            match s {
                FMI2_LAST_SUCCESSFUL_TIME => {
                    *value = comp.inst.time();
                    Ok(OK)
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
    unsafe {
        with(c, "fmi2GetIntegerStatus", |_| {
            Err(error(format!("fmi2GetIntegerStatus: status kind {s} has no Integer value")))
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: c_int, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        with(c, "fmi2GetBooleanStatus", |comp| {
            if value.is_null() {
                return Err(error("fmi2GetBooleanStatus: value is NULL"));
            }
            match s {
                FMI2_TERMINATED => {
                    *value = comp.inst.terminated() as fmi2Boolean;
                    Ok(OK)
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
    unsafe {
        with(c, "fmi2GetStringStatus", |_| {
            if value.is_null() {
                return Err(error("fmi2GetStringStatus: value is NULL"));
            }
            match s {
                FMI2_PENDING_STATUS => {
                    *value = c"no asynchronous step is pending".as_ptr();
                    Ok(OK)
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
            unsafe { with(c, stringify!($name), |_| Err(error(concat!(stringify!($name), ": Model Exchange is not supported; this FMU is Co-Simulation only")))) }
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

#[cfg(test)]
mod tests {
    use super::resource_path;

    #[test]
    fn resource_uris() {
        assert_eq!(resource_path("file:///tmp/a%20b/res").unwrap().to_str(), Some("/tmp/a b/res"));
        assert_eq!(resource_path("file:/tmp/x").unwrap().to_str(), Some("/tmp/x"));
        assert_eq!(resource_path("file://localhost/tmp/x").unwrap().to_str(), Some("/tmp/x"));
        assert!(resource_path("http://x/y").is_err());
        assert!(resource_path("file://server/share").is_err());
        assert!(resource_path("file:///tmp/%zz").is_err());
    }
}
