//! The win64 FMU binaries against the linux64 ones, without Windows.
//!
//! Every FMU of `maglev fmu build --all --platforms linux64,win64`, and one
//! built from a model file (loaded from its `resources/` at run time), runs
//! in the same FMI master (`tests/win64/driver.c`), compiled natively for the
//! `.so` and with mingw-w64 for the `.dll`, which runs under Wine with a
//! Windows resource URI (`file:///Z:/...`, a space in the path as `%20`).
//! Asserted per FMU: the win64 trajectory equals the linux64 one bit for bit
//! (the models' elementary functions are `libm`'s on both, not each
//! platform's C library's), the states saved at the same point are the same
//! bytes, and a state serialised by either binary restores in the other and
//! continues as the uninterrupted run.
//!
//! The FMI 3.0 twins (`--fmi 3`) run in the same driver through the fmi3
//! functions (`--fmi3`, the resource a native path: `Z:\...\resources\` under
//! Wine): asserted per FMU, the win64 trajectory equals the linux64 one and
//! both equal the FMI 2.0 run, bit for bit where the FMI 2.0 platforms agree
//! bit for bit, and an FMI 3.0 state restores across platforms.
//!
//! Needs `x86_64-w64-mingw32-gcc`, Wine (`wine64`) and the win64 library
//! (`scripts/build-win64`). When one is missing the test says which and
//! passes, unless `MAGLEV_WIN64_REQUIRED` is set (`scripts/test-all` sets it
//! when it has built the library): then it fails.

use crate::support::run;

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription, Initial, ScalarVariableElement};

/// Communication points of every run: k * DT for k = 0..=STEPS.
const STEPS: usize = 2000;
const DT: f64 = 1e-3;
/// The state is saved (and restored) at this communication point.
const SAVE_AT: usize = 1000;
/// Inputs step here.
const INPUT_AT: usize = 500;
/// Relative agreement of the two platforms' trajectories: none allowed, the
/// models' elementary functions are the same code on both
/// (`maglev::dynamics::math`), so are the bits.
const REL: f64 = 0.0;
/// Seconds one driver run may take (Wine's first start makes its prefix).
const LIMIT_S: u64 = 240;

struct Tools {
    wine: PathBuf,
    dll: PathBuf,
    work: PathBuf,
    prefix: PathBuf,
    linux_driver: PathBuf,
    win_driver: PathBuf,
}

fn find_wine() -> Option<PathBuf> {
    if let Some(w) = std::env::var_os("WINE") {
        return Some(PathBuf::from(w));
    }
    let mut candidates = vec![PathBuf::from("/usr/lib/wine/wine64")];
    if let Some(path) = std::env::var_os("PATH") {
        for d in std::env::split_paths(&path) {
            candidates.push(d.join("wine64"));
            candidates.push(d.join("wine"));
        }
    }
    candidates.into_iter().find(|p| p.is_file())
}

fn compile(cc: &str, args: &[&str], out: &Path) -> Result<(), String> {
    let mut cmd = Command::new(cc);
    cmd.args(args).arg("-o").arg(out);
    let (ok, _, err) = run::limited(cmd, 120);
    if ok {
        Ok(())
    } else {
        Err(format!("{cc} {args:?} failed: {err}"))
    }
}

/// The drivers and the Wine stand-ins, compiled once per test process.
fn tools() -> Result<&'static Tools, String> {
    static TOOLS: std::sync::OnceLock<Result<Tools, String>> = std::sync::OnceLock::new();
    TOOLS.get_or_init(make_tools).as_ref().map_err(Clone::clone)
}

/// The tools, or None (the test is skipped, saying why) when they are
/// missing and `MAGLEV_WIN64_REQUIRED` is not set.
fn tools_or_skip() -> Option<&'static Tools> {
    match tools() {
        Ok(t) => Some(t),
        Err(why) if std::env::var_os("MAGLEV_WIN64_REQUIRED").is_none() => {
            eprintln!("skipped: {why} (set MAGLEV_WIN64_REQUIRED to make this a failure)");
            None
        }
        Err(why) => panic!("MAGLEV_WIN64_REQUIRED is set, but {why}"),
    }
}

