//! The FMUs through their raw FMI 2.0 C ABI (libloading): every model and
//! variant instantiated twice, initialised, stepped, its state saved,
//! serialised and restored; every bad call answered with the right status
//! and a clear message; two FMUs side by side in one process.

use crate::support::fmi::*;

const IDS: [&str; 8] = [
    "aero_lift_paper",
    "aero_lift_full",
    "beam_mode",
    "car_body",
    "cascade_pid",
    "delayed_pd_paper",
    "delayed_pd_physical",
    "rail_step",
];

#[test]
fn every_fmu_runs_two_instances_and_restores_its_state_bit_identically() {
    for id in IDS {
        let fmu = Fmu::load(id);
        unsafe {
            assert_eq!(std::ffi::CStr::from_ptr((fmu.api.fmi2GetVersion)()).to_str().unwrap(), "2.0");
            assert_eq!(std::ffi::CStr::from_ptr((fmu.api.fmi2GetTypesPlatform)()).to_str().unwrap(), "default");
        }
        let a = fmu.instantiate("a");
        let b = fmu.instantiate("b");
        a.init(&[]);
        b.init(&[]);
        // both start at the equilibrium and stay there (aero_lift is forced by H sin(2 pi f t))
        let first = a.get_all();
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            assert_eq!(a.step(t, 1e-3), OK, "{id}: {}", a.log.last());
            assert_eq!(b.step(t, 1e-3), OK, "{id}: {}", b.log.last());
        }
        assert_eq!(a.get_all(), b.get_all(), "{id}: two instances with the same inputs agree");
        if !id.starts_with("aero_lift") {
            for (x, y) in first.iter().zip(a.get_all()) {
                // (an infinite critical delay equals only itself)
                assert!(
                    *x == y || (x - y).abs() <= 1e-9 * x.abs().max(1e-6),
                    "{id}: the equilibrium drifts ({x} -> {y})"
                );
            }
        }
        // state: save at 0.05 s, run to 0.1 s, restore, run again
        let s = a.get_state();
        let (ra, sa) = a.run(0.05, 0.1, 1e-3, fmu_first_state(id));
        assert_eq!(sa, OK);
        let end = a.get_all();
        assert_eq!(a.set_state(s), OK, "{}", a.log.last());
        let (rb, _) = a.run(0.05, 0.1, 1e-3, fmu_first_state(id));
        assert_eq!(ra, rb, "{id}: re-running from a restored state is bit-identical");
        assert_eq!(end, a.get_all());
        // serialised, into a fresh instance
        let bytes = a.serialize(s);
        let c = fmu.instantiate("c");
        let sc = c.deserialize(&bytes).unwrap();
        assert_eq!(c.set_state(sc), OK, "{}", c.log.last());
        let (rc, _) = c.run(0.05, 0.1, 1e-3, fmu_first_state(id));
        assert_eq!(ra, rc, "{id}: a deserialised state in a fresh instance continues bit-identically");
        c.free_state(sc);
        a.free_state(s);
        assert_eq!(unsafe { (fmu.api.fmi2Terminate)(a.c) }, OK);
        assert_eq!(unsafe { (fmu.api.fmi2Reset)(a.c) }, OK);
        a.init(&[]);
        assert_eq!(a.step(0.0, 1e-3), OK);
    }
}

fn fmu_first_state(id: &str) -> &'static str {
    match id {
        "beam_mode" => "delta",
        "cascade_pid" => "z",
        "aero_lift_paper" | "aero_lift_full" => "s",
        "car_body" => "z_c",
        "rail_step" => "r",
        _ => "za",
    }
}

fn expect(i: &Inst, status: Status, want: Status, fragment: &str) {
    let msg = i.log.last();
    assert_eq!(status, want, "status for `{fragment}`; log: {msg}");
    assert!(msg.contains(fragment), "log {msg:?} lacks {fragment:?}");
}

