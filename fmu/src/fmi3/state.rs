//! The FMI 3.0 FMU state: the same handles and the same sealed,
//! platform-independent bytes as FMI 2.0's (the bodies in [`crate::calls`]).

use super::{fmi3Byte, fmi3FMUState, fmi3Instance, fmi3Status};
use crate::{calls, out, slice, slice_mut, with};

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: `FMUState` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(FMUState, "fmi3GetFMUState: FMUState") };
    // SAFETY: `instance` is NULL or live; a handle in the slot is ours (FMI 3.0, sec. 2.2.7).
    unsafe { with(instance, "fmi3GetFMUState", |comp| calls::get_state(comp, slot)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; a non-null `FMUState` is a live handle of ours.
    unsafe { with(instance, "fmi3SetFMUState", |comp| calls::set_state(comp, "fmi3SetFMUState", FMUState)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: `FMUState` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(FMUState, "fmi3FreeFMUState: FMUState") };
    // SAFETY: `instance` is NULL or live; the handle is not used after this call.
    unsafe { with(instance, "fmi3FreeFMUState", |_| calls::free_state_in(slot)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    const WHAT: &str = "fmi3SerializedFMUStateSize";
    // SAFETY: `size` is NULL or writable.
    let size = unsafe { out(size, "fmi3SerializedFMUStateSize: size") };
    // SAFETY: `instance` is NULL or live; a non-null `FMUState` is a live handle of ours.
    unsafe { with(instance, WHAT, |_| calls::serialized_size(WHAT, FMUState, size)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    const WHAT: &str = "fmi3SerializeFMUState";
    // SAFETY: `serializedState` is NULL or a buffer of `size` bytes.
    let buffer = unsafe { slice_mut(serializedState, size, "fmi3SerializeFMUState: serializedState") };
    // SAFETY: `instance` is NULL or live; a non-null `FMUState` is a live handle of ours.
    unsafe { with(instance, WHAT, |_| calls::serialize(WHAT, FMUState, buffer, size)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    const WHAT: &str = "fmi3DeserializeFMUState";
    // a size beyond the state format's maximum is refused before the bytes are touched
    let data = match calls::too_large(WHAT, size) {
        Some(refused) => Err(refused),
        // SAFETY: `serializedState` is NULL or `size` readable bytes (FMI 3.0, sec. 2.2.7).
        None => unsafe { slice(serializedState, size, "fmi3DeserializeFMUState: serializedState") },
    };
    // SAFETY: `FMUState` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(FMUState, "fmi3DeserializeFMUState: FMUState") };
    // SAFETY: `instance` is NULL or live; a handle in the slot is ours.
    unsafe { with(instance, WHAT, |comp| calls::deserialize(comp, WHAT, data, slot)) }
}