/// The drivers and the Wine stand-ins, compiled into a fresh folder.
fn make_tools() -> Result<Tools, String> {
    let wine = find_wine().ok_or("no Wine (wine64) found; on Debian: apt-get install wine64")?;
    let dll = maglev::fmi::package::default_binary(maglev::fmi::package::Platform::Win64);
    if !dll.is_file() {
        return Err(format!("no win64 library at {}; build it with `bash scripts/build-win64`", dll.display()));
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/win64");
    let s = |f: &str| src.join(f).to_str().expect("a UTF-8 source path").to_string();
    // removed by the last test to end (`Done`): the Wine prefix alone is 0.7 GB
    let work = crate::support::scratch::dir("win64 ").keep();
    let bin = work.join("bin");
    std::fs::create_dir_all(&bin).map_err(|e| e.to_string())?;
    let mingw = "x86_64-w64-mingw32-gcc";
    compile("cc", &["-O2", &s("driver.c"), "-ldl"], &bin.join("driver"))?;
    compile(mingw, &["-O2", &s("driver.c")], &bin.join("driver.exe"))
        .map_err(|e| format!("{e} (is gcc-mingw-w64-x86-64 installed?)"))?;
    // Rust's std imports two DLLs Wine 8 lacks; the stand-ins sit next to the
    // driver, where Windows looks first for the FMU library's imports
    compile(
        mingw,
        &["-O2", "-shared", &s("bcryptprimitives.c"), &s("bcryptprimitives.def"), "-ladvapi32"],
        &bin.join("bcryptprimitives.dll"),
    )?;
    compile(mingw, &["-shared", &s("empty.c"), &s("synch.def")], &bin.join("api-ms-win-core-synch-l1-2-0.dll"))?;
    Ok(Tools {
        wine,
        dll,
        prefix: work.join("wineprefix"),
        linux_driver: bin.join("driver"),
        win_driver: bin.join("driver.exe"),
        work,
    })
}

/// Tests that use the tools; the last of them to end removes the work folder.
const USERS: usize = 2;

/// Held by each test that uses the tools: when the last of the `USERS` ends,
/// passed or failed, the work folder (Wine prefix, FMUs, states) goes.
struct Done;

impl Drop for Done {
    fn drop(&mut self) {
        static ENDED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        if ENDED.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == USERS {
            if let Ok(t) = tools() {
                let _ = std::fs::remove_dir_all(&t.work);
            }
        }
    }
}

/// `Z:\...`: a path of the Linux file system as Wine's programs see it.
fn wine_path(p: &Path) -> String {
    format!("Z:{}", p.to_str().expect("a UTF-8 path").replace('/', "\\"))
}

fn percent(p: &str) -> String {
    p.replace('%', "%25").replace(' ', "%20")
}

/// A run's printed rows (`k t values...`) and, if a step failed, the status line.
#[derive(Debug, PartialEq)]
struct Trajectory {
    rows: Vec<Vec<f64>>,
    end: Option<String>,
}

fn parse(out: &str) -> Trajectory {
    let mut t = Trajectory { rows: Vec::new(), end: None };
    for line in out.lines() {
        if line.starts_with("status") {
            t.end = Some(line.to_string());
        } else {
            t.rows.push(line.split(' ').map(|v| v.parse().expect("a number")).collect());
        }
    }
    t
}

/// The largest difference of `a` and `b`, relative to each column's largest magnitude.
fn deviation(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len(), "rows");
    assert_eq!(a.end, b.end, "how the runs end");
    let cols = a.rows.first().map_or(0, Vec::len);
    let mut worst = 0.0f64;
    for c in 0..cols {
        let scale = a
            .rows
            .iter()
            .chain(&b.rows)
            .map(|r| r[c].abs())
            .filter(|v| v.is_finite())
            .fold(f64::MIN_POSITIVE, f64::max);
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            if ra[c] == rb[c] {
                continue; // an infinite critical delay equals only itself
            }
            assert!(ra[c].is_finite() && rb[c].is_finite(), "column {c}: {} / {}", ra[c], rb[c]);
            worst = worst.max((ra[c] - rb[c]).abs() / scale);
        }
    }
    worst
}

/// One FMU, unzipped: its GUID, folder and the driver's scenario arguments.
struct Unzipped {
    id: String,
    guid: String,
    dir: PathBuf,
    scenario: Vec<String>,
    /// FMI 3.0 (the driver's `--fmi3`, binaries in FMI 3.0's platform folders).
    fmi3: bool,
}

impl Unzipped {
    /// The FMI 3.0 twin of this FMI 2.0 FMU, unzipped: the same GUID (its
    /// instantiation token) and scenario (the Float64 value references are FMI 2.0's).
    fn twin(&self, fmu3: &Path, into: &Path) -> Unzipped {
        let dir = into.join(format!("{} fmi3 unzipped", self.id));
        zip::ZipArchive::new(std::fs::File::open(fmu3).expect("the FMU")).expect("a zip").extract(&dir).expect("unzip");
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml");
        assert!(xml.contains(&format!("instantiationToken=\"{}\"", self.guid)), "{}: the twin's token", self.id);
        Unzipped { id: self.id.clone(), guid: self.guid.clone(), dir, scenario: self.scenario.clone(), fmi3: true }
    }