#[test]
fn bad_calls_get_errors_with_messages() {
    let fmu = Fmu::load("delayed_pd_paper");
    let api = &fmu.api;
    let i = fmu.instantiate("bad");
    // wrong state
    expect(&i, i.step(0.0, 1e-3), ERROR, "fmi2DoStep is not allowed in state `instantiated`");
    let mut v = 0.0;
    let vr = fmu.vr("za");
    expect(
        &i,
        unsafe { (api.fmi2GetReal)(i.c, &vr, 1, &mut v) },
        ERROR,
        "fmi2GetReal is not allowed in state `instantiated`",
    );
    expect(&i, i.exit_init(), ERROR, "fmi2ExitInitializationMode is not allowed in state `instantiated`");
    // NULL pointers
    expect(&i, unsafe { (api.fmi2SetReal)(i.c, std::ptr::null(), 1, &v) }, ERROR, "fmi2SetReal: vr is NULL");
    expect(&i, unsafe { (api.fmi2SetReal)(i.c, &vr, 1, std::ptr::null()) }, ERROR, "fmi2SetReal: value is NULL");
    assert_eq!(unsafe { (api.fmi2DoStep)(std::ptr::null_mut(), 0.0, 1e-3, 0) }, ERROR);
    // unknown value references
    let bad = 9999u32;
    expect(&i, unsafe { (api.fmi2SetReal)(i.c, &bad, 1, &v) }, ERROR, "unknown value reference 9999");
    let mut iv = 0;
    expect(
        &i,
        unsafe { (api.fmi2SetInteger)(i.c, &bad, 1, &iv) },
        ERROR,
        "unknown value reference 9999 for an Integer variable",
    );
    expect(&i, unsafe { (api.fmi2SetBoolean)(i.c, &bad, 1, &iv) }, ERROR, "this FMU has no Boolean variables");
    // non-finite values
    expect(&i, i.set("z_h", f64::NAN), ERROR, "z_h (vr");
    expect(&i, i.set("kp", f64::INFINITY), ERROR, "is not finite");
    // out of range and outputs
    expect(&i, i.set("tau", -0.01), ERROR, "tau = -0.01 lies outside [0, inf]");
    expect(&i, i.set("gap", 0.01), ERROR, "gap (vr");
    iv = 7;
    let mvr = 0u32;
    expect(&i, unsafe { (api.fmi2SetInteger)(i.c, &mvr, 1, &iv) }, ERROR, "solver.method = 7");
    // init, then wrong steps
    i.init(&[]);
    expect(&i, i.step(0.5, 1e-3), ERROR, "the step starts at 0.5 s but the FMU is at 0 s");
    expect(&i, i.step(0.0, 0.0), ERROR, "communicationStepSize = 0 must be positive");
    expect(&i, i.step(0.0, -1e-3), ERROR, "communicationStepSize = -0.001 must be positive");
    expect(&i, i.step(f64::NAN, 1e-3), ERROR, "must be finite");
    assert_eq!(i.set("kp", 2000.0), OK, "kp is tunable: {}", i.log.last());
    expect(&i, i.set("za", 0.001), ERROR, "za is a start and can only be set before fmi2ExitInitializationMode");
    expect(&i, i.set("N", 300.0), ERROR, "parameter N (vr 0) is fixed and cannot change after initialisation");
    expect(
        &i,
        unsafe { (api.fmi2EnterInitializationMode)(i.c) },
        ERROR,
        "fmi2EnterInitializationMode is not allowed in state `step complete`",
    );
    // Model Exchange functions and unsupported CS functions
    expect(&i, unsafe { (api.fmi2SetTime)(i.c, 0.0) }, ERROR, "Model Exchange is not supported");
    expect(&i, unsafe { (api.fmi2GetDerivatives)(i.c, &mut v, 1) }, ERROR, "Model Exchange is not supported");
    expect(&i, unsafe { (api.fmi2CancelStep)(i.c) }, ERROR, "never asynchronous");
    // directional derivatives: outputs by inputs only
    let (gap, zh) = (fmu.vr("gap"), fmu.vr("z_h"));
    let (dk, mut du) = (1.0, 0.0);
    assert_eq!(unsafe { (api.fmi2GetDirectionalDerivative)(i.c, &gap, 1, &zh, 1, &dk, &mut du) }, OK);
    assert_eq!(du, -1.0, "d gap / d z_h");
    let kp = fmu.vr("kp");
    expect(
        &i,
        unsafe { (api.fmi2GetDirectionalDerivative)(i.c, &gap, 1, &kp, 1, &dk, &mut du) },
        ERROR,
        "is not an input",
    );
    // a corrupt serialised state
    let s = i.get_state();
    let mut bytes = i.serialize(s);
    bytes.truncate(bytes.len() / 2);
    // (a truncated state fails its seal, the checksum of its bytes)
    assert!(i.deserialize(&bytes).unwrap_err().contains("checksum does not match"));
    bytes[0] = b'X';
    assert!(i.deserialize(&bytes).unwrap_err().contains("bad magic"));
    i.free_state(s);
    // a state of another model
    let other = Fmu::load("beam_mode");
    let o = other.instantiate("other");
    o.init(&[]);
    let so = o.get_state();
    let ob = o.serialize(so);
    assert!(i.deserialize(&ob).unwrap_err().contains("belongs to another model"));
    o.free_state(so);
    // debug logging categories
    let cat = std::ffi::CString::new("logNothing").unwrap();
    let p = cat.as_ptr();
    expect(&i, unsafe { (api.fmi2SetDebugLogging)(i.c, 1, 1, &p) }, ERROR, "unknown log category `logNothing`");
}

