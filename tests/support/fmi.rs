//! A small importer for the tests: builds the FMUs with `maglev fmu build`,
//! unzips them and drives the raw FMI 2.0 C ABI through libloading.
#![allow(dead_code, non_snake_case)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;

/// Messages the FMU logged, per instance environment.
#[derive(Default)]
pub struct Log {
    pub messages: Mutex<Vec<(Status, String, String)>>,
}

impl Log {
    pub fn take(&self) -> Vec<(Status, String, String)> {
        std::mem::take(&mut *self.messages.lock().unwrap())
    }
    pub fn last(&self) -> String {
        self.messages.lock().unwrap().last().map(|m| m.2.clone()).unwrap_or_default()
    }
}

/// The logger. FMI declares it variadic; the FMU calls it with the format
/// "%s" and exactly one string argument, which on x86_64 and aarch64 Linux
/// arrives as the sixth integer argument of this non-variadic function.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: *const c_char,
    status: Status,
    category: *const c_char,
    fmt: *const c_char,
    arg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().to_string()
        }
    };
    let text = if s(fmt) == "%s" { s(arg) } else { s(fmt) };
    log.messages.lock().unwrap().push((status, s(category), text));
}

#[repr(C)]
pub struct Callbacks {
    logger: unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, *const c_char),
    allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    env: *mut c_void,
}

/// The FMUs of this build, built once per test process (a child process
/// builds its own: one process never rewrites what another reads).
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = super::scratch::root().join(format!("fmus {}", std::process::id()));
        let exe = env!("CARGO_BIN_EXE_maglev");
        let st = std::process::Command::new(exe).args(["fmu", "build", "--all", "--out"]).arg(&out).status().unwrap();
        assert!(st.success(), "maglev fmu build --all failed (is maglev-fmu built? run the tests with --workspace)");
        out
    })
}

/// The FMI 3.0 FMUs of this build (`--fmi 3`), built once per test process.
pub fn fmu3_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = super::scratch::root().join(format!("fmus3 {}", std::process::id()));
        let exe = env!("CARGO_BIN_EXE_maglev");
        let st = std::process::Command::new(exe)
            .args(["fmu", "build", "--all", "--fmi", "3", "--out"])
            .arg(&out)
            .status()
            .unwrap();
        assert!(st.success(), "maglev fmu build --all --fmi 3 failed (is maglev-fmu built?)");
        out
    })
}

/// Unzips `<id>.fmu` into a fresh scratch folder, removed when the guard drops.
pub fn unzip(id: &str) -> tempfile::TempDir {
    let fmu = fmu_dir().join(format!("{id}.fmu"));
    let dir = super::scratch::dir(&format!("{id} unzipped "));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    z.extract(dir.path()).unwrap();
    dir
}

