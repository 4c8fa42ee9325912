//! The FMI 3.0 C ABI driven directly: what FMI 3.0 adds or changes beside
//! FMI 2.0 (instantiation options, value references unique across types,
//! `time`, the number of values beside the number of value references,
//! DoStep's out-arguments) answers as the standard says, with messages that
//! name the fmi3 functions. The shared state machine is tested through FMI
//! 2.0 in fmu_abi.rs; trajectories, states and fmpy/fmutool in
//! fmpy-checks/test_fmi3.py.

#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

type I = *mut c_void;
type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;

/// What the FMU logged: (status, category, message).
#[derive(Default)]
struct Log(Mutex<Vec<(Status, String, String)>>);

impl Log {
    fn last(&self) -> String {
        self.0.lock().unwrap().last().map(|m| m.2.clone()).unwrap_or_default()
    }
}

unsafe extern "C" fn logger(env: *mut c_void, status: Status, category: *const c_char, message: *const c_char) {
    let log = unsafe { &*(env as *const Log) };
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().to_string();
    log.0.lock().unwrap().push((status, s(category), s(message)));
}

type Logger = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

macro_rules! syms {
    ($($name:ident: $ty:ty;)*) => {
        struct Api { _lib: libloading::Library, $($name: $ty,)* }
        impl Api {
            fn load(path: &Path) -> Api {
                unsafe {
                    let lib = libloading::Library::new(path).unwrap();
                    $(let $name: $ty = *lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()).unwrap_or_else(|e| panic!("{}: {e}", stringify!($name)));)*
                    Api { _lib: lib, $($name,)* }
                }
            }
        }
    };
}

syms! {
    fmi3GetVersion: unsafe extern "C" fn() -> *const c_char;
    fmi3InstantiateCoSimulation: unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const u32, usize, *mut c_void, Logger, *const c_void) -> I;
    fmi3InstantiateModelExchange: unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Logger) -> I;
    fmi3FreeInstance: unsafe extern "C" fn(I);
    fmi3EnterInitializationMode: unsafe extern "C" fn(I, bool, f64, f64, bool, f64) -> Status;
    fmi3ExitInitializationMode: unsafe extern "C" fn(I) -> Status;
    fmi3EnterStepMode: unsafe extern "C" fn(I) -> Status;
    fmi3GetFloat64: unsafe extern "C" fn(I, *const u32, usize, *mut f64, usize) -> Status;
    fmi3SetFloat64: unsafe extern "C" fn(I, *const u32, usize, *const f64, usize) -> Status;
    fmi3GetInt32: unsafe extern "C" fn(I, *const u32, usize, *mut i32, usize) -> Status;
    fmi3GetBoolean: unsafe extern "C" fn(I, *const u32, usize, *mut bool, usize) -> Status;
    fmi3DoStep: unsafe extern "C" fn(I, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
    fmi3Terminate: unsafe extern "C" fn(I) -> Status;
    fmi3Reset: unsafe extern "C" fn(I) -> Status;
}

/// An unzipped FMI 3.0 FMU and its library.
struct Fmu3 {
    api: Api,
    dir: PathBuf,
    token: CString,
    xml: String,
    /// The unzipped folder, removed after the library (declared last).
    _unzipped: tempfile::TempDir,
}

impl Fmu3 {
    fn load(id: &str) -> Fmu3 {
        let fmu = crate::support::fmi::fmu3_dir().join(format!("{id}.fmu"));
        let unzipped = crate::support::scratch::dir(&format!("{id} fmi3 "));
        let dir = unzipped.path().to_path_buf();
        zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap().extract(&dir).unwrap();
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
        let at = xml.find("instantiationToken=\"").unwrap() + 20;
        let token = CString::new(&xml[at..at + xml[at..].find('"').unwrap()]).unwrap();
        let api = Api::load(&dir.join(format!("binaries/x86_64-linux/{id}.so")));
        Fmu3 { api, dir, token, xml, _unzipped: unzipped }
    }

    /// The value reference of a variable, from the model description.
    fn vr(&self, name: &str) -> u32 {
        let at = self.xml.find(&format!("name=\"{name}\" valueReference=\"")).unwrap_or_else(|| panic!("{name}"));
        let rest = &self.xml[at + name.len() + 24..];
        rest[..rest.find('"').unwrap()].parse().unwrap()
    }

    fn resources(&self) -> CString {
        CString::new(format!("{}/resources/", self.dir.display())).unwrap()
    }

    /// fmi3InstantiateCoSimulation with the given options; NULL and the message, or the instance.
    fn instantiate(&self, log: &Log, token: &CStr, event_mode: bool, required: &[u32]) -> Result<I, String> {
        let name = c"test";
        let res = self.resources();
        let i = unsafe {
            (self.api.fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                true,
                event_mode,
                false,
                required.as_ptr(),
                required.len(),
                log as *const Log as *mut c_void,
                logger,
                std::ptr::null(),
            )
        };
        if i.is_null() {
            Err(log.last())
        } else {
            Ok(i)
        }
    }
}