#[test]
fn instantiation_checks_guid_type_and_resources() {
    let fmu = Fmu::load("beam_mode");
    let res = fmu.dir.join("resources");
    let good = uri(&res);
    assert!(good.contains("%20"), "the unzip folder has a space: {good}");
    assert!(fmu.instantiate_with("x", &fmu.guid, Some(&good)).is_ok());
    assert!(
        fmu.instantiate_with("x", &fmu.guid, Some(&format!("file:{}", res.display()))).is_ok(),
        "file:/path without //"
    );
    assert!(fmu.instantiate_with("x", &fmu.guid, None).is_ok(), "no resources given");
    let e = fmu.instantiate_with("x", "{00000000-0000-0000-0000-000000000000}", Some(&good)).err().unwrap();
    assert!(e.contains("wrong GUID"), "{e}");
    let e = fmu.instantiate_with("x", &fmu.guid, Some("http://example.com/r")).err().unwrap();
    assert!(e.contains("is not a file: URI"), "{e}");
    let e = fmu.instantiate_with("x", &fmu.guid, Some("file:///no/such%20dir")).err().unwrap();
    assert!(e.contains("/no/such dir, which is not a directory"), "{e}");
    let e = fmu.instantiate_with("x", &fmu.guid, Some("file:///tmp/%G1")).err().unwrap();
    assert!(e.contains("broken %-escape"), "{e}");
    let e = fmu.instantiate_with("", &fmu.guid, Some(&good)).err().unwrap();
    assert!(e.contains("instanceName is NULL or empty"), "{e}");
}

/// An FMU built from a model file runs the model its GUID names, or none: its
/// `resources/` edited after the build (a derived constant, an output, a
/// number of the equations) is refused at instantiation, and the model file as
/// built runs again once restored.
#[test]
fn a_model_file_fmu_refuses_resources_that_are_not_its_model() {
    let text = include_str!("../data/delayed_oscillator.toml");
    let (_tmp, fmu) = crate::support::fmi::build_from_text("osc", text);
    let dir = fmu.dir.clone();
    let resource = dir.join("resources/osc.toml");
    let res = uri(&dir.join("resources"));
    assert!(fmu.instantiate_with("as built", &fmu.guid, Some(&res)).is_ok(), "the FMU as built runs");
    let edits = [
        ("-k*q(t - tau)", "-1.01*k*q(t - tau)"),
        ("value = 4.0", "value = 4.5"),
        ("value = 0.1\nunit = \"s\"", "value = 0.2\nunit = \"s\""),
        ("values = { q = \"0\", v = \"0\" }", "values = { q = \"0.001\", v = \"0\" }"),
        ("[dynamics]", "[[output]]\nname = \"y\"\nexpr = \"q\"\nunit = \"m\"\n\n[dynamics]"),
    ];
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        std::fs::write(&resource, text.replace(from, to)).unwrap();
        let e = fmu
            .instantiate_with("edited", &fmu.guid, Some(&res))
            .err()
            .unwrap_or_else(|| panic!("`{from}` -> `{to}` was accepted"));
        assert!(e.contains("wrong GUID") && e.contains("osc.toml (other GUIDs)"), "{e}");
    }
    std::fs::write(&resource, text).unwrap();
    assert!(fmu.instantiate_with("restored", &fmu.guid, Some(&res)).is_ok());
}