    /// The library of `platform` in this FMU.
    fn binary(&self, windows: bool) -> PathBuf {
        let folder = match (self.fmi3, windows) {
            (false, false) => "linux64",
            (false, true) => "win64",
            (true, false) => "x86_64-linux",
            (true, true) => "x86_64-windows",
        };
        self.dir.join("binaries").join(folder).join(format!("{}.{}", self.id, if windows { "dll" } else { "so" }))
    }

    /// `--fmi3` for an FMI 3.0 FMU.
    fn version_args(&self) -> Vec<String> {
        if self.fmi3 {
            vec!["--fmi3".into()]
        } else {
            vec![]
        }
    }
}

fn unzip(fmu: &Path, into: &Path) -> Unzipped {
    let id = fmu.file_stem().and_then(|s| s.to_str()).expect("an FMU name").to_string();
    let dir = into.join(format!("{id} unzipped"));
    zip::ZipArchive::new(std::fs::File::open(fmu).expect("the FMU")).expect("a zip").extract(&dir).expect("unzip");
    for p in ["linux64/{id}.so", "win64/{id}.dll"] {
        let f = dir.join("binaries").join(p.replace("{id}", &id));
        assert!(f.is_file(), "{id}: {} missing", f.display());
    }
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml");
    let md: Fmi2ModelDescription = fmi_schema::deserialize(&xml).expect("a valid model description");
    // print every real output; disturb the first state's start; step every input
    let mut outputs = Vec::new();
    let mut scenario = Vec::new();
    let mut disturbed = false;
    let nudge = |v: f64| if v == 0.0 { 1e-4 } else { v * 1.01 };
    for v in md.get_model_variables() {
        let ScalarVariableElement::Real(r) = &v.elem else { continue };
        let vr = v.value_reference;
        match v.causality {
            Causality::Output => {
                outputs.push(vr.to_string());
                if v.initial == Some(Initial::Exact) && !disturbed {
                    scenario.extend(["-s".into(), format!("{vr}={:e}", nudge(r.start.unwrap_or(0.0)))]);
                    disturbed = true;
                }
            }
            Causality::Input => {
                scenario.extend(["-i".into(), format!("{INPUT_AT}:{vr}={:e}", nudge(r.start.unwrap_or(0.0)))]);
            }
            _ => {}
        }
    }
    assert!(disturbed && !outputs.is_empty(), "{id}: no state output");
    scenario.extend(["-o".into(), outputs.join(",")]);
    Unzipped { id, guid: md.guid, dir, scenario, fmi3: false }
}

impl Tools {
    /// The linux64 binary in the native driver.
    fn linux(&self, f: &Unzipped, extra: &[String]) -> Result<String, String> {
        let mut cmd = Command::new(&self.linux_driver);
        let resources = f.dir.join("resources");
        let resource = if f.fmi3 {
            format!("{}/", resources.to_str().expect("UTF-8"))
        } else {
            format!("file://{}", percent(resources.to_str().expect("UTF-8")))
        };
        cmd.arg(f.binary(false)).arg(&f.guid).arg(resource).arg(STEPS.to_string()).arg(DT.to_string());
        cmd.args(&f.scenario).args(f.version_args()).args(extra);
        let (ok, out, err) = run::limited(cmd, LIMIT_S);
        if ok {
            Ok(out)
        } else {
            Err(err)
        }
    }

    /// The win64 binary in the mingw driver under Wine, with a Windows resource URI.
    /// Wine's own transport can fail between runs (a client meets its
    /// wineserver while that shuts down after the previous run: "wine client
    /// error: ... Connection reset by peer"); such a run, which never reached
    /// the FMU, is run again, at most twice. The driver's result is deterministic.
    fn windows(&self, f: &Unzipped, uri: Option<&str>, extra: &[String]) -> Result<String, String> {
        let mut last = Err(String::new());
        for _ in 0..3 {
            last = self.windows_once(f, uri, extra);
            match &last {
                Err(e) if e.contains("wine client error") => continue,
                _ => break,
            }
        }
        last
    }

