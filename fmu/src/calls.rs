//! What the functions of both FMI versions do alike, the C already taken
//! apart by [`crate::fmi2`] and [`crate::fmi3`]: making a component, choosing
//! the log categories, and the FMU state handles. Each takes the name of the
//! function it serves (`what`), for its messages.

use std::ffi::{c_void, CString};
use std::path::Path;

use maglev::dynamics::model::Model;
use maglev::fmi::{LogCategory, Version};

use crate::instance::{error, Instance, Message, Outcome};
use crate::status::{LogFilter, Status};
use crate::{free_state, state_bytes, store_state, Component, Logger, MAX_STATE_BYTES};

/// A new component of the model with `guid` (FMI 3.0: the instantiation
/// token), built in or loaded from a model file in `resources`, or the
/// message saying why not.
pub(crate) fn new_component(
    what: &str,
    logger: Logger,
    name: Option<&str>,
    guid: Option<&str>,
    resources: Option<&Path>,
    logging_on: bool,
    version: Version,
) -> Result<Box<Component>, String> {
    let name = name.filter(|n| !n.is_empty()).ok_or_else(|| format!("{what}: instanceName is NULL or empty"))?;
    let (argument, label) = match version {
        Version::Fmi2 => ("fmuGUID", "GUID"),
        Version::Fmi3 => ("instantiationToken", "instantiation token"),
    };
    let guid = guid.ok_or_else(|| format!("{what}: {argument} is NULL"))?;
    let model = match maglev::dynamics::models::ALL.iter().copied().find(|m| m.info().guid == guid) {
        Some(m) => m,
        None => model_from_resources(what, label, resources, guid)?,
    };
    Ok(Box::new(Component {
        name: CString::new(name).unwrap_or_default(),
        logger,
        logging_on,
        enabled: LogFilter::default_on(),
        inst: Instance::new(model, version),
    }))
}

/// A model file in the FMU's `resources/` whose model has the GUID (an FMU
/// built from a user's model file, evaluated at run time).
fn model_from_resources(
    what: &str,
    label: &str,
    resources: Option<&Path>,
    guid: &str,
) -> Result<&'static dyn Model, String> {
    let wrong = |why: String| {
        format!("{what}: wrong {label} {guid}: it matches no model of this binary and {why} (rebuild the FMU with `maglev fmu build`)")
    };
    let dir = resources.ok_or_else(|| wrong("no resource location was given".into()))?;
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

/// Logging on or off for the named categories (none named: all of them).
pub(crate) fn set_debug_logging(comp: &mut Component, what: &str, on: bool, names: &[Option<&str>]) -> Outcome {
    let mut chosen = Vec::new();
    for name in names {
        let name = name.ok_or_else(|| error(format!("{what}: a category is NULL")))?;
        chosen
            .push(LogCategory::from_name(name).ok_or_else(|| error(format!("{what}: unknown log category `{name}`")))?);
    }
    comp.logging_on = on;
    if chosen.is_empty() {
        comp.enabled = LogFilter::all(on);
    } else {
        for cat in chosen {
            comp.enabled.set(cat, on);
        }
    }
    Ok(Status::Ok)
}

/// Saves the instance behind the importer's handle `slot` (a new handle, or
/// the one it passes back to be overwritten).
///
/// # Safety
/// `*slot` is NULL or a live handle of this library.
pub(crate) unsafe fn get_state(comp: &mut Component, slot: Result<&mut *mut c_void, Message>) -> Outcome {
    let slot = slot?;
    let bytes = comp.inst.save();
    // SAFETY: the caller's contract on the handle.
    unsafe { store_state(slot, bytes) };
    Ok(Status::Ok)
}

/// Restores the instance from a handle.
///
/// # Safety
/// A non-null `state` is a live handle of this library.
pub(crate) unsafe fn set_state(comp: &mut Component, what: &str, state: *mut c_void) -> Outcome {
    if state.is_null() {
        return Err(error(format!("{what}: the FMU state is NULL")));
    }
    // SAFETY: the caller's contract on the handle.
    let bytes = unsafe { state_bytes(state) };
    comp.inst.restore(bytes).map_err(|e| error(format!("{what}: {e}")))?;
    Ok(Status::Ok)
}

/// Frees the handle in `slot` and sets it to NULL.
///
/// # Safety
/// `*slot` is NULL or a live handle of this library, not used afterwards.
pub(crate) unsafe fn free_state_in(slot: Result<&mut *mut c_void, Message>) -> Outcome {
    let slot = slot?;
    // SAFETY: the caller's contract on the handle.
    unsafe { free_state(*slot) };
    *slot = std::ptr::null_mut();
    Ok(Status::Ok)
}

/// The size of a state's serialisation.
///
/// # Safety
/// A non-null `state` is a live handle of this library.
pub(crate) unsafe fn serialized_size(what: &str, state: *mut c_void, size: Result<&mut usize, Message>) -> Outcome {
    if state.is_null() {
        return Err(error(format!("{what}: the FMU state is NULL")));
    }
    // SAFETY: the caller's contract on the handle.
    *size.map_err(|_| error(format!("{what}: size is NULL")))? = unsafe { state_bytes(state) }.len();
    Ok(Status::Ok)
}

/// A state's serialisation into the importer's buffer of `size` bytes.
///
/// # Safety
/// A non-null `state` is a live handle of this library.
pub(crate) unsafe fn serialize(
    what: &str,
    state: *mut c_void,
    buffer: Result<&mut [u8], Message>,
    size: usize,
) -> Outcome {
    if state.is_null() {
        return Err(error(format!("{what}: the FMU state is NULL")));
    }
    // SAFETY: the caller's contract on the handle.
    let data = unsafe { state_bytes(state) };
    if size < data.len() {
        return Err(error(format!("{what}: buffer of {size} bytes is smaller than the state ({} bytes)", data.len())));
    }
    buffer?[..data.len()].copy_from_slice(data);
    Ok(Status::Ok)
}

/// A new handle holding serialised bytes, checked by restoring them into a
/// scratch instance of the same model first.
///
/// # Safety
/// `*slot` is NULL or a live handle of this library.
pub(crate) unsafe fn deserialize(
    comp: &mut Component,
    what: &str,
    data: Result<&[u8], Message>,
    slot: Result<&mut *mut c_void, Message>,
) -> Outcome {
    let slot = slot?;
    let data = data?.to_vec();
    let mut probe = Instance::new(comp.inst.model, comp.inst.version);
    probe.restore(&data).map_err(|e| error(format!("{what}: {e}")))?;
    // SAFETY: the caller's contract on the handle.
    unsafe { store_state(slot, data) };
    Ok(Status::Ok)
}

/// The refusal of a state larger than the format allows, before its bytes are touched.
pub(crate) fn too_large(what: &str, size: usize) -> Option<Message> {
    (size > MAX_STATE_BYTES).then(|| {
        error(format!("{what}: a state of {size} bytes is beyond the format's maximum of {MAX_STATE_BYTES} bytes"))
    })
}