/// A closed-form equilibrium that is exact at the defaults but not at the
/// parameters set before initialisation: fmi2ExitInitializationMode refuses
/// with the residual (it would otherwise start from a point that is none).
#[test]
fn an_fmu_refuses_to_start_from_an_equilibrium_that_is_not_one() {
    let text = include_str!("../data/delayed_oscillator.toml")
        .replace("-k*q(t - tau)", "-k*(q(t - tau) - a)")
        .replace("[[delay]]", "[[parameter]]\nname = \"a\"\nvalue = 1.0\nunit = \"m\"\n\n[[parameter]]\nname = \"e\"\nvalue = 0.0\nunit = \"m\"\n\n[[delay]]")
        .replace("values = { q = \"0\", v = \"0\" }", "values = { q = \"a + e\", v = \"0\" }");
    let (_tmp, fmu) = build_from_text("osc", &text);
    for (e, starts) in [(0.0, true), (1e-13, true), (1e-6, false), (0.1, false), (-2.0, false)] {
        let i = fmu.instantiate("start");
        assert_eq!(i.setup(), OK);
        assert_eq!(i.enter_init(), OK);
        assert_eq!(i.set("e", e), OK);
        let st = i.exit_init();
        if starts {
            assert_eq!(st, OK, "e = {e}: {}", i.log.last());
            assert!((i.get("q") - 1.0).abs() < 1e-12, "e = {e}: the equilibrium q = a");
        } else {
            assert_eq!(st, ERROR, "e = {e}");
            let msg = i.log.last();
            assert!(msg.contains("fmi2ExitInitializationMode") && msg.contains("is not an equilibrium"), "{msg}");
        }
    }
}

/// A communication step longer than the integrator can cover in one call
/// (1e7 internal steps of at most h_max = 0.01 s here: 1e5 s) is a bad
/// argument: fmi2Error at once, with the longest step it takes, and the
/// instance goes on as it was. Without the bound, 1e6 s took a minute, 1e9 s
/// hours, and 1e300 s wrapped the step budget into a fmi2Discard.
#[test]
fn a_communication_step_no_integration_can_follow_is_refused_at_once() {
    let fmu = Fmu::load("delayed_pd_paper");
    let i = fmu.instantiate("long steps");
    i.init(&[]);
    for h in [2e5, 1e6, 1e9, 1e300, f64::MAX] {
        let t0 = std::time::Instant::now();
        assert_eq!(i.step(0.0, h), ERROR, "h = {h}");
        assert!(t0.elapsed().as_secs_f64() < 0.5, "h = {h}: {:?}", t0.elapsed());
        let msg = i.log.last();
        assert!(msg.contains("needs at least") && msg.contains("an interval of at most 100000 s"), "{msg}");
    }
    assert_eq!(i.step(0.0, 1e-3), OK, "the instance goes on: {}", i.log.last());
    assert!(!i.terminated());
}

#[test]
fn a_closing_gap_ends_the_step_with_discard_and_the_time() {
    // delayed_pd, paper variant, tau = 0.05 s > tau_c: the oscillation grows until the magnet reaches the guideway.
    let fmu = Fmu::load("delayed_pd_paper");
    let i = fmu.instantiate("closing");
    i.init(&[("tau", 0.05), ("za", 0.001)]);
    let (traj, status) = i.run(0.0, 20.0, 1e-3, "gap");
    assert_eq!(status, DISCARD, "{}", i.log.last());
    let msg = i.log.last();
    assert!(msg.contains("the magnet reached the guideway"), "{msg}");
    // the reason is logged with status fmi2Warning (libcosim shows discard-status messages at
    // debug level only), in the category of discards
    let (logged, category, _) = i.log.messages.lock().unwrap().last().cloned().unwrap();
    assert_eq!((logged, category.as_str()), (WARNING, "logStatusDiscard"));
    assert!(i.terminated());
    let t_fail = i.last_successful_time();
    assert!(msg.contains(&format!("cannot continue past t = {}", maglev::dynamics::number::shown(t_fail))), "{msg}");
    assert!(traj.last().unwrap().1 > 0.0 && t_fail > 1.0);
    // the instance is in a defined state: values readable, further steps refused, terminate works
    assert!(i.get("gap") > 0.0);
    assert_eq!(i.step(t_fail, 1e-3), ERROR);
    assert!(i.log.last().contains("the previous step failed"));
    assert_eq!(unsafe { (fmu.api.fmi2Terminate)(i.c) }, OK);
}

