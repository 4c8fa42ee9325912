//! The vehicle system of `maglev ssp build` (src/system): its parameters put
//! every component at rest at t = 0 (each model's right-hand side vanishes
//! with its inputs at the values they are connected to), the SSD says what
//! the system is, and bad requests are refused by name.

use maglev::dynamics::model::{At, Model};
use maglev::dynamics::models;
use maglev::system::ssd::system_structure;
use maglev::system::vehicle::{vehicle, Class, Options, System, VehicleError};

fn options(sets: Vec<(Option<Class>, &str, f64)>, cars: usize) -> Options {
    Options {
        magnet: models::find("beam_mode", None).unwrap(),
        body: models::find("car_body", None).unwrap(),
        track: models::find("rail_step", None).unwrap(),
        cars,
        sets: sets.into_iter().map(|(c, n, v)| (c, n.to_string(), v)).collect(),
        speed: 100.0,
        car_length: 25.0,
        stop: 3.0,
    }
}

fn value(sys: &System, comp: &str, name: &str) -> Option<f64> {
    sys.component(comp)?.values.iter().find(|(n, _)| n == name).map(|&(_, v)| v)
}

/// The parameters and inputs of a component as the model's vectors.
fn vectors(sys: &System, comp: &str) -> (&'static dyn Model, Vec<f64>, Vec<f64>) {
    let c = sys.component(comp).unwrap();
    let info = c.model.info();
    let mut p = info.default_params();
    for (n, v) in &c.values {
        if let Some(k) = info.param_index(n) {
            p[k] = *v;
        }
    }
    let mut u = info.default_inputs(&p);
    for (n, v) in &c.values {
        if let Some(k) = info.inputs.iter().position(|q| q.name == n) {
            u[k] = *v;
        }
    }
    (c.model, p, u)
}

/// Every component's right-hand side at its start state, with its inputs at
/// their bound start values, is zero: the vehicle starts at rest. And each
/// bound input equals the output it is connected to at t = 0.
#[test]
fn every_component_starts_at_rest_with_its_inputs_equal_to_their_sources() {
    let sys = vehicle(&options(vec![], 2)).unwrap();
    assert_eq!(sys.components.len(), 12);
    assert_eq!(sys.connections.len(), 40);
    at_rest(&sys);
    // the shares: 4 x (250 kg magnet + 500 kg of body) = 4 x 750 kg (Hu et al. 2020, Table 1: M = 750 kg)
    let g = 9.81;
    assert_eq!(value(&sys, "car1_magnet1", "F_ext0"), Some(2000.0 * g / 4.0));
    assert_eq!(value(&sys, "car1_magnet1", "m"), Some(250.0));
    // car 2 reaches the step 25 m / 100 m/s later; point 4 is 6 m behind point 1
    assert_eq!(value(&sys, "car2_track", "t_step"), Some(1.25));
    assert_eq!(value(&sys, "car1_track", "tau4"), Some(0.06));
}

#[test]
fn the_user_values_win_and_bad_ones_are_named() {
    let sys = vehicle(&options(vec![(Some(Class::Magnet), "kp", 4500.0), (None, "M", 2400.0), (None, "h", 0.002)], 1))
        .unwrap();
    assert_eq!(value(&sys, "car1_magnet3", "kp"), Some(4500.0));
    assert_eq!(value(&sys, "car1_magnet3", "F_ext0"), Some(2400.0 * 9.81 / 4.0));
    assert_eq!(value(&sys, "car1_body", "M"), Some(2400.0));
    assert_eq!(value(&sys, "car1_track", "h"), Some(0.002));
    let err = |sets, cars| vehicle(&options(sets, cars)).err().unwrap();
    assert!(matches!(err(vec![(None, "kq", 1.0)], 1), VehicleError::UnknownName(..)));
    assert!(err(vec![(Some(Class::Body), "kp", 1.0)], 1)
        .to_string()
        .contains("car_body lacks the parameter or input `kp`"));
    assert!(err(vec![(None, "M", 4000.0)], 1).to_string().contains("does not exceed the body's share"));
    assert!(err(vec![(None, "kp", f64::NAN)], 1).to_string().contains("not finite"));
    assert!(err(vec![(None, "gap_limit", 0.5)], 1).to_string().contains("outside its range"));
    assert!(matches!(err(vec![], 0), VehicleError::Invalid { field: "cars", .. }));
    assert_eq!(err(vec![], 0).to_string(), "cars = 0 must lie in [1, 100]");
    let mut o = options(vec![], 1);
    o.magnet = models::find("delayed_pd", None).unwrap();
    assert!(vehicle(&o).err().unwrap().to_string().contains("lacks the position output `z`"));
}

#[test]
fn the_ssd_names_every_component_connection_and_unit() {
    let sys = vehicle(&options(vec![], 1)).unwrap();
    let x = system_structure(&sys);
    for c in &sys.components {
        assert!(x.contains(&format!("<ssd:Component name=\"{}\"", c.name)), "{}", c.name);
    }
    assert_eq!(x.matches("<ssd:Connection ").count(), 20);
    assert!(x.contains(
        "<ssd:Connection startElement=\"car1_body\" startConnector=\"F3\" endElement=\"car1_magnet3\" endConnector=\"F_ext\"/>"
    ));
    assert!(x.contains("<ssc:Unit name=\"N\"><ssc:BaseUnit kg=\"1\" m=\"1\" s=\"-2\"/></ssc:Unit>"));
    assert!(x.contains("<ssv:Parameter name=\"F_ext0\"><ssv:Real value=\"4905.0\"/></ssv:Parameter>"));
}

