//! The Co-Simulation functions (do step, status queries, input derivatives)
//! and the Model Exchange functions, which answer fmi2Error.

use std::ffi::{c_int, c_void};

use crate::instance::error;
use crate::status::Status;
use crate::{fmi2Boolean, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2String, fmi2ValueReference, out, with};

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