#[test]
fn two_fmus_side_by_side_with_several_instances() {
    let a = Fmu::load("beam_mode");
    let b = Fmu::load("delayed_pd_paper");
    let a1 = a.instantiate("a1");
    let a2 = a.instantiate("a2");
    let b1 = b.instantiate("b1");
    let b2 = b.instantiate("b2");
    a1.init(&[("delta", 0.0081)]);
    a2.init(&[("delta", 0.0079)]);
    b1.init(&[("za", 0.001)]);
    b2.init(&[("za", -0.001)]);
    for k in 0..200 {
        let t = k as f64 * 1e-3;
        for i in [&a1, &a2, &b1, &b2] {
            assert_eq!(i.step(t, 1e-3), OK);
        }
    }
    // the same runs alone agree: no shared state between instances or libraries
    let solo = a.instantiate("solo");
    solo.init(&[("delta", 0.0081)]);
    let (_, s) = solo.run(0.0, 0.2, 1e-3, "delta");
    assert_eq!(s, OK);
    assert_eq!(solo.get_all(), a1.get_all());
    let solo_b = b.instantiate("solo-b");
    solo_b.init(&[("za", -0.001)]);
    solo_b.run(0.0, 0.2, 1e-3, "za");
    assert_eq!(solo_b.get_all(), b2.get_all());
    assert_ne!(a1.get("delta"), a2.get("delta"));
}

/// FMI 2.0, sec. 2.1.6: a stopTime before the startTime is an error, and so
/// is a step that passes a declared stopTime; a step up to it is fine.
#[test]
fn a_declared_stop_time_bounds_the_steps() {
    isolated(module_path!(), "a_declared_stop_time_bounds_the_steps_case", 60);
}

#[test]
#[ignore = "run in a child process with a time limit by the test of the same name"]
fn a_declared_stop_time_bounds_the_steps_case() {
    for id in IDS {
        let fmu = Fmu::load(id);
        let a = fmu.instantiate("a");
        let st = unsafe { (fmu.api.fmi2SetupExperiment)(a.c, 0, 0.0, 1.0, 1, 0.5) };
        assert_eq!(st, ERROR, "{id}: stopTime < startTime");
        assert!(a.log.last().contains("stopTime = 0.5"), "{}", a.log.last());
        let b = fmu.instantiate("b");
        assert_eq!(unsafe { (fmu.api.fmi2SetupExperiment)(b.c, 0, 0.0, 0.0, 1, 0.01) }, OK);
        assert_eq!(b.enter_init(), OK);
        assert_eq!(b.exit_init(), OK);
        for k in 0..10 {
            assert_eq!(b.step(k as f64 * 1e-3, 1e-3), OK, "{id}: step {k} up to the stop time: {}", b.log.last());
        }
        assert_eq!(b.step(0.01, 1e-3), ERROR, "{id}: a step past stopTime");
        assert!(b.log.last().contains("passes the stopTime 0.01 s"), "{}", b.log.last());
    }
}

/// Corrupt serialised states: a size beyond the format's maximum is refused
/// before any byte is read; every aligned 8-byte field of a valid state set to
/// all ones (a length field of 2^64 - 1, a NaN pattern elsewhere) gives
/// fmi2Error or a state, never fmi2Fatal (a panic).
#[test]
fn corrupt_state_bytes_are_refused_without_a_panic() {
    isolated(module_path!(), "corrupt_state_bytes_are_refused_without_a_panic_case", 60);
}

#[test]
#[ignore = "run in a child process with a time limit by the test of the same name"]
fn corrupt_state_bytes_are_refused_without_a_panic_case() {
    for id in IDS {
        let fmu = Fmu::load(id);
        let a = fmu.instantiate("a");
        a.init(&[]);
        assert_eq!(a.step(0.0, 1e-3), OK);
        let s = a.get_state();
        let bytes = a.serialize(s);
        a.free_state(s);
        let tiny = [0u8; 8];
        let mut out: C = std::ptr::null_mut();
        let st = unsafe {
            (fmu.api.fmi2DeSerializeFMUstate)(a.c, tiny.as_ptr() as *const std::ffi::c_char, 1usize << 40, &mut out)
        };
        assert_eq!(st, ERROR, "{id}: a size claim of 2^40 bytes");
        assert!(a.log.last().contains("beyond the format's maximum"), "{}", a.log.last());
        for at in (0..bytes.len().saturating_sub(8)).step_by(8) {
            let mut bad = bytes.clone();
            bad[at..at + 8].copy_from_slice(&[0xff; 8]);
            let mut out: C = std::ptr::null_mut();
            let st = unsafe {
                (fmu.api.fmi2DeSerializeFMUstate)(a.c, bad.as_ptr() as *const std::ffi::c_char, bad.len(), &mut out)
            };
            assert!(
                st == OK || st == ERROR,
                "{id}: field at byte {at} set to all ones gave status {st}: {}",
                a.log.last()
            );
            if st == OK {
                a.free_state(out);
            }
        }
    }
}

