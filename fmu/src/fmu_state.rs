//! The FMU state: get, set and free a copy of an instance's state, and its
//! serialisation into the platform-independent bytes of
//! `instance::state`.

use crate::instance::{error, Instance, Outcome};
use crate::status::Status;
use crate::{
    fmi2Byte, fmi2Component, fmi2FMUstate, fmi2Status, free_state, out, slice, slice_mut, state_bytes, store_state,
    with, Component, MAX_STATE_BYTES,
};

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