/// Builds the FMU of a model file's text (`<id>.toml`, model name `id`) with
/// `maglev fmu build` and unzips it; the folder lives as long as the TempDir.
pub fn build_from_text(id: &str, text: &str) -> (tempfile::TempDir, Fmu) {
    let tmp = super::scratch::dir(&format!("{id} from text "));
    let file = tmp.path().join(format!("{id}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = tmp.path().join("fmus");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(["fmu", "build"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "maglev fmu build {}", file.display());
    let dir = tmp.path().join(format!("{id} unzipped"));
    let fmu = std::fs::File::open(out.join(format!("{id}.fmu"))).unwrap();
    zip::ZipArchive::new(fmu).unwrap().extract(&dir).unwrap();
    let fmu = Fmu::open(id, dir);
    (tmp, fmu)
}

/// Reads `guid="..."` from an unzipped FMU.
pub fn guid(dir: &Path) -> String {
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    let i = xml.find("guid=\"").unwrap() + 6;
    xml[i..i + xml[i..].find('"').unwrap()].to_string()
}

/// `file://` URI of a folder, with spaces percent-encoded.
pub fn uri(dir: &Path) -> String {
    format!("file://{}", dir.to_str().unwrap().replace('%', "%25").replace(' ', "%20"))
}

macro_rules! syms {
    ($($name:ident: $ty:ty;)*) => {
        pub struct Api { _lib: libloading::Library, $(pub $name: $ty,)* }
        impl Api {
            pub fn load(path: &Path) -> Api {
                unsafe {
                    let lib = libloading::Library::new(path).unwrap();
                    $(let $name: $ty = *lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()).unwrap_or_else(|e| panic!("{}: {e}", stringify!($name)));)*
                    Api { _lib: lib, $($name,)* }
                }
            }
        }
    };
}

pub type C = *mut c_void;
syms! {
    fmi2GetVersion: unsafe extern "C" fn() -> *const c_char;
    fmi2GetTypesPlatform: unsafe extern "C" fn() -> *const c_char;
    fmi2Instantiate: unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> C;
    fmi2FreeInstance: unsafe extern "C" fn(C);
    fmi2SetDebugLogging: unsafe extern "C" fn(C, c_int, usize, *const *const c_char) -> Status;
    fmi2SetupExperiment: unsafe extern "C" fn(C, c_int, f64, f64, c_int, f64) -> Status;
    fmi2EnterInitializationMode: unsafe extern "C" fn(C) -> Status;
    fmi2ExitInitializationMode: unsafe extern "C" fn(C) -> Status;
    fmi2Terminate: unsafe extern "C" fn(C) -> Status;
    fmi2Reset: unsafe extern "C" fn(C) -> Status;
    fmi2GetReal: unsafe extern "C" fn(C, *const u32, usize, *mut f64) -> Status;
    fmi2SetReal: unsafe extern "C" fn(C, *const u32, usize, *const f64) -> Status;
    fmi2GetInteger: unsafe extern "C" fn(C, *const u32, usize, *mut c_int) -> Status;
    fmi2SetInteger: unsafe extern "C" fn(C, *const u32, usize, *const c_int) -> Status;
    fmi2GetBoolean: unsafe extern "C" fn(C, *const u32, usize, *mut c_int) -> Status;
    fmi2SetBoolean: unsafe extern "C" fn(C, *const u32, usize, *const c_int) -> Status;
    fmi2GetString: unsafe extern "C" fn(C, *const u32, usize, *mut *const c_char) -> Status;
    fmi2SetString: unsafe extern "C" fn(C, *const u32, usize, *const *const c_char) -> Status;
    fmi2GetFMUstate: unsafe extern "C" fn(C, *mut C) -> Status;
    fmi2SetFMUstate: unsafe extern "C" fn(C, C) -> Status;
    fmi2FreeFMUstate: unsafe extern "C" fn(C, *mut C) -> Status;
    fmi2SerializedFMUstateSize: unsafe extern "C" fn(C, C, *mut usize) -> Status;
    fmi2SerializeFMUstate: unsafe extern "C" fn(C, C, *mut c_char, usize) -> Status;
    fmi2DeSerializeFMUstate: unsafe extern "C" fn(C, *const c_char, usize, *mut C) -> Status;
    fmi2GetDirectionalDerivative: unsafe extern "C" fn(C, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> Status;
    fmi2SetRealInputDerivatives: unsafe extern "C" fn(C, *const u32, usize, *const c_int, *const f64) -> Status;
    fmi2GetRealOutputDerivatives: unsafe extern "C" fn(C, *const u32, usize, *const c_int, *mut f64) -> Status;
    fmi2DoStep: unsafe extern "C" fn(C, f64, f64, c_int) -> Status;
    fmi2CancelStep: unsafe extern "C" fn(C) -> Status;
    fmi2GetStatus: unsafe extern "C" fn(C, c_int, *mut Status) -> Status;
    fmi2GetRealStatus: unsafe extern "C" fn(C, c_int, *mut f64) -> Status;
    fmi2GetIntegerStatus: unsafe extern "C" fn(C, c_int, *mut c_int) -> Status;
    fmi2GetBooleanStatus: unsafe extern "C" fn(C, c_int, *mut c_int) -> Status;
    fmi2GetStringStatus: unsafe extern "C" fn(C, c_int, *mut *const c_char) -> Status;
    fmi2EnterEventMode: unsafe extern "C" fn(C) -> Status;
    fmi2NewDiscreteStates: unsafe extern "C" fn(C, *mut c_void) -> Status;
    fmi2EnterContinuousTimeMode: unsafe extern "C" fn(C) -> Status;
    fmi2CompletedIntegratorStep: unsafe extern "C" fn(C, c_int, *mut c_int, *mut c_int) -> Status;
    fmi2SetTime: unsafe extern "C" fn(C, f64) -> Status;
    fmi2SetContinuousStates: unsafe extern "C" fn(C, *const f64, usize) -> Status;
    fmi2GetDerivatives: unsafe extern "C" fn(C, *mut f64, usize) -> Status;
    fmi2GetEventIndicators: unsafe extern "C" fn(C, *mut f64, usize) -> Status;
    fmi2GetContinuousStates: unsafe extern "C" fn(C, *mut f64, usize) -> Status;
    fmi2GetNominalsOfContinuousStates: unsafe extern "C" fn(C, *mut f64, usize) -> Status;
}

/// An unzipped, loaded FMU.
pub struct Fmu {
    pub id: String,
    pub dir: PathBuf,
    pub guid: String,
    pub api: Api,
    /// name -> value reference of the Real variables
    pub vrs: std::collections::HashMap<String, u32>,
    /// The unzipped folder, when the Fmu owns it (`load`): removed after the
    /// library (declared last, dropped last).
    unzipped: Option<tempfile::TempDir>,
}

impl Fmu {
    pub fn load(id: &str) -> Fmu {
        let dir = unzip(id);
        let mut fmu = Fmu::open(id, dir.path().to_path_buf());
        fmu.unzipped = Some(dir);
        fmu
    }

    /// An FMU unzipped into `dir`, its model identifier `id`.
    pub fn open(id: &str, dir: PathBuf) -> Fmu {
        let api = Api::load(&dir.join(format!("binaries/linux64/{id}.so")));
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
        let mut vrs = std::collections::HashMap::new();
        for chunk in xml.split("<ScalarVariable ").skip(1) {
            let attr = |a: &str| {
                let i = chunk.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
                chunk[i..i + chunk[i..].find('"').unwrap()].to_string()
            };
            if chunk.contains("<Real") {
                vrs.insert(attr("name"), attr("valueReference").parse().unwrap());
            }
        }
        Fmu { id: id.to_string(), guid: guid(&dir), dir, api, vrs, unzipped: None }
    }

    pub fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("{} has no variable {name}", self.id))
    }

    /// Instantiates with the FMU's own GUID and resources.
    pub fn instantiate(&self, name: &str) -> Inst<'_> {
        self.instantiate_with(name, &self.guid.clone(), Some(&uri(&self.dir.join("resources"))))
            .expect("instantiation succeeds")
    }

    pub fn instantiate_with(&self, name: &str, guid: &str, resources: Option<&str>) -> Result<Inst<'_>, String> {
        let log = Box::new(Log::default());
        let cb = Box::new(Callbacks {
            logger,
            allocate: None,
            free: None,
            step_finished: None,
            env: &*log as *const Log as *mut c_void,
        });
        let n = CString::new(name).unwrap();
        let g = CString::new(guid).unwrap();
        let r = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            (self.api.fmi2Instantiate)(
                n.as_ptr(),
                1,
                g.as_ptr(),
                r.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &*cb,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(log.last());
        }
        Ok(Inst { fmu: self, c, log, _cb: cb })
    }
}

