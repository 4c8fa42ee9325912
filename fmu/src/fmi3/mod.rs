//! The FMI 3.0 Co-Simulation ABI over [`crate::instance`], the same state
//! machine as FMI 2.0's. This file: instantiation (by the instantiation
//! token, the resource path native as FMI 3.0 passes it), logging, the
//! initialisation (whose arguments are FMI 2.0's fmi2SetupExperiment),
//! reset, the Float64 and Int32 getters and setters, the directional
//! derivatives, and the types this FMU has no variables of.
//!
//! FMI 3.0's Boolean is C's `bool`; it is read here as a byte (`u8`, the
//! same ABI), so that a value other than 0 or 1 from an importer is `true`
//! rather than undefined behaviour.

pub mod cosim;
pub mod state;

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::Path;

use maglev::fmi::{LogCategory, Version};

use crate::instance::{error, Message, Outcome};
use crate::status::Status;
use crate::{calls, fmi3LogMessageCallback, log_to, quietly, slice, slice_mut, string, with, Logger};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float64 = f64;
pub type fmi3Int32 = i32;
/// C's `bool`, read as a byte.
pub type fmi3Boolean = u8;
pub type fmi3String = *const c_char;
pub type fmi3Byte = u8;
pub type fmi3Status = c_int;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// Logs a refused instantiation through the importer's logger and answers NULL.
fn refused(logger: &Logger, name: Option<&str>, text: &str) -> fmi3Instance {
    log_to(
        logger,
        &CString::new(name.unwrap_or("")).unwrap_or_default(),
        Status::Error,
        LogCategory::StatusError,
        text,
    );
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: *const c_void,
) -> fmi3Instance {
    const WHAT: &str = "fmi3InstantiateCoSimulation";
    let logger = Logger::Fmi3 { environment: instanceEnvironment, log: logMessage };
    // SAFETY: importer strings are NULL or NUL-terminated (FMI 3.0, sec. 2.2.3).
    let (name, token, resources) = unsafe { (string(instanceName), string(instantiationToken), string(resourcePath)) };
    if eventModeUsed != 0 {
        return refused(
            &logger,
            name,
            &format!("{WHAT}: eventModeUsed = true, but this FMU has no Event Mode (hasEventMode = false)"),
        );
    }
    if nRequiredIntermediateVariables > 0 {
        return refused(
            &logger,
            name,
            &format!(
                "{WHAT}: {nRequiredIntermediateVariables} intermediate variables required, but this FMU provides no intermediate updates (providesIntermediateUpdate = false)"
            ),
        );
    }
    if let Some(dir) = resources.filter(|r| !r.is_empty()) {
        if !Path::new(dir).is_dir() {
            return refused(&logger, name, &format!("{WHAT}: resourcePath {dir} is not a directory"));
        }
    }
    let dir = resources.filter(|r| !r.is_empty()).map(Path::new);
    let made = quietly(|| calls::new_component(WHAT, logger, name, token, dir, loggingOn != 0, Version::Fmi3));
    match made {
        Ok(Ok(comp)) => Box::into_raw(comp) as fmi3Instance,
        Ok(Err(msg)) => refused(&logger, name, &msg),
        Err(_) => refused(&logger, name, &format!("{WHAT}: internal error (panic)")),
    }
}

/// The interface types this FMU does not implement: NULL, with the reason logged.
macro_rules! not_instantiated {
    ($name:ident, $kind:literal, $($arg:ident: $ty:ty),*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instanceName: fmi3String,
            _instantiationToken: fmi3String,
            _resourcePath: fmi3String,
            _visible: fmi3Boolean,
            _loggingOn: fmi3Boolean,
            instanceEnvironment: fmi3InstanceEnvironment,
            logMessage: fmi3LogMessageCallback,
            $($arg: $ty),*
        ) -> fmi3Instance {
            $(let _ = $arg;)*
            let logger = Logger::Fmi3 { environment: instanceEnvironment, log: logMessage };
            // SAFETY: importer strings are NULL or NUL-terminated.
            let name = unsafe { string(instanceName) };
            refused(&logger, name, concat!(stringify!($name), ": ", $kind, " is not supported; this FMU is Co-Simulation only"))
        }
    };
}