/// Long co-simulations: an FMU whose experiment starts at t0 = 86400 s (a day
/// in) or 1e6 s stays at its equilibrium for 100 steps of 1 ms, and from a
/// disturbed start follows the same trajectory (shifted) as from t0 = 0, to
/// 1e-8 relative; the same with a large solver.h_max. Autonomous models only
/// (aero_lift is forced by H sin(2 pi f t)).
#[test]
fn the_start_time_does_not_change_the_trajectory() {
    isolated(module_path!(), "the_start_time_does_not_change_the_trajectory_case", 60);
}

#[test]
#[ignore = "run in a child process with a time limit by the test of the same name"]
fn the_start_time_does_not_change_the_trajectory_case() {
    for id in ["beam_mode", "cascade_pid", "delayed_pd_paper", "delayed_pd_physical"] {
        let fmu = Fmu::load(id);
        let state = fmu_first_state(id);
        let run = |t0: f64, sets: &[(&str, f64)]| -> Vec<f64> {
            let a = fmu.instantiate("a");
            assert_eq!(unsafe { (fmu.api.fmi2SetupExperiment)(a.c, 0, 0.0, t0, 0, 0.0) }, OK, "{id}");
            assert_eq!(a.enter_init(), OK);
            for (k, v) in sets {
                assert_eq!(a.set(k, *v), OK, "{id}: {k}: {}", a.log.last());
            }
            assert_eq!(a.exit_init(), OK, "{id}: {}", a.log.last());
            let mut out = Vec::new();
            for k in 0..100 {
                let t = t0 + k as f64 * 1e-3;
                assert_eq!(a.step(t, 1e-3), OK, "{id} from t0 = {t0}, step {k}: {}", a.log.last());
                out.push(a.get(state));
            }
            out
        };
        let x_eq = run(0.0, &[])[0];
        for t0 in [86400.0, 1e6] {
            let still = run(t0, &[]);
            assert!(
                still.iter().all(|v| (v - x_eq).abs() <= 1e-9 * x_eq.abs().max(1e-6)),
                "{id}: drifts from t0 = {t0}"
            );
        }
        let kick = x_eq + if x_eq == 0.0 { 1e-4 } else { 1e-3 * x_eq.abs() };
        let base = run(0.0, &[(state, kick)]);
        let scale = base.iter().fold(0.0f64, |m, v| m.max((v - x_eq).abs()));
        for (t0, sets) in [
            (86400.0, vec![(state, kick)]),
            (1e6, vec![(state, kick)]),
            (86400.0, vec![(state, kick), ("solver.h_max", 1e4)]),
        ] {
            let shifted = run(t0, &sets);
            for (k, (a, b)) in base.iter().zip(&shifted).enumerate() {
                // relative to the state (at t = 1e6 s the time itself resolves only 1.2e-10 s)
                let tol = 1e-8 * a.abs().max(scale);
                assert!((a - b).abs() <= tol, "{id}: t0 = {t0} {sets:?}, step {k}: {a} vs {b} (tolerance {tol})");
            }
        }
    }
}

/// Settings that cannot work are refused at fmi2SetReal with the limits
/// (declared as min and max in the model description): a tiny h_max or RK4
/// step (a 1 ms step would take minutes), a delay below 1 us or above 100 s
/// (steps held below the delay; a history without bound), a tolerance out of
/// range. The limits themselves are accepted.
#[test]
fn settings_beyond_the_integrators_limits_are_refused() {
    isolated(module_path!(), "settings_beyond_the_integrators_limits_are_refused_case", 60);
}