/// One instance.
pub struct Inst<'a> {
    pub fmu: &'a Fmu,
    pub c: C,
    pub log: Box<Log>,
    _cb: Box<Callbacks>,
}

impl Inst<'_> {
    pub fn api(&self) -> &Api {
        &self.fmu.api
    }
    pub fn setup(&self) -> Status {
        unsafe { (self.api().fmi2SetupExperiment)(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }
    pub fn enter_init(&self) -> Status {
        unsafe { (self.api().fmi2EnterInitializationMode)(self.c) }
    }
    pub fn exit_init(&self) -> Status {
        unsafe { (self.api().fmi2ExitInitializationMode)(self.c) }
    }
    /// setup + enter + set + exit, asserting OK.
    pub fn init(&self, sets: &[(&str, f64)]) {
        assert_eq!(self.setup(), OK, "{}", self.log.last());
        assert_eq!(self.enter_init(), OK, "{}", self.log.last());
        for (k, v) in sets {
            assert_eq!(self.set(k, *v), OK, "{k}: {}", self.log.last());
        }
        assert_eq!(self.exit_init(), OK, "{}", self.log.last());
    }
    pub fn set(&self, name: &str, v: f64) -> Status {
        let vr = self.fmu.vr(name);
        unsafe { (self.api().fmi2SetReal)(self.c, &vr, 1, &v) }
    }
    pub fn get(&self, name: &str) -> f64 {
        let vr = self.fmu.vr(name);
        let mut v = f64::NAN;
        let s = unsafe { (self.api().fmi2GetReal)(self.c, &vr, 1, &mut v) };
        assert_eq!(s, OK, "get {name}: {}", self.log.last());
        v
    }
    pub fn get_all(&self) -> Vec<f64> {
        let vrs: Vec<u32> = (0..self.fmu.vrs.len() as u32).collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(unsafe { (self.api().fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }, OK);
        v
    }
    pub fn step(&self, t: f64, h: f64) -> Status {
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, 0) }
    }
    pub fn get_state(&self) -> C {
        let mut s: C = std::ptr::null_mut();
        assert_eq!(unsafe { (self.api().fmi2GetFMUstate)(self.c, &mut s) }, OK, "{}", self.log.last());
        s
    }
    pub fn set_state(&self, s: C) -> Status {
        unsafe { (self.api().fmi2SetFMUstate)(self.c, s) }
    }
    pub fn free_state(&self, mut s: C) {
        assert_eq!(unsafe { (self.api().fmi2FreeFMUstate)(self.c, &mut s) }, OK);
    }
    pub fn serialize(&self, s: C) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { (self.api().fmi2SerializedFMUstateSize)(self.c, s, &mut n) }, OK);
        let mut buf = vec![0u8; n];
        assert_eq!(unsafe { (self.api().fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr() as *mut c_char, n) }, OK);
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> Result<C, String> {
        let mut s: C = std::ptr::null_mut();
        let st = unsafe {
            (self.api().fmi2DeSerializeFMUstate)(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s)
        };
        if st == OK {
            Ok(s)
        } else {
            Err(self.log.last())
        }
    }
    pub fn terminated(&self) -> bool {
        let mut b = 0;
        assert_eq!(unsafe { (self.api().fmi2GetBooleanStatus)(self.c, 3, &mut b) }, OK);
        b != 0
    }
    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        assert_eq!(unsafe { (self.api().fmi2GetRealStatus)(self.c, 2, &mut t) }, OK);
        t
    }
    /// Steps from `t0` to `t1` with step `h`, returning (t, value of `name`) after each step
    /// and the status that ended the run.
    pub fn run(&self, t0: f64, t1: f64, h: f64, name: &str) -> (Vec<(f64, f64)>, Status) {
        let n = ((t1 - t0) / h).round() as usize;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = t0 + k as f64 * h;
            let s = self.step(t, h);
            if s != OK {
                return (out, s);
            }
            out.push((t0 + (k + 1) as f64 * h, self.get(name)));
        }
        (out, OK)
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.fmi2FreeInstance)(self.c) };
    }
}