#[test]
fn fmi3_instantiation_refuses_what_the_fmu_does_not_have() {
    let fmu = Fmu3::load("delayed_pd_paper");
    let log = Log::default();
    assert_eq!(unsafe { CStr::from_ptr((fmu.api.fmi3GetVersion)()) }.to_str().unwrap(), "3.0");
    let e = fmu.instantiate(&log, &fmu.token, true, &[]).unwrap_err();
    assert!(e.contains("eventModeUsed") && e.contains("hasEventMode = false"), "{e}");
    let e = fmu.instantiate(&log, &fmu.token, false, &[3]).unwrap_err();
    assert!(e.contains("providesIntermediateUpdate = false"), "{e}");
    let e = fmu.instantiate(&log, c"{00000000-0000-0000-0000-000000000000}", false, &[]).unwrap_err();
    assert!(e.starts_with("fmi3InstantiateCoSimulation: wrong instantiation token"), "{e}");
    let me = unsafe {
        (fmu.api.fmi3InstantiateModelExchange)(
            c"me".as_ptr(),
            fmu.token.as_ptr(),
            fmu.resources().as_ptr(),
            false,
            true,
            &log as *const Log as *mut c_void,
            logger,
        )
    };
    assert!(me.is_null() && log.last().contains("Model Exchange is not supported"), "{}", log.last());
    let i = fmu.instantiate(&log, &fmu.token, false, &[]).unwrap();
    unsafe { (fmu.api.fmi3FreeInstance)(i) };
}

#[test]
fn fmi3_value_references_time_and_array_sizes() {
    let fmu = Fmu3::load("delayed_pd_paper");
    let log = Log::default();
    let i = fmu.instantiate(&log, &fmu.token, false, &[]).unwrap();
    let (za, time, method) = (fmu.vr("za"), fmu.vr("time"), fmu.vr("solver.method"));
    let api = &fmu.api;
    unsafe {
        assert_eq!((api.fmi3EnterInitializationMode)(i, false, 0.0, 5.0, false, 0.0), OK);
        // time: readable, not settable; solver.method: an Int32, not a Float64
        let mut t = [f64::NAN];
        assert_eq!((api.fmi3GetFloat64)(i, &time, 1, t.as_mut_ptr(), 1), OK);
        assert_eq!(t[0], 5.0, "time before the first step is the start time");
        assert_eq!((api.fmi3SetFloat64)(i, &time, 1, [1.0].as_ptr(), 1), ERROR);
        assert!(log.last().contains("is `time`, the independent variable"), "{}", log.last());
        let mut m = [7];
        assert_eq!((api.fmi3GetInt32)(i, &method, 1, m.as_mut_ptr(), 1), OK);
        assert_eq!(m[0], 0);
        assert_eq!((api.fmi3GetFloat64)(i, &method, 1, t.as_mut_ptr(), 1), ERROR);
        assert!(log.last().contains("for a Float64 variable"), "{}", log.last());
        assert_eq!((api.fmi3GetInt32)(i, &za, 1, m.as_mut_ptr(), 1), ERROR);
        let mut b = [false];
        assert_eq!((api.fmi3GetBoolean)(i, &za, 1, b.as_mut_ptr(), 1), ERROR);
        assert!(log.last().contains("this FMU has no Boolean variables"), "{}", log.last());
        // every variable is a scalar: as many values as value references
        let mut two = [0.0; 2];
        assert_eq!((api.fmi3GetFloat64)(i, &za, 1, two.as_mut_ptr(), 2), ERROR);
        assert!(log.last().contains("nValues = 2"), "{}", log.last());
        // messages name the FMI 3.0 functions
        assert_eq!((api.fmi3SetFloat64)(i, &za, 1, [f64::NAN].as_ptr(), 1), ERROR);
        assert!(log.last().starts_with("fmi3SetFloat64: za"), "{}", log.last());
        assert_eq!((api.fmi3EnterStepMode)(i), ERROR);
        assert!(log.last().contains("it is in Step Mode"), "{}", log.last());
        let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        assert_eq!((api.fmi3DoStep)(i, 5.0, 1e-3, true, &mut e, &mut term, &mut early, &mut last), ERROR);
        assert!(log.last().starts_with("fmi3DoStep is not allowed in state `initialization mode`"), "{}", log.last());
        assert_eq!((api.fmi3SetFloat64)(i, &za, 1, [1e-3].as_ptr(), 1), OK);
        assert_eq!((api.fmi3ExitInitializationMode)(i), OK);
        assert_eq!((api.fmi3DoStep)(i, 5.0, 1e-3, true, &mut e, &mut term, &mut early, &mut last), OK);
        assert!(!e && !term && !early && last == 5.0 + 1e-3, "{e} {term} {early} {last}");
        // a step that does not start where the FMU is: refused, the instance as it was
        assert_eq!((api.fmi3DoStep)(i, 7.0, 1e-3, true, &mut e, &mut term, &mut early, &mut last), ERROR);
        assert!(!term && last == 5.0 + 1e-3);
        assert_eq!((api.fmi3Terminate)(i), OK);
        // fmi3Reset: as newly instantiated, initialisable again from the start
        assert_eq!((api.fmi3Reset)(i), OK);
        assert_eq!((api.fmi3DoStep)(i, 0.0, 1e-3, true, &mut e, &mut term, &mut early, &mut last), ERROR);
        assert!(log.last().contains("not allowed in state `instantiated`"), "{}", log.last());
        assert_eq!((api.fmi3EnterInitializationMode)(i, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!((api.fmi3ExitInitializationMode)(i), OK);
        assert_eq!((api.fmi3GetFloat64)(i, &time, 1, t.as_mut_ptr(), 1), OK);
        assert_eq!(t[0], 0.0);
        (api.fmi3FreeInstance)(i);
    }
}
