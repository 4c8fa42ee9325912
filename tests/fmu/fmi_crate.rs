//! A second, independent importer: the `fmi` crate (rust-fmi) loads every
//! FMU from its zip, instantiates it for Co-Simulation, initialises it from
//! a disturbed state and steps it, and saves and serialises its state; its
//! FMI 3.0 importer runs the FMI 3.0 twins to the same bits.

use crate::support::fmi as common;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model, GetSet};
use fmi::traits::{FmiImport, FmiStatus};

/// The FMI 2.0 and 3.0 FMUs of a model stepped by rust-fmi from the same
/// disturbed state: the same state, bit for bit, after every one of 200 steps
/// of 1 ms; FMI 3.0's `time` follows the steps.
///
/// Only the models without currents or temperatures: fmi-schema 0.8 (which
/// rust-fmi 0.8 parses with) spells FMI 3.0's BaseUnit attributes `A` and `K`
/// as `a` and `k` and refuses the schema's spelling ("unknown field "A" in
/// element "BaseUnit""); fmpy and fmutool, which validate against the XSD,
/// read those FMUs (fmpy-checks/test_fmi3.py).
#[test]
fn rust_fmi_runs_the_fmi3_twins_to_the_same_bits() {
    for id in ["car_body", "rail_step"] {
        let import3: Fmi3Import = fmi::import::from_path(common::fmu3_dir().join(format!("{id}.fmu")))
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        let md3 = import3.model_description();
        assert_eq!(md3.fmi_version, "3.0");
        let import2: Fmi2Import = fmi::import::from_path(common::fmu_dir().join(format!("{id}.fmu"))).unwrap();
        let md2 = import2.model_description();
        let state = md2
            .model_variables
            .variables
            .iter()
            .find(|v| v.description.as_deref().is_some_and(|d| d.starts_with("state:")))
            .unwrap();
        let vr = state.value_reference;
        let vr_time = md3.model_variables.find_by_name("time").unwrap().value_reference();

        let mut two = import2.instantiate_cs("rust-fmi 2", false, true).unwrap();
        two.setup_experiment(None, 0.0, None).unwrap();
        two.enter_initialization_mode().unwrap();
        let mut x0 = [0.0];
        two.get_real(&[vr], &mut x0).unwrap();
        let disturbed = x0[0] + if x0[0] == 0.0 { 1e-4 } else { 0.01 * x0[0] };
        two.set_real(&[vr], &[disturbed]).unwrap();
        two.exit_initialization_mode().unwrap();

        let mut three = import3.instantiate_cs("rust-fmi 3", false, true, false, false, &[]).unwrap();
        three.enter_initialization_mode(None, 0.0, None).unwrap();
        three.set_float64(&[vr], &[disturbed]).unwrap();
        three.exit_initialization_mode().unwrap();
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            two.do_step(t, 1e-3, true).unwrap();
            three.do_step(t, 1e-3, true, &mut event, &mut terminate, &mut early, &mut last).unwrap();
            assert!(!event && !terminate && !early && (last - (t + 1e-3)).abs() < 1e-12, "{id}: step {k}: {last}");
            let (mut a, mut b, mut now) = ([0.0], [0.0], [0.0]);
            two.get_real(&[vr], &mut a).unwrap();
            three.get_float64(&[vr], &mut b).unwrap();
            three.get_float64(&[vr_time], &mut now).unwrap();
            assert_eq!(a[0].to_bits(), b[0].to_bits(), "{id}: step {k}");
            assert_eq!(now[0], last, "{id}: time");
        }
        let mut end = [0.0];
        two.get_real(&[vr], &mut end).unwrap();
        assert!(end[0] != disturbed, "{id}: the state moved");
        three.terminate().unwrap();
    }
}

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
