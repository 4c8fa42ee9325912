//! A second, independent importer: the `fmi` crate (rust-fmi) loads every
//! FMU from its zip, instantiates it for Co-Simulation, initialises it from
//! a disturbed state and steps it, and saves and serialises its state.

use crate::support::fmi as common;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiStatus};

#[test]
fn rust_fmi_loads_and_steps_every_fmu() {
    let ids =
        ["aero_lift_paper", "aero_lift_full", "beam_mode", "cascade_pid", "delayed_pd_paper", "delayed_pd_physical"];
    for id in ids {
        let path = common::fmu_dir().join(format!("{id}.fmu"));
        let import: Fmi2Import = fmi::import::from_path(&path).unwrap_or_else(|e| panic!("{id}: {e}"));
        let md = import.model_description();
        assert_eq!(md.fmi_version, "2.0");
        let state = md
            .model_variables
            .variables
            .iter()
            .find(|v| v.description.as_deref().is_some_and(|d| d.starts_with("state:")))
            .unwrap();
        let vr = state.value_reference;
        let mut inst = import.instantiate_cs("rust-fmi", false, true).unwrap_or_else(|e| panic!("{id}: {e}"));
        inst.setup_experiment(Some(1e-6), 0.0, Some(1.0)).unwrap();
        inst.enter_initialization_mode().unwrap();
        let mut x0 = [0.0];
        inst.get_real(&[vr], &mut x0).unwrap();
        let disturbed = x0[0] + if x0[0] == 0.0 { 1e-4 } else { 0.01 * x0[0] };
        inst.set_real(&[vr], &[disturbed]).unwrap();
        inst.exit_initialization_mode().unwrap();
        let mut first = [0.0];
        inst.get_real(&[vr], &mut first).unwrap();
        assert_eq!(first[0], disturbed, "{id}: the state starts where it was set");
        let saved = inst.get_fmu_state().unwrap();
        let bytes = inst.serialize_fmu_state(&saved).unwrap();
        assert!(!bytes.is_empty());
        for k in 0..100 {
            inst.do_step(k as f64 * 1e-3, 1e-3, true).unwrap_or_else(|e| panic!("{id}: step {k}: {e:?}"));
        }
        let mut after = [0.0];
        inst.get_real(&[vr], &mut after).unwrap();
        assert!(after[0].is_finite() && after[0] != disturbed, "{id}: the state moved ({disturbed} -> {})", after[0]);
        // back to the saved state: the first step is repeated exactly
        inst.set_fmu_state(&saved).ok().unwrap();
        inst.do_step(0.0, 1e-3, true).unwrap();
        let mut a = [0.0];
        inst.get_real(&[vr], &mut a).unwrap();
        let restored = inst.deserialize_fmu_state(&bytes).unwrap();
        inst.set_fmu_state(&restored).ok().unwrap();
        inst.do_step(0.0, 1e-3, true).unwrap();
        let mut b = [0.0];
        inst.get_real(&[vr], &mut b).unwrap();
        assert_eq!(a[0].to_bits(), b[0].to_bits(), "{id}");
        inst.terminate().unwrap();
    }
}