not_instantiated!(fmi3InstantiateModelExchange, "Model Exchange",);
not_instantiated!(
    fmi3InstantiateScheduledExecution,
    "Scheduled Execution",
    clockUpdate: *const c_void,
    lockPreemption: *const c_void,
    unlockPreemption: *const c_void
);

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: NULL or a live instance, freed once (FMI 3.0: no call follows fmi3FreeInstance).
    unsafe { crate::fmi2::fmi2FreeInstance(instance) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `categories` is NULL or an array of nCategories strings, each NULL or NUL-terminated.
    let names: Result<Vec<Option<&str>>, Message> = unsafe { slice(categories, nCategories, "categories") }
        .map(|cs| cs.iter().map(|&p| unsafe { string(p) }).collect());
    // SAFETY: `instance` is NULL or live.
    unsafe {
        with(instance, "fmi3SetDebugLogging", |comp| {
            calls::set_debug_logging(comp, "fmi3SetDebugLogging", loggingOn != 0, &names?)
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    let tolerance = (toleranceDefined != 0).then_some(tolerance);
    let stop = (stopTimeDefined != 0).then_some(stopTime);
    // SAFETY: `instance` is NULL or live.
    unsafe {
        with(instance, "fmi3EnterInitializationMode", |comp| {
            comp.inst.setup_experiment(tolerance, startTime, stop)?;
            comp.inst.enter_initialization()
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: `instance` is NULL or live.
    unsafe { with(instance, "fmi3ExitInitializationMode", |comp| comp.inst.exit_initialization()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: `instance` is NULL or live.
    unsafe { with(instance, "fmi3Terminate", |comp| comp.inst.terminate()) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: `instance` is NULL or live.
    unsafe { with(instance, "fmi3Reset", |comp| comp.inst.reset()) }
}

/// FMI 3.0's getters and setters pass the number of values beside the
/// number of value references (arrays have several values); every variable
/// here is a scalar, so the two must agree.
fn scalars(what: &str, n_vr: usize, n_values: usize) -> Result<(), Message> {
    if n_vr == n_values {
        Ok(())
    } else {
        Err(error(format!(
            "{what}: {n_vr} value references but nValues = {n_values}; every variable of this FMU is a scalar"
        )))
    }
}

/// A getter: value references in, values out.
macro_rules! getter {
    ($name:ident, $ty:ty, |$comp:ident, $vr:ident, $out:ident| $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $ty,
            nValues: usize,
        ) -> fmi3Status {
            const WHAT: &str = stringify!($name);
            // SAFETY: both arrays are NULL or of the lengths given (FMI 3.0, sec. 2.2.6.2).
            let (vrs, outs) = unsafe {
                (
                    slice(valueReferences, nValueReferences, concat!(stringify!($name), ": valueReferences")),
                    slice_mut(values, nValues, concat!(stringify!($name), ": values")),
                )
            };
            // SAFETY: `instance` is NULL or live.
            unsafe {
                with(instance, WHAT, |$comp| {
                    scalars(WHAT, nValueReferences, nValues)?;
                    let ($vr, $out) = (vrs?, outs?);
                    $body
                })
            }
        }
    };
}

/// A setter: value references and values in.
macro_rules! setter {
    ($name:ident, $ty:ty, |$comp:ident, $vr:ident, $val:ident| $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $ty,
            nValues: usize,
        ) -> fmi3Status {
            const WHAT: &str = stringify!($name);
            // SAFETY: both arrays are NULL or of the lengths given (FMI 3.0, sec. 2.2.6.2).
            let (vrs, vals) = unsafe {
                (
                    slice(valueReferences, nValueReferences, concat!(stringify!($name), ": valueReferences")),
                    slice(values, nValues, concat!(stringify!($name), ": values")),
                )
            };
            // SAFETY: `instance` is NULL or live.
            unsafe {
                with(instance, WHAT, |$comp| {
                    scalars(WHAT, nValueReferences, nValues)?;
                    let ($vr, $val) = (vrs?, vals?);
                    $body
                })
            }
        }
    };
}

getter!(fmi3GetFloat64, f64, |comp, vr, out| comp.inst.get_real(vr, out));
setter!(fmi3SetFloat64, f64, |comp, vr, v| comp.inst.set_real(vr, v));
getter!(fmi3GetInt32, i32, |comp, vr, out| comp.inst.get_integer(vr, out));
setter!(fmi3SetInt32, i32, |comp, vr, v| comp.inst.set_integer(vr, v));

/// The types this FMU has no variables of: any value reference is unknown.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $ty:ty, $kind:literal;)*) => {$(
        getter!($get, $ty, |comp, vr, _out| comp.inst.no_variables($kind, vr));
        setter!($set, $ty, |comp, vr, _v| comp.inst.no_variables($kind, vr));
    )*};
}

no_variables! {
    fmi3GetFloat32, fmi3SetFloat32, f32, "Float32";
    fmi3GetInt8, fmi3SetInt8, i8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8";
    fmi3GetInt16, fmi3SetInt16, i16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16";
    fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32";
    fmi3GetInt64, fmi3SetInt64, i64, "Int64";
    fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64";
    fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean, "Boolean";
    fmi3GetString, fmi3SetString, fmi3String, "String";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *mut usize,
    _values: *mut *const fmi3Byte,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: `valueReferences` is NULL or of the length given.
    let vrs = unsafe { slice(valueReferences, nValueReferences, "fmi3GetBinary: valueReferences") };
    // SAFETY: `instance` is NULL or live.
    unsafe { with(instance, "fmi3GetBinary", |comp| comp.inst.no_variables("Binary", vrs?)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *const usize,
    _values: *const *const fmi3Byte,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: `valueReferences` is NULL or of the length given.
    let vrs = unsafe { slice(valueReferences, nValueReferences, "fmi3SetBinary: valueReferences") };
    // SAFETY: `instance` is NULL or live.
    unsafe { with(instance, "fmi3SetBinary", |comp| comp.inst.no_variables("Binary", vrs?)) }
}

/// The clock getters and setters: this FMU has no clocks.
macro_rules! no_clocks {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            $($arg: $ty),*
        ) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: `valueReferences` is NULL or of the length given.
            let vrs = unsafe { slice(valueReferences, nValueReferences, concat!(stringify!($name), ": valueReferences")) };
            // SAFETY: `instance` is NULL or live.
            unsafe { with(instance, stringify!($name), |comp| comp.inst.no_variables("Clock", vrs?)) }
        }
    )*};
}

no_clocks! {
    fmi3GetClock(values: *mut fmi3Boolean);
    fmi3SetClock(values: *const fmi3Boolean);
    fmi3GetIntervalDecimal(intervals: *mut f64, qualifiers: *mut c_int);
    fmi3GetIntervalFraction(counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int);
    fmi3GetShiftDecimal(shifts: *mut f64);
    fmi3GetShiftFraction(counters: *mut u64, resolutions: *mut u64);
    fmi3SetIntervalDecimal(intervals: *const f64);
    fmi3SetIntervalFraction(counters: *const u64, resolutions: *const u64);
    fmi3SetShiftDecimal(shifts: *const f64);
    fmi3SetShiftFraction(counters: *const u64, resolutions: *const u64);
}

/// Functions whose capability this FMU does not declare: an error naming it.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*) => $why:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance $(, $arg: $ty)*) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: `instance` is NULL or live.
            unsafe { with(instance, stringify!($name), |_| -> Outcome { Err(error(concat!(stringify!($name), ": ", $why))) }) }
        }
    )*};
}

