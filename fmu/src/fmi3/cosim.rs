//! FMI 3.0's Co-Simulation step, and the functions of the modes this FMU
//! does not have (Event Mode, Model Exchange, Scheduled Execution), which
//! answer fmi3Error with the reason.

use super::{fmi3Boolean, fmi3Float64, fmi3Instance, fmi3Status, fmi3ValueReference};
use crate::instance::{error, Outcome};
use crate::with;

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; the four out-arguments are NULL or writable (FMI 3.0,
    // sec. 4.2.1). They are written whatever the step's outcome: a discarded step reports
    // terminateSimulation = true and the time it reached.
    unsafe {
        with(instance, "fmi3DoStep", |comp| {
            let r = comp.inst.do_step(currentCommunicationPoint, communicationStepSize);
            let flags =
                [(eventHandlingNeeded, false), (terminateSimulation, comp.inst.terminated()), (earlyReturn, false)];
            for (p, v) in flags {
                if !p.is_null() {
                    *p = v as fmi3Boolean;
                }
            }
            if !lastSuccessfulTime.is_null() {
                *lastSuccessfulTime = comp.inst.time();
            }
            r
        })
    }
}

/// Functions of modes this FMU does not have: an error naming the reason.
macro_rules! not_here {
    ($($name:ident($($arg:ident: $ty:ty),*) => $why:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance $(, $arg: $ty)*) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: `instance` is NULL or live.
            unsafe { with(instance, stringify!($name), |_| -> Outcome { Err(error(concat!(stringify!($name), ": ", $why))) }) }
        }
    )*};
}

not_here! {
    fmi3EnterStepMode()
        => "this FMU has no Event Mode (hasEventMode = false): after fmi3ExitInitializationMode it is in Step Mode";
    fmi3EnterEventMode() => "this FMU has no Event Mode (hasEventMode = false)";
    fmi3EvaluateDiscreteStates() => "this FMU has no discrete states (providesEvaluateDiscreteStates = false)";
    fmi3UpdateDiscreteStates(
        discreteStatesNeedUpdate: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean,
        nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
        valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        nextEventTimeDefined: *mut fmi3Boolean,
        nextEventTime: *mut fmi3Float64
    ) => "this FMU has no Event Mode (hasEventMode = false)";
    fmi3GetOutputDerivatives(
        valueReferences: *const fmi3ValueReference,
        nValueReferences: usize,
        orders: *const i32,
        values: *mut fmi3Float64,
        nValues: usize
    ) => "output derivatives are not provided (maxOutputDerivativeOrder = 0)";
    fmi3ActivateModelPartition(clockReference: fmi3ValueReference, activationTime: fmi3Float64)
        => "Scheduled Execution is not supported; this FMU is Co-Simulation only";
    fmi3EnterContinuousTimeMode() => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3CompletedIntegratorStep(
        noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        enterEventMode: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean
    ) => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3SetTime(time: fmi3Float64) => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3SetContinuousStates(continuousStates: *const fmi3Float64, nContinuousStates: usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetContinuousStateDerivatives(derivatives: *mut fmi3Float64, nContinuousStates: usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetEventIndicators(eventIndicators: *mut fmi3Float64, nEventIndicators: usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetContinuousStates(continuousStates: *mut fmi3Float64, nContinuousStates: usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetNominalsOfContinuousStates(nominals: *mut fmi3Float64, nContinuousStates: usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetNumberOfEventIndicators(nEventIndicators: *mut usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
    fmi3GetNumberOfContinuousStates(nContinuousStates: *mut usize)
        => "Model Exchange is not supported; this FMU is Co-Simulation only";
}