#[test]
#[ignore = "run in a child process with a time limit by the test of the same name"]
fn settings_beyond_the_integrators_limits_are_refused_case() {
    let (step, delay) = (maglev::dynamics::dde::limits::STEP, maglev::dynamics::dde::limits::DELAY);
    for id in IDS {
        let fmu = Fmu::load(id);
        let a = fmu.instantiate("a");
        assert_eq!(a.setup(), OK);
        assert_eq!(a.enter_init(), OK);
        for (name, bad) in
            [("solver.h_max", 1e-12), ("solver.rk4_step", 1e-12), ("solver.rtol", 1e-20), ("solver.rtol", 0.9)]
        {
            assert_eq!(a.set(name, bad), ERROR, "{id}: {name} = {bad}");
            assert!(a.log.last().contains("lies outside"), "{}", a.log.last());
        }
        assert_eq!(a.set("solver.h_max", step.0), OK);
        assert_eq!(a.set("solver.h_max", 1e4), OK, "{id}: a large h_max is harmless: {}", a.log.last());
        let info = maglev::dynamics::models::ALL
            .iter()
            .find(|m| maglev::fmi::model_identifier(m.info()) == id)
            .unwrap()
            .info();
        for k in info.delay_params() {
            let name = info.params[k].name;
            for bad in [1e-12, 1e-7, 1e6] {
                let st = a.set(name, bad);
                assert_eq!(st, ERROR, "{id}: delay {name} = {bad}");
            }
            assert_eq!(a.set(name, delay.0.max(info.params[k].min.unwrap_or(0.0))), OK, "{id}: {}", a.log.last());
            assert_eq!(a.set(name, info.params[k].value), OK);
        }
        assert_eq!(a.exit_init(), OK, "{}", a.log.last());
        assert_eq!(a.step(0.0, 1e-3), OK, "{id}: {}", a.log.last());
    }
}

/// FNV-1a-64, the seal at the end of a saved state (docs/fmu.md), written
/// here independently of the library.
fn seal(body: &[u8]) -> Vec<u8> {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in body {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    let mut out = body.to_vec();
    out.extend_from_slice(&h.to_le_bytes());
    out
}

/// State fuzzing: a valid state of every FMU with every aligned and
/// unaligned 8-byte field of its first 800 bytes (the header and the first
/// history blocks) set to NaN, 0 and all ones, and with random multi-bit
/// flips anywhere. As they are, the changed bytes fail the checksum; sealed
/// again (a crafted state), every restore either fails with fmi2Error and a
/// message, or succeeds and the next doStep returns within a second; never
/// fmi2Fatal.
#[test]
fn fuzzed_states_are_refused_or_step_promptly() {
    isolated(module_path!(), "fuzzed_states_are_refused_or_step_promptly_case", 300);
}

#[test]
#[ignore = "run in a child process with a time limit by the test of the same name"]
fn fuzzed_states_are_refused_or_step_promptly_case() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    for id in IDS {
        let fmu = Fmu::load(id);
        let a = fmu.instantiate("a");
        a.init(&[]);
        for k in 0..20 {
            assert_eq!(a.step(k as f64 * 1e-3, 1e-3), OK);
        }
        let s = a.get_state();
        let bytes = a.serialize(s);
        a.free_state(s);
        let body = &bytes[..bytes.len() - 8];
        assert_eq!(seal(body), bytes, "{id}: the seal is FNV-1a-64 of the body");
        let mut variants: Vec<Vec<u8>> = Vec::new();
        for at in 0..body.len().min(800).saturating_sub(8) {
            for pat in [f64::NAN.to_le_bytes(), [0u8; 8], [0xffu8; 8]] {
                let mut b = body.to_vec();
                b[at..at + 8].copy_from_slice(&pat);
                if b != body {
                    variants.push(b);
                }
            }
        }
        for _ in 0..300 {
            let mut b = body.to_vec();
            for _ in 0..rng.random_range(1..9) {
                let i = rng.random_range(0..b.len());
                b[i] ^= 1 << rng.random_range(0..8);
            }
            if b != body {
                variants.push(b);
            }
        }
        let try_state = |bytes: &[u8]| -> Result<C, (i32, String)> {
            let mut out: C = std::ptr::null_mut();
            let st = unsafe {
                (fmu.api.fmi2DeSerializeFMUstate)(a.c, bytes.as_ptr() as *const std::ffi::c_char, bytes.len(), &mut out)
            };
            if st == OK {
                Ok(out)
            } else {
                Err((st, a.log.last()))
            }
        };
        let mut refused = 0;
        for b in &variants {
            // unsealed: the checksum catches the change
            let mut raw = b.clone();
            raw.extend_from_slice(&bytes[bytes.len() - 8..]);
            match try_state(&raw) {
                Err((st, msg)) => {
                    assert!(st == ERROR && (msg.contains("checksum") || msg.contains("magic")), "{id}: {st} {msg}")
                }
                Ok(_) => panic!("{id}: a changed state passed its checksum"),
            }
            // sealed: validated field by field
            match try_state(&seal(b)) {
                Err((st, msg)) => {
                    assert_eq!(st, ERROR, "{id}: {msg}");
                    assert!(!msg.is_empty());
                    refused += 1;
                }
                Ok(state) => {
                    assert_eq!(a.set_state(state), OK, "{id}: {}", a.log.last());
                    a.free_state(state);
                    let t = a.last_successful_time();
                    let clock = std::time::Instant::now();
                    let st = a.step(t, 1e-3);
                    assert!(st != 4, "{id}: fmi2Fatal after a restored state: {}", a.log.last());
                    assert!(clock.elapsed().as_secs_f64() < 1.0, "{id}: the step took {:?}", clock.elapsed());
                }
            }
        }
        assert!(refused > 0, "{id}: some crafted states are refused");
    }
}

