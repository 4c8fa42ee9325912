//! The FMI 2.0 FMU state: get, set and free a copy of an instance's state,
//! and its serialisation into the platform-independent bytes of
//! `instance::state` (the bodies in [`crate::calls`]).

use crate::{calls, fmi2Byte, fmi2Component, fmi2FMUstate, fmi2Status, out, slice, slice_mut, with};

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2GetFMUstate: FMUstate") };
    // SAFETY: `c` is NULL or a live component; a handle in the slot is ours (FMI 2.0, sec. 2.1.8).
    unsafe { with(c, "fmi2GetFMUstate", |comp| calls::get_state(comp, slot)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is NULL or a live component; a non-null `state` is a live handle of ours.
    unsafe { with(c, "fmi2SetFMUstate", |comp| calls::set_state(comp, "fmi2SetFMUstate", state)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2FreeFMUstate: FMUstate") };
    // SAFETY: `c` is NULL or a live component; the handle is not used after this call.
    unsafe { with(c, "fmi2FreeFMUstate", |_| calls::free_state_in(slot)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const WHAT: &str = "fmi2SerializedFMUstateSize";
    // SAFETY: `size` is NULL or writable.
    let size = unsafe { out(size, "fmi2SerializedFMUstateSize: size") };
    // SAFETY: `c` is NULL or a live component; a non-null `state` is a live handle of ours.
    unsafe { with(c, WHAT, |_| calls::serialized_size(WHAT, state, size)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const WHAT: &str = "fmi2SerializeFMUstate";
    // SAFETY: `serializedState` is NULL or a buffer of `size` bytes.
    let buffer = unsafe { slice_mut(serializedState as *mut u8, size, "fmi2SerializeFMUstate: serializedState") };
    // SAFETY: `c` is NULL or a live component; a non-null `state` is a live handle of ours.
    unsafe { with(c, WHAT, |_| calls::serialize(WHAT, state, buffer, size)) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const WHAT: &str = "fmi2DeSerializeFMUstate";
    // a size beyond the state format's maximum is refused before the bytes are touched
    let data = match calls::too_large(WHAT, size) {
        Some(refused) => Err(refused),
        // SAFETY: `serializedState` is NULL or `size` readable bytes (FMI 2.0, sec. 2.1.8).
        None => unsafe { slice(serializedState as *const u8, size, "fmi2DeSerializeFMUstate: serializedState") },
    };
    // SAFETY: `state` is NULL or points to the importer's handle (NULL or one of ours).
    let slot = unsafe { out(state, "fmi2DeSerializeFMUstate: FMUstate") };
    // SAFETY: `c` is NULL or a live component; a handle in the slot is ours.
    unsafe { with(c, WHAT, |comp| calls::deserialize(comp, WHAT, data, slot)) }
}
