//! The functions every FMI 2.0 FMU has: version, instantiation (the model
//! chosen by its GUID, or loaded from the model file in `resources/`),
//! logging, the initialisation phases, reset, the getters and setters of
//! variables, and the directional derivatives.

use std::ffi::{c_char, c_int, CString};

use maglev::dynamics::model::Model;
use maglev::fmi::LogCategory;

use crate::instance::{error, Instance, Message};
use crate::status::{LogFilter, Status};
use crate::uri::resource_path;
use crate::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2String,
    fmi2ValueReference, log_to, quietly, slice, slice_mut, string, with, Component, FMI2_COSIMULATION,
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