unsupported! {
    fmi3GetNumberOfVariableDependencies(valueReference: fmi3ValueReference, nDependencies: *mut usize)
        => "variable dependencies are not provided at run time (providesPerElementDependencies = false); the model structure in modelDescription.xml lists them";
    fmi3GetVariableDependencies(
        dependent: fmi3ValueReference,
        elementIndicesOfDependent: *mut usize,
        independents: *mut fmi3ValueReference,
        elementIndicesOfIndependents: *mut usize,
        dependencyKinds: *mut c_int,
        nDependencies: usize
    ) => "variable dependencies are not provided at run time (providesPerElementDependencies = false); the model structure in modelDescription.xml lists them";
    fmi3GetAdjointDerivative(
        unknowns: *const fmi3ValueReference,
        nUnknowns: usize,
        knowns: *const fmi3ValueReference,
        nKnowns: usize,
        seed: *const f64,
        nSeed: usize,
        sensitivity: *mut f64,
        nSensitivity: usize
    ) => "adjoint derivatives are not provided (providesAdjointDerivatives = false); use fmi3GetDirectionalDerivative";
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters to configure";
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters to configure";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    const WHAT: &str = "fmi3GetDirectionalDerivative";
    // SAFETY: every pointer is NULL or an array of the given length.
    let (u, k, dk, du) = unsafe {
        (
            slice(unknowns, nUnknowns, "unknowns"),
            slice(knowns, nKnowns, "knowns"),
            slice(seed, nSeed, "seed"),
            slice_mut(sensitivity, nSensitivity, "sensitivity"),
        )
    };
    // SAFETY: `instance` is NULL or live.
    unsafe {
        with(instance, WHAT, |comp| {
            if nSeed != nKnowns || nSensitivity != nUnknowns {
                return Err(error(format!(
                    "{WHAT}: nSeed = {nSeed} must equal nKnowns = {nKnowns} and nSensitivity = {nSensitivity} must equal nUnknowns = {nUnknowns} (every variable is a scalar)"
                )));
            }
            let (u, k, dk) = (u?, k?, dk?);
            if let Some(v) = dk.iter().find(|v| !v.is_finite()) {
                return Err(error(format!("{WHAT}: seed contains {v}")));
            }
            comp.inst.directional_derivative(u, k, dk, du?)
        })
    }
}