/// Runs the `#[ignore]`d test `name` of module `module` (its
/// `module_path!()`) of this test binary in a child process with a time
/// limit, so that a crash or a hang of the FMU under test fails the calling
/// test (with the child's output) instead of the whole run.
pub fn isolated(module: &str, name: &str, limit_s: u64) {
    use std::time::{Duration, Instant};
    // libtest names a test by its path without the crate
    let path = match module.split_once("::") {
        Some((_, inner)) => format!("{inner}::{name}"),
        None => name.to_string(),
    };
    let name = path.as_str();
    let exe = std::env::current_exe().expect("the test binary");
    let log = super::scratch::root().join(format!("isolated {}.log", name.replace(':', "_")));
    let out = std::fs::File::create(&log).expect("a log file");
    let err = out.try_clone().expect("a log file");
    let mut child = std::process::Command::new(exe)
        .args([name, "--exact", "--ignored", "--test-threads", "1"])
        .env(super::scratch::INHERITED, super::scratch::root())
        .stdout(out)
        .stderr(err)
        .spawn()
        .expect("the test binary runs");
    let deadline = Instant::now() + Duration::from_secs(limit_s);
    let status = loop {
        if let Some(st) = child.try_wait().expect("waiting for the child") {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            panic!("{name} did not finish within {limit_s} s (a hang):\n{text}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let _ = std::fs::remove_file(&log);
    assert!(status.success(), "{name} failed in its child process ({status}):\n{text}");
    assert!(text.contains("1 passed"), "{name} did not run:\n{text}");
}