/// Every component of `sys` at rest at t = 0 and every bound input equal to
/// the output it is connected to.
fn at_rest(sys: &System) {
    let mut outputs = std::collections::HashMap::new();
    for c in &sys.components {
        let (m, p, u) = vectors(sys, &c.name);
        let info = m.info();
        let pd = m.pd(&p);
        // at rest at the inputs' defaults, as the FMU starts
        let x = maglev::dynamics::equilibrium::equilibrium_pd(m, &pd, &info.default_inputs(&p)).unwrap();
        let xd = m.constant_history(&x);
        let mut f = vec![0.0; x.len()];
        m.rhs(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut f);
        let mut scale = vec![0.0; x.len()];
        m.rhs_scale(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut scale);
        for (k, (fk, s)) in f.iter().zip(&scale).enumerate() {
            assert!(fk.abs() <= 1e-12 * s.max(1e-300), "{}: der({}) = {fk} at the start", c.name, info.states[k].name);
        }
        let mut y = vec![0.0; info.outputs.len()];
        m.outputs(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut y);
        for (k, q) in info.states.iter().enumerate() {
            outputs.insert((c.name.clone(), q.name.to_string()), x[k]);
        }
        for (k, q) in info.outputs.iter().enumerate() {
            outputs.insert((c.name.clone(), q.name.to_string()), y[k]);
        }
    }
    for k in &sys.connections {
        let from = outputs[&k.from];
        let (_, _, u) = vectors(sys, &k.to.0);
        let info = sys.component(&k.to.0).unwrap().model.info();
        let to = u[info.inputs.iter().position(|q| q.name == k.to.1).unwrap()];
        assert!((from - to).abs() <= 1e-12 * from.abs().max(1e-12), "{:?} = {from} -> {:?} = {to}", k.from, k.to);
    }
}

/// Every built-in model with a magnet's connectors (position outputs `z`,
/// `dz`, inputs `z_h`, `dz_h`, `F_ext`, parameter `F_ext0`; docs/ssp.md)
/// carries a car at rest: cascade_pid as well as beam_mode.
#[test]
fn every_built_in_magnet_carries_a_car_at_rest() {
    let has = |m: &dyn Model, name: &str| {
        let i = m.info();
        i.state_index(name).is_some()
            || i.outputs.iter().any(|q| q.name == name)
            || i.inputs.iter().any(|q| q.name == name)
            || i.param_index(name).is_some()
    };
    let magnets: Vec<_> = models::ALL
        .iter()
        .filter(|m| ["z", "dz", "z_h", "dz_h", "F_ext", "F_ext0"].iter().all(|n| has(**m, n)))
        .collect();
    let names: Vec<&str> = magnets.iter().map(|m| m.info().name).collect();
    assert!(names.contains(&"beam_mode") && names.contains(&"cascade_pid"), "{names:?}");
    for m in magnets {
        let mut o = options(vec![(Some(Class::Magnet), "m", 150.0)], 1);
        o.magnet = *m;
        let sys = vehicle(&o).unwrap_or_else(|e| panic!("{}: {e}", m.info().name));
        at_rest(&sys);
    }
}

/// Issue 24 item 10: the builder wrote archives its own FMUs refuse (and
/// libcosim then aborts the host): a track delay beyond the integrator's
/// 100 s (speed 0.05 m/s over the 6 m between points), an absurd speed,
/// a start offset that opens the gap past its constraint, a negative or
/// zero mass. Each is refused naming the component, and every value the
/// builder writes for an accepted train is one its FMU takes: the same
/// check (`Scenario::with_values`, the delays, the start's constraints)
/// passes on each component of trains of many speeds and offsets.
#[test]
fn no_archive_is_built_that_its_fmus_would_refuse() {
    let err = |sets: Vec<(Option<Class>, &str, f64)>, speed: f64| {
        let mut o = options(sets, 2);
        o.speed = speed;
        vehicle(&o).err().map(|e| e.to_string())
    };
    for speed in [0.05, 0.01, 1e-3, 1e-300] {
        let e = err(vec![], speed).unwrap_or_else(|| panic!("speed {speed} accepted"));
        assert!(e.contains("car1_track (rail_step)") && e.contains("lies outside [1e-6, 1e2] s"), "{speed}: {e}");
    }
    for offset in [1.0, 0.05, 0.1, -1.0] {
        let e = err(vec![(Some(Class::Magnet), "start_offset.delta", offset)], 100.0)
            .unwrap_or_else(|| panic!("offset {offset} accepted"));
        assert!(e.contains("car1_magnet1 (beam_mode): the start is not admissible"), "{offset}: {e}");
    }
    for mass in [-1.0, -1e300, 0.0] {
        let e = err(vec![(Some(Class::Body), "M", mass)], 100.0).unwrap_or_else(|| panic!("M = {mass} accepted"));
        // by its range, or (M = 0, on the boundary) by the body's equations that divide by it
        assert!(e.contains("body.M = ") || e.contains("car1_body (car_body): "), "{mass}: {e}");
    }
    for k_s in [-1.0, -1e5] {
        assert!(err(vec![(Some(Class::Body), "k_s", k_s)], 100.0).is_some(), "k_s = {k_s} accepted");
    }
    // accepted trains: slow to fast, small offsets either way
    for speed in [0.07, 1.0, 30.0, 100.0, 500.0] {
        for offset in [-1e-3, 0.0, 2e-3] {
            let mut o = options(vec![(Some(Class::Magnet), "start_offset.delta", offset)], 2);
            o.speed = speed;
            let sys = vehicle(&o).unwrap_or_else(|e| panic!("speed {speed}, offset {offset}: {e}"));
            assert_eq!(sys.components.len(), 12);
        }
    }
}