    fn windows_once(&self, f: &Unzipped, uri: Option<&str>, extra: &[String]) -> Result<String, String> {
        let mut cmd = Command::new(&self.wine);
        let dll = f.binary(true);
        let resources = f.dir.join("resources");
        let uri = uri.map(str::to_string).unwrap_or_else(|| {
            if f.fmi3 {
                format!("{}\\", wine_path(&resources))
            } else {
                format!("file:///Z:{}", percent(resources.to_str().expect("UTF-8")))
            }
        });
        cmd.env("WINEPREFIX", &self.prefix)
            .env("WINEDEBUG", "-all")
            // no Mono or Gecko installers when the prefix is made
            .env("WINEDLLOVERRIDES", "mscoree,mshtml=")
            .arg(&self.win_driver)
            .arg(wine_path(&dll))
            .arg(&f.guid)
            .arg(uri)
            .arg(STEPS.to_string())
            .arg(DT.to_string())
            .args(&f.scenario)
            .args(f.version_args())
            .args(extra);
        let (ok, out, err) = run::limited(cmd, LIMIT_S);
        if ok {
            Ok(out)
        } else {
            Err(err)
        }
    }
}

fn save(k: usize, file: &str) -> Vec<String> {
    vec!["--save".into(), k.to_string(), file.into()]
}

fn restore(file: &str, k: usize) -> Vec<String> {
    vec!["--restore".into(), file.into(), k.to_string()]
}

fn tail(t: &Trajectory, from_k: usize) -> Trajectory {
    Trajectory { rows: t.rows.iter().filter(|r| r[0] as usize >= from_k).cloned().collect(), end: t.end.clone() }
}

