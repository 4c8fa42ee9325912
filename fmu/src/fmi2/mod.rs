//! The FMI 2.0 Co-Simulation ABI over [`crate::instance`]. This file: the
//! functions every FMI 2.0 FMU has: version, instantiation (the model
//! chosen by its GUID, or loaded from the model file in `resources/`),
//! logging, the initialisation phases, reset, the getters and setters of
//! variables, and the directional derivatives.

use std::ffi::{c_char, c_int, CString};

use maglev::fmi::{LogCategory, Version};

use crate::instance::{error, Message};
use crate::status::Status;
use crate::uri::resource_path;
pub mod cosim;
pub mod state;

use crate::{
    calls, fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2String,
    fmi2ValueReference, log_to, quietly, slice, slice_mut, string, with, Component, Logger, FMI2_COSIMULATION,
};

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
                &Logger::Fmi2(callbacks),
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
    const WHAT: &str = "fmi2Instantiate";
    if fmu_type != FMI2_COSIMULATION {
        return Err(format!("{WHAT}: fmuType {fmu_type} requested; this FMU supports Co-Simulation (1) only"));
    }
    let resources = match resources {
        Some(loc) => match resource_path(loc) {
            Ok(p) if p.is_dir() => Some(p),
            Ok(p) => {
                return Err(format!(
                    "{WHAT}: resourceLocation {loc} decodes to {}, which is not a directory",
                    p.display()
                ))
            }
            Err(e) => return Err(format!("{WHAT}: {e}")),
        },
        None => None,
    };
    let logger = Logger::Fmi2(*callbacks);
    calls::new_component(WHAT, logger, name, guid, resources.as_deref(), logging_on, Version::Fmi2)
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
            calls::set_debug_logging(comp, "fmi2SetDebugLogging", loggingOn != 0, &names?)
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