/// The initial disturbance as a parameter (what SSP tools can set): a start
/// offset gives the run that setting the state's start to equilibrium plus
/// the offset gives, bit for bit; after initialisation it is refused.
#[test]
fn a_start_offset_parameter_disturbs_the_start_like_a_state_start() {
    for (id, state, offset) in
        [("delayed_pd_paper", "za", 1e-3), ("beam_mode", "delta", -1e-4), ("cascade_pid", "z", 2e-4)]
    {
        let fmu = Fmu::load(id);
        let by_state = fmu.instantiate("state");
        let by_offset = fmu.instantiate("offset");
        let at_rest = fmu.instantiate("rest");
        at_rest.init(&[]);
        let eq = at_rest.get(state);
        by_state.init(&[(state, eq + offset)]);
        by_offset.init(&[(&format!("start_offset.{state}"), offset)]);
        assert_eq!(by_offset.get(state), eq + offset, "{id}: the start");
        let (a, sa) = by_state.run(0.0, 0.5, 1e-3, state);
        let (b, sb) = by_offset.run(0.0, 0.5, 1e-3, state);
        assert_eq!((sa, sb), (OK, OK), "{id}");
        assert_eq!(a, b, "{id}: the same trajectory");
        assert!(a.iter().any(|&(_, x)| (x - eq).abs() > 0.1 * offset.abs()), "{id}: it moves");
        expect(
            &by_offset,
            by_offset.set(&format!("start_offset.{state}"), 0.0),
            ERROR,
            "is a start and can only be set before fmi2ExitInitializationMode",
        );
    }
}

/// A magnet that cannot hold its load falls away: beam_mode on its defaults
/// (designed for no load) under 8 kN. The gap passes gap_limit = 3 working
/// gaps: fmi2Discard, terminated, and the reason logged as a warning.
#[test]
fn a_magnet_that_falls_away_ends_the_step_with_discard() {
    let fmu = Fmu::load("beam_mode");
    let i = fmu.instantiate("falling");
    // an input set at initialisation disturbs the equilibrium of the inputs' defaults
    i.init(&[("F_ext", 8000.0)]);
    let (traj, status) = i.run(0.0, 3.0, 1e-3, "gap");
    assert_eq!(status, DISCARD, "{}", i.log.last());
    assert!(i.terminated());
    let msg = i.log.last();
    assert!(msg.contains("fell away from the rail") && msg.contains("gap_held"), "{msg}");
    let (logged, category, _) = i.log.messages.lock().unwrap().last().cloned().unwrap();
    assert_eq!((logged, category.as_str()), (WARNING, "logStatusDiscard"));
    let last_gap = traj.last().unwrap().1;
    assert!(last_gap > 0.02 && last_gap <= 3.0 * 0.008, "stopped at the limit, not at 2.64 m: {last_gap}");
}
