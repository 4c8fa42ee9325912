//! The generated models: one module per file in `models/`, one type per
//! variant, all implementing [`Model`](crate::dynamics::model::Model).

include!(concat!(env!("OUT_DIR"), "/models.rs"));

use crate::dynamics::model::Model;

/// Finds a model by name and variant (`None`: the model's first variant).
pub fn find(name: &str, variant: Option<&str>) -> Option<&'static dyn Model> {
    ALL.iter().copied().find(|m| m.info().name == name && variant.is_none_or(|v| m.info().variant == v))
}

/// The model file a built-in model was generated from: its path in the
/// repository (`models/NAME.toml`) and its text.
pub fn file_of(name: &str) -> Option<(&'static str, &'static str)> {
    FILES.iter().find(|f| f.0 == name).map(|f| (f.1, f.2))
}

/// Every model name with its variants, for messages.
pub fn catalogue() -> String {
    ALL.iter().map(|m| m.info().full_name()).collect::<Vec<_>>().join(", ")
}