#[test]
fn win64_binaries_equal_linux64_under_wine() {
    let _done = Done;
    let Some(tools) = tools_or_skip() else { return };
    eprintln!("win64 library {} under {}", tools.dll.display(), tools.wine.display());
    // a space in every path: the URIs carry %20
    let out = tools.work.join("fmus with space");
    let user_model = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/delayed_oscillator.toml");
    let built = |args: &[&str]| {
        let mut a = vec!["fmu", "build", "--platforms", "linux64,win64", "--binary-win64"];
        let dll = tools.dll.to_str().expect("UTF-8").to_string();
        a.push(&dll);
        a.extend_from_slice(&["--out", out.to_str().expect("UTF-8")]);
        a.extend_from_slice(args);
        let (ok, stdout, err) = run::maglev_in(Path::new(env!("CARGO_MANIFEST_DIR")), &a);
        assert!(ok, "maglev fmu build {args:?}: {err}");
        stdout.lines().map(PathBuf::from).collect::<Vec<_>>()
    };
    let mut fmus = built(&["--all"]);
    fmus.extend(built(&[user_model.to_str().expect("UTF-8")]));
    assert!(fmus.len() >= 7, "{fmus:?}");
    let out3 = tools.work.join("fmi3 fmus with space");
    let built3 = |args: &[&str]| {
        let dll = tools.dll.to_str().expect("UTF-8").to_string();
        let mut a = vec!["fmu", "build", "--fmi", "3", "--platforms", "linux64,win64", "--binary-win64", &dll];
        a.extend_from_slice(&["--out", out3.to_str().expect("UTF-8")]);
        a.extend_from_slice(args);
        let (ok, _, err) = run::maglev_in(Path::new(env!("CARGO_MANIFEST_DIR")), &a);
        assert!(ok, "maglev fmu build --fmi 3 {args:?}: {err}");
    };
    built3(&["--all"]);
    built3(&[user_model.to_str().expect("UTF-8")]);

    for fmu in &fmus {
        let f = unzip(fmu, &tools.work);
        let f3 = f.twin(&out3.join(fmu.file_name().expect("an FMU file")), &tools.work);
        let state = |who: &str| tools.work.join(format!("{}.{who}.state", f.id)).to_str().expect("UTF-8").to_string();
        let (l_state, w_state) = (state("linux"), state("windows"));
        let linux = parse(&tools.linux(&f, &save(SAVE_AT, &l_state)).unwrap_or_else(|e| panic!("{}: {e}", f.id)));
        let win_state = wine_path(Path::new(&w_state));
        let windows =
            parse(&tools.windows(&f, None, &save(SAVE_AT, &win_state)).unwrap_or_else(|e| panic!("{}: {e}", f.id)));
        assert_eq!(linux.rows.len(), STEPS + 1, "{}: {:?}", f.id, linux.end);
        // the scenario moves the outputs: equal trajectories are not two constants
        let moves = (2..linux.rows[0].len()).any(|c| linux.rows.iter().any(|r| r[c] != linux.rows[0][c]));
        assert!(moves, "{}: the outputs never change", f.id);
        let d = deviation(&linux, &windows);
        assert!(d <= REL, "{}: win64 differs from linux64 by {d:e} (relative)", f.id);

        // a Linux state continued on Windows, and back
        let l_bytes = std::fs::read(&l_state).expect("the Linux state");
        let w_bytes = std::fs::read(&w_state).expect("the Windows state");
        assert_eq!(l_bytes, w_bytes, "{}: the two platforms' states are the same bytes", f.id);
        let on_windows = parse(
            &tools
                .windows(&f, None, &restore(&wine_path(Path::new(&l_state)), SAVE_AT))
                .unwrap_or_else(|e| panic!("{}: restoring the Linux state on Windows: {e}", f.id)),
        );
        let on_linux = parse(
            &tools
                .linux(&f, &restore(&w_state, SAVE_AT))
                .unwrap_or_else(|e| panic!("{}: restoring the Windows state on Linux: {e}", f.id)),
        );
        let d_lw = deviation(&tail(&linux, SAVE_AT), &on_windows);
        let d_wl = deviation(&tail(&windows, SAVE_AT), &on_linux);
        assert!(d_lw <= REL && d_wl <= REL, "{}: restored runs differ by {d_lw:e} / {d_wl:e}", f.id);
        eprintln!(
            "{}: win64 - linux64 {d:.1e}; Linux state on Windows {d_lw:.1e}, Windows state on Linux {d_wl:.1e}; state {} bytes, {}",
            f.id,
            l_bytes.len(),
            if l_bytes == w_bytes { "bit-identical" } else { "differing in rounding" }
        );

        // the FMI 3.0 twin: the same runs through the fmi3 functions
        let state3 =
            |who: &str| tools.work.join(format!("{}.{who}.fmi3.state", f.id)).to_str().expect("UTF-8").to_string();
        let (l3_state, w3_state) = (state3("linux"), state3("windows"));
        let linux3 =
            parse(&tools.linux(&f3, &save(SAVE_AT, &l3_state)).unwrap_or_else(|e| panic!("{} fmi3: {e}", f.id)));
        let windows3 = parse(
            &tools
                .windows(&f3, None, &save(SAVE_AT, &wine_path(Path::new(&w3_state))))
                .unwrap_or_else(|e| panic!("{} fmi3 on Windows: {e}", f.id)),
        );
        assert_eq!(linux3, linux, "{}: FMI 3.0 on linux64 is the FMI 2.0 run, bit for bit", f.id);
        assert_eq!(windows3, windows, "{}: FMI 3.0 on win64 is the FMI 2.0 run, bit for bit", f.id);
        let on_windows3 = parse(
            &tools
                .windows(&f3, None, &restore(&wine_path(Path::new(&l3_state)), SAVE_AT))
                .unwrap_or_else(|e| panic!("{}: restoring the Linux FMI 3.0 state on Windows: {e}", f.id)),
        );
        assert_eq!(on_windows3, on_windows, "{}: the Linux state continued on Windows through FMI 3.0", f.id);
        assert_eq!(std::fs::read(&l3_state).expect("the state"), l_bytes, "{}: the same state bytes", f.id);
        for d in [&f.dir, &f3.dir] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

/// The Windows decoding of resource URIs in the win64 binary: a POSIX URI is
/// refused with the reason, through the importer's logger.
#[test]
fn win64_binary_refuses_a_posix_resource_uri() {
    let _done = Done;
    let Some(tools) = tools_or_skip() else { return };
    let out = tools.work.join("fmus");
    let user_model = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/delayed_oscillator.toml");
    let dll = tools.dll.to_str().expect("UTF-8").to_string();
    let (ok, stdout, err) = run::maglev_in(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        &[
            "fmu",
            "build",
            "--platforms",
            "win64,linux64",
            "--binary-win64",
            &dll,
            "--out",
            out.to_str().expect("UTF-8"),
            user_model.to_str().expect("UTF-8"),
        ],
    );
    assert!(ok, "{err}");
    let f = unzip(Path::new(stdout.lines().next().expect("an FMU")), &tools.work);
    let posix = format!("file://{}", percent(f.dir.join("resources").to_str().expect("UTF-8")));
    let err = tools.windows(&f, Some(&posix), &[]).expect_err("a POSIX URI on Windows");
    assert!(err.contains("has no drive letter"), "{err}");
    assert!(err.contains("fmi2Instantiate returned NULL"), "{err}");
}
