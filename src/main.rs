//! The `maglev` command line.

use std::io::Write as _;
use std::process::ExitCode;

/// `print!` that ends the program quietly when stdout is closed (`maglev ... | head`).
macro_rules! say {
    ($($arg:tt)*) => {{
        let mut out = std::io::stdout().lock();
        if write!(out, $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `println!` with the same behaviour.
macro_rules! sayln {
    ($($arg:tt)*) => {{
        let mut out = std::io::stdout().lock();
        if writeln!(out, $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "maglev", version, about = "Maglev levitation dynamics: generated models, analysis, FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the Rust code generated for a model file.
    Gen {
        /// Path to a model description (TOML).
        file: String,
    },
    /// Recompute the papers' numbers from the generated models, and write the stability charts.
    Reproduce {
        /// Folder for the charts (CSV and SVG).
        #[arg(long, default_value = "out/figures")]
        figures: String,
    },
    /// List the built-in models and their variants.
    Models,
    /// Build FMI 2.0 Co-Simulation FMUs.
    Fmu {
        #[command(subcommand)]
        command: FmuCommand,
    },
    /// Bifurcation analysis.
    Analyze {
        #[command(subcommand)]
        command: AnalyzeCommand,
    },
    /// Simulate a model from its equilibrium (or a state set with --set) by the method of steps.
    Simulate(SimulateArgs),
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Write a cross-check tree (fmi-cross-check layout) with reference results for every FMU.
    CrossCheck {
        /// Root of the vendor tree.
        #[arg(long, default_value = "out/cross-check")]
        out: String,
        /// The maglev-fmu shared library (default: libmaglev_fmu.so next to this executable).
        #[arg(long)]
        binary: Option<String>,
    },
    /// Write DIR/<modelIdentifier>.fmu for a model file (every variant) or for every model (--all).
    Build {
        /// Model file (its model must be compiled into this build) or model name.
        model: Option<String>,
        /// Build every model and variant.
        #[arg(long)]
        all: bool,
        /// Output folder.
        #[arg(long, default_value = "out/fmus")]
        out: String,
        /// The maglev-fmu shared library (default: libmaglev_fmu.so next to this executable).
        #[arg(long)]
        binary: Option<String>,
    },
}

#[derive(Subcommand)]
enum AnalyzeCommand {
    /// Periodic responses of a forced model by harmonic balance along the forcing frequency.
    Ihb {
        model: String,
        #[arg(long)]
        variant: Option<String>,
        /// The frequency parameter (Hz), swept over --range.
        #[arg(long, default_value = "f")]
        param: String,
        #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
        range: Vec<f64>,
        /// Natural continuation on this many equally spaced frequencies
        /// (default: arc-length continuation, which follows folds).
        #[arg(long)]
        points: Option<usize>,
        /// Harmonics per state (with arc-length continuation: the first number tried, raised until
        /// the largest response changes by less than 1e-6 with two more).
        #[arg(long, default_value_t = 6)]
        harmonics: usize,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Floquet multipliers of the periodic response of a forced model, or of the periodic orbit
    /// of an autonomous one near a Hopf point in --param, by two discretisations.
    Floquet {
        model: String,
        #[arg(long)]
        variant: Option<String>,
        /// The forcing-frequency parameter (Hz) of a forced model.
        #[arg(long, default_value = "f")]
        forcing: String,
        /// For an autonomous model: the parameter of the Hopf point the orbit is born at.
        #[arg(long)]
        param: Option<String>,
        /// Chebyshev nodes of the collocation.
        #[arg(long, default_value_t = 16)]
        nodes: usize,
        /// Stages per delay of the paper's finite-difference approximation (also run with twice as
        /// many, and extrapolated).
        #[arg(long, default_value_t = 50)]
        stages: usize,
        /// How many multipliers to print.
        #[arg(long, default_value_t = 6)]
        count: usize,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// The delay at which the periodic response of a forced model loses stability (Floquet), or
    /// at which the equilibrium of an autonomous model does (Hopf).
    CriticalDelay {
        model: String,
        #[arg(long)]
        variant: Option<String>,
        /// The delay parameter.
        #[arg(long)]
        delay: String,
        /// Search range, s (default: 0 to 0.1 s, starting just above 0).
        #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
        range: Option<Vec<f64>>,
        /// The forcing-frequency parameter (Hz) of a forced model.
        #[arg(long, default_value = "f")]
        forcing: String,
        /// Grid steps that bracket the crossing.
        #[arg(long, default_value_t = 40)]
        samples: usize,
        /// Chebyshev nodes of the collocation.
        #[arg(long, default_value_t = 12)]
        nodes: usize,
        /// Also find it with the paper's finite differences (N and 2N stages, extrapolated).
        #[arg(long, value_name = "N")]
        check: Option<usize>,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Hopf points of the equilibrium in one parameter, with the normal form of the cycle.
    Hopf {
        /// Model name (see `maglev models`) or its model file.
        model: String,
        #[arg(long)]
        variant: Option<String>,
        /// The bifurcation parameter.
        #[arg(long)]
        param: String,
        /// Search range (default: half to twice the parameter's value).
        #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
        range: Option<Vec<f64>>,
        /// NAME=VALUE for the other parameters (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Parameter samples used to bracket crossings.
        #[arg(long, default_value_t = 40)]
        samples: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Model name (see `maglev models`) or its model file.
    model: String,
    /// Variant (default: the model's first).
    #[arg(long)]
    variant: Option<String>,
    /// NAME=VALUE for a parameter, an initial state or an input (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// End time, s.
    #[arg(long)]
    stop: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = 1e-3)]
    dt: f64,
    /// Relative tolerance of the adaptive Dormand-Prince method.
    #[arg(long, default_value_t = 1e-6)]
    rtol: f64,
    /// Absolute tolerance (SI units of the states).
    #[arg(long, default_value_t = 1e-9)]
    atol: f64,
    /// Use fixed-step RK4 with this step (s) instead.
    #[arg(long)]
    rk4: Option<f64>,
    /// Write the trajectory (time, states, outputs) to this CSV file.
    #[arg(long)]
    csv: Option<String>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Gen { file } => match maglev_gen::generate_file(&file) {
            Ok(g) => {
                say!("{}", g.code);
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("{e}");
                ExitCode::FAILURE
            }
        },
        Command::Reproduce { figures } => {
            say!("{}", maglev::report::report());
            match maglev::report::figures(std::path::Path::new(&figures)) {
                Ok(s) => {
                    say!("{s}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Simulate(a) => match simulate(&a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Fmu { command: FmuCommand::CrossCheck { out, binary } } => {
            let binary = binary.map(std::path::PathBuf::from).unwrap_or_else(maglev::fmi::package::default_binary);
            match maglev::fmi::crosscheck::write_tree(maglev::dynamics::models::ALL, &binary, std::path::Path::new(&out)) {
                Ok(dirs) => {
                    for d in dirs {
                        sayln!("{}", d.display());
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Fmu { command: FmuCommand::Build { model, all, out, binary } } => match fmu_build(model.as_deref(), all, &out, binary.as_deref()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Analyze { command: AnalyzeCommand::Ihb { model, variant, param, range, points, harmonics, set, json } } => {
            match analyze_ihb(&model, variant.as_deref(), &param, &range, points, harmonics, &set, json) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Analyze { command: AnalyzeCommand::Floquet { model, variant, forcing, param, nodes, stages, count, set, json } } => {
            match analyze_floquet(&model, variant.as_deref(), &forcing, param.as_deref(), nodes, stages, count, &set, json) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Analyze { command: AnalyzeCommand::CriticalDelay { model, variant, delay, range, forcing, samples, nodes, check, set, json } } => {
            match analyze_critical(&model, variant.as_deref(), &delay, range.as_deref(), &forcing, samples, nodes, check, &set, json) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Analyze { command: AnalyzeCommand::Hopf { model, variant, param, range, set, samples, json } } => {
            match analyze_hopf(&model, variant.as_deref(), &param, range.as_deref(), &set, samples, json) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Models => {
            for m in maglev::dynamics::models::ALL {
                let i = m.info();
                sayln!("{:<24} {} states, {} delays, {} inputs  {}", i.full_name(), i.n_states(), i.n_delays(), i.inputs.len(), i.description);
            }
            ExitCode::SUCCESS
        }
    }
}

#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Scenario(#[from] maglev::dynamics::scenario::ScenarioError),
    #[error(transparent)]
    Sim(#[from] maglev::dynamics::dde::SimError),
    #[error("cannot write {0}: {1}")]
    Write(String, std::io::Error),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Package(#[from] maglev::fmi::package::PackageError),
    #[error(transparent)]
    Hopf(#[from] maglev::analysis::hopf::HopfError),
    #[error(transparent)]
    Ihb(#[from] maglev::analysis::ihb::IhbError),
    #[error(transparent)]
    Floquet(#[from] maglev::analysis::floquet::FloquetError),
    #[error(transparent)]
    Critical(#[from] maglev::analysis::critical::CriticalError),
}

#[allow(clippy::too_many_arguments)]
fn analyze_ihb(model: &str, variant: Option<&str>, param: &str, range: &[f64], points: Option<usize>, harmonics: usize, set: &[String], json: bool) -> Result<(), CliError> {
    let m = maglev::dynamics::scenario::find_model(model, variant)?;
    let sc = maglev::dynamics::scenario::Scenario::new(m, set)?;
    let info = m.info();
    let fi = info.param_index(param).ok_or_else(|| CliError::Usage(format!("`{param}` is not a parameter of {}", info.full_name())))?;
    if range.len() != 2 || !(range[1] > range[0] && range[0] > 0.0) || points.is_some_and(|n| n < 2) || harmonics < 1 {
        return Err(CliError::Usage("--range LO HI needs 0 < LO < HI, --points at least 2, --harmonics at least 1".into()));
    }
    let sweep = match points {
        Some(points) => {
            let fs: Vec<f64> = (0..points).map(|k| range[0] + (range[1] - range[0]) * k as f64 / (points - 1) as f64).collect();
            maglev::analysis::ihb::sweep(m, &sc.params, fi, &fs, harmonics)?
        }
        None => maglev::analysis::ihb::trace_converged(m, &sc.params, fi, range[0], range[1], 1e-6, 24, maglev::analysis::ihb::TraceOptions { harmonics, ..Default::default() })?,
    };
    // stability of every point (Chebyshev collocation, 12 nodes)
    let radius: Vec<f64> = sweep
        .iter()
        .map(|s| {
            let mut q = sc.params.clone();
            q[fi] = s.frequency;
            maglev::analysis::floquet::PeriodicSystem::of_response(m, &q, &s.response).multipliers(maglev::analysis::floquet::Discretisation::Chebyshev { nodes: 12 }).map(|mu| mu.spectral_radius())
        })
        .collect::<Result<_, _>>()?;
    let method = if points.is_some() { "natural" } else { "arc-length" };
    if json {
        let pts: Vec<serde_json::Value> = sweep
            .iter()
            .zip(&radius)
            .map(|(s, rho)| {
                let amp: serde_json::Map<String, serde_json::Value> = info.states.iter().zip(&s.response.amplitude).map(|(q, a)| (q.name.to_string(), serde_json::json!(a))).collect();
                let mean: serde_json::Map<String, serde_json::Value> = info.states.iter().zip(&s.response.mean).map(|(q, a)| (q.name.to_string(), serde_json::json!(a))).collect();
                serde_json::json!({"frequency": s.frequency, "amplitude": amp, "mean": mean, "harmonics": s.response.harmonics, "spectral_radius": rho, "stable": *rho < 1.0})
            })
            .collect();
        let v = serde_json::json!({"model": info.name, "variant": info.variant, "param": param, "continuation": method, "points": pts});
        sayln!("{}", serde_json::to_string_pretty(&v).expect("JSON values serialise"));
        return Ok(());
    }
    let used = sweep.first().map_or(harmonics, |s| s.response.harmonics);
    sayln!("Periodic response of {} by harmonic balance ({used} harmonics, {method} continuation), half peak-to-peak amplitude:", info.full_name());
    let head: Vec<String> = info.states.iter().map(|s| format!("{} [{}]", s.name, s.unit)).collect();
    sayln!("  {:>12} {} {:>12}", format!("{param} [Hz]"), head.iter().map(|h| format!("{h:>16}")).collect::<String>(), "|mu|max");
    for (s, rho) in sweep.iter().zip(&radius) {
        sayln!("  {:>12.4} {} {:>12.6}{}", s.frequency, s.response.amplitude.iter().map(|a| format!("{a:>16.6e}")).collect::<String>(), rho, if *rho < 1.0 { "" } else { "  unstable" });
    }
    Ok(())
}

fn multipliers_json(mu: &[maglev::dynamics::model::C64], count: usize) -> serde_json::Value {
    serde_json::json!(mu.iter().take(count).map(|z| [z.re, z.im]).collect::<Vec<_>>())
}

fn state_map(info: &maglev::dynamics::model::ModelInfo, v: &[f64]) -> serde_json::Map<String, serde_json::Value> {
    info.states.iter().zip(v).map(|(q, a)| (q.name.to_string(), serde_json::json!(a))).collect()
}

#[allow(clippy::too_many_arguments)]
fn analyze_floquet(model: &str, variant: Option<&str>, forcing: &str, param: Option<&str>, nodes: usize, stages: usize, count: usize, set: &[String], json: bool) -> Result<(), CliError> {
    use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
    let m = maglev::dynamics::scenario::find_model(model, variant)?;
    let sc = maglev::dynamics::scenario::Scenario::new(m, set)?;
    let info = m.info();
    let p = sc.params.clone();
    // the periodic solution: forced response, or orbit near a Hopf point
    let (response, autonomous) = match (info.param_index(forcing), param) {
        (Some(fi), None) => {
            let f = p[fi];
            if !(f > 0.0 && f.is_finite()) {
                return Err(CliError::Usage(format!("the forcing frequency {forcing} = {f} Hz must be positive")));
            }
            (maglev::analysis::ihb::converged(m, &p, 2.0 * std::f64::consts::PI * f, 1e-9, 24)?, false)
        }
        (_, Some(name)) => (orbit_near_hopf(m, &p, name)?, true),
        (None, None) => {
            return Err(CliError::Usage(format!("{} has no forcing parameter `{forcing}`; for a periodic orbit name the parameter of its Hopf point with --param", info.full_name())));
        }
    };
    let sys = PeriodicSystem::of_response(m, &p, &response);
    let cheb = sys.multipliers(Discretisation::Chebyshev { nodes })?;
    let fd1 = sys.multipliers(Discretisation::FiniteDifference { stages })?;
    let fd2 = sys.multipliers(Discretisation::FiniteDifference { stages: 2 * stages })?;
    let verdict = |mu: &maglev::analysis::floquet::Multipliers| if autonomous { mu.nontrivial().1.first().map_or(0.0, |z| z.norm()) } else { mu.spectral_radius() };
    let (rc, r1, r2) = (verdict(&cheb), verdict(&fd1), verdict(&fd2));
    let rex = maglev::analysis::critical::richardson(r1, r2);
    let trivial = autonomous.then(|| (cheb.nontrivial().0 - 1.0).norm());
    if json {
        let v = serde_json::json!({
            "model": info.name,
            "variant": info.variant,
            "kind": if autonomous { "orbit" } else { "forced response" },
            "period": response.period(),
            "harmonics": response.harmonics,
            "amplitude": state_map(info, &response.amplitude),
            "mean": state_map(info, &response.mean),
            "multipliers": multipliers_json(&cheb.values, count),
            "largest": rc,
            "stable": rc < 1.0,
            "trivial_error": trivial,
            "chebyshev": {"nodes": nodes, "largest": rc},
            "finite_difference": {"stages": [stages, 2 * stages], "largest": [r1, r2], "extrapolated": rex, "multipliers": multipliers_json(&fd2.values, count)},
        });
        sayln!("{}", serde_json::to_string_pretty(&v).expect("JSON values serialise"));
        return Ok(());
    }
    let what = if autonomous { "periodic orbit" } else { "periodic response" };
    sayln!("Floquet multipliers of the {what} of {} (period {:.6} s, {} harmonics):", info.full_name(), response.period(), response.harmonics);
    for (q, (a, mu)) in info.states.iter().zip(response.amplitude.iter().zip(&response.mean)) {
        sayln!("  {:<10} amplitude {a:.6e} {u}, mean {mu:.6e} {u}", q.name, u = q.unit);
    }
    sayln!("  {:>4} {:>28} {:>14}", "", "multiplier (Chebyshev)", "modulus");
    for (k, z) in cheb.values.iter().take(count).enumerate() {
        sayln!("  {:>4} {:>28} {:>14.9}", k + 1, format!("{:.9} {:+.9}i", z.re, z.im), z.norm());
    }
    if let Some(e) = trivial {
        sayln!("  trivial multiplier |mu - 1| = {e:.2e}; largest of the others:");
    } else {
        sayln!("  largest modulus:");
    }
    sayln!("    Chebyshev collocation, {nodes} nodes:          {rc:.9}");
    sayln!("    finite differences (Wu et al. eqs. 29-32), N = {stages}: {r1:.9}, N = {}: {r2:.9}, extrapolated {rex:.9}", 2 * stages);
    sayln!("  {}", if rc < 1.0 { "stable" } else { "unstable" });
    Ok(())
}

/// The periodic orbit of an autonomous model near the Hopf point in `name`
/// closest to its current value: a guess from the eigenvector and the normal
/// form's amplitude, then harmonic balance with the frequency unknown.
fn orbit_near_hopf(m: &'static dyn maglev::dynamics::model::Model, p: &[f64], name: &str) -> Result<maglev::analysis::ihb::Response, CliError> {
    let t = maglev::analysis::hopf::Tracker::new(m, p, name)?;
    let v = p[t.index];
    let (lo, hi) = if v > 0.0 { (0.5 * v, 1.5 * v) } else { (-1.0, 1.0) };
    let hs = t.crossings(lo, hi, 40)?;
    let h = hs.iter().min_by(|a, b| (a.critical - v).abs().total_cmp(&(b.critical - v).abs())).ok_or_else(|| CliError::Usage(format!("no Hopf point in {name} within [{lo}, {hi}]")))?;
    if (v > h.critical) != h.above {
        return Err(CliError::Usage(format!(
            "{name} = {v} is on the side of the Hopf point at {} without cycles ({}: they exist {})",
            h.critical,
            h.direction.name(),
            if h.above { "above" } else { "below" }
        )));
    }
    let state = (0..h.q.len()).max_by(|&a, &b| (h.q[a].norm() / h.amplitude[a].max(1e-300)).total_cmp(&(h.q[b].norm() / h.amplitude[b].max(1e-300)))).unwrap_or(0);
    let amp = h.amplitude[state] * (v - h.critical).abs().sqrt();
    Ok(maglev::analysis::ihb::orbit(m, p, &maglev::analysis::ihb::hopf_guess(h, state, amp, 7), state)?)
}

#[allow(clippy::too_many_arguments)]
fn analyze_critical(model: &str, variant: Option<&str>, delay: &str, range: Option<&[f64]>, forcing: &str, samples: usize, nodes: usize, check: Option<usize>, set: &[String], json: bool) -> Result<(), CliError> {
    use maglev::analysis::floquet::Discretisation;
    let m = maglev::dynamics::scenario::find_model(model, variant)?;
    let sc = maglev::dynamics::scenario::Scenario::new(m, set)?;
    let info = m.info();
    let di = info.param_index(delay).filter(|i| info.delays.contains(i)).ok_or_else(|| {
        CliError::Usage(format!("`{delay}` is not a delay of {} (delays: {})", info.full_name(), info.delays.iter().map(|&i| info.params[i].name).collect::<Vec<_>>().join(", ")))
    })?;
    let (lo, hi) = match range {
        Some(r) if r.len() == 2 && r[0] >= 0.0 && r[1] > r[0] => (r[0], r[1]),
        Some(_) => return Err(CliError::Usage("--range LO HI needs 0 <= LO < HI".into())),
        None => (1e-4, 0.1),
    };
    // the equilibrium's critical delay (spectral method), for comparison or as the answer
    let eq = maglev::analysis::hopf::Tracker::new(m, &sc.params, delay)?.crossings(lo, hi, samples.max(10)).ok().and_then(|v| v.into_iter().next());
    let forced = info.param_index(forcing);
    let mut out = serde_json::json!({
        "model": info.name,
        "variant": info.variant,
        "delay": delay,
        "range": [lo, hi],
        "equilibrium_critical": eq.as_ref().map(|h| h.critical),
        "equilibrium_omega": eq.as_ref().map(|h| h.omega),
    });
    let mut lines = Vec::new();
    match forced {
        Some(fi) => {
            let d = Discretisation::Chebyshev { nodes };
            let c = maglev::analysis::critical::critical_delay(m, &sc.params, fi, di, lo, hi, samples, 1e-10, d)?;
            out["kind"] = serde_json::json!("forced response");
            out["method"] = serde_json::json!(format!("floquet, chebyshev collocation with {nodes} nodes"));
            out["critical"] = serde_json::json!(c.as_ref().map(|c| c.delay));
            match &c {
                Some(c) => {
                    out["multiplier"] = serde_json::json!([c.multiplier.re, c.multiplier.im]);
                    out["amplitude"] = serde_json::Value::Object(state_map(info, &c.response.amplitude));
                    lines.push(format!("The periodic response of {} loses stability at {delay} = {:.9} s", info.full_name(), c.delay));
                    lines.push(format!("  (largest Floquet multiplier {:.6} {:+.6}i crosses the unit circle; response amplitude {:.6e} {})", c.multiplier.re, c.multiplier.im, c.response.amplitude[0], info.states[0].unit));
                    if let Some(n) = check {
                        eprintln!("checking with finite differences, N = {n} and {} stages ...", 2 * n);
                        let (a, b) = (0.98 * c.delay, 1.02 * c.delay);
                        let fd = |n| -> Result<Option<f64>, CliError> { Ok(maglev::analysis::critical::critical_delay(m, &sc.params, fi, di, a, b, 1, 1e-10, Discretisation::FiniteDifference { stages: n })?.map(|c| c.delay)) };
                        let (f1, f2) = (fd(n)?, fd(2 * n)?);
                        let ex = f1.zip(f2).map(|(x, y)| maglev::analysis::critical::richardson(x, y));
                        out["finite_difference"] = serde_json::json!({"stages": [n, 2 * n], "critical": [f1, f2], "extrapolated": ex});
                        let show = |v: Option<f64>| v.map_or("none in +-2 %".to_string(), |x| format!("{x:.9}"));
                        lines.push(format!("  finite differences (Wu et al. eqs. 29-32): N = {n}: {}, N = {}: {}, extrapolated {} s", show(f1), 2 * n, show(f2), show(ex)));
                    }
                }
                None => lines.push(format!("The periodic response of {} does not lose stability for {delay} in [{lo}, {hi}] s (stable throughout, or unstable from the start)", info.full_name())),
            }
        }
        None => {
            out["kind"] = serde_json::json!("equilibrium");
            out["method"] = serde_json::json!("hopf, spectral method");
            out["critical"] = serde_json::json!(eq.as_ref().map(|h| h.critical));
            lines.push(format!("{} has no forcing `{forcing}`: its equilibrium is the response.", info.full_name()));
        }
    }
    match &eq {
        Some(h) => lines.push(format!("The equilibrium alone (spectral method) loses stability at {delay} = {:.9} s, omega = {:.6} rad/s.", h.critical, h.omega)),
        None => lines.push(format!("The equilibrium has no Hopf point for {delay} in [{lo}, {hi}] s.")),
    }
    if json {
        sayln!("{}", serde_json::to_string_pretty(&out).expect("JSON values serialise"));
    } else {
        for l in lines {
            sayln!("{l}");
        }
    }
    Ok(())
}

fn hopf_json(h: &maglev::analysis::hopf::HopfPoint, info: &maglev::dynamics::model::ModelInfo) -> serde_json::Value {
    let amp: serde_json::Map<String, serde_json::Value> = info.states.iter().zip(&h.amplitude).map(|(s, a)| (s.name.to_string(), serde_json::json!(a))).collect();
    serde_json::json!({
        "model": info.name,
        "variant": info.variant,
        "param": h.param,
        "critical": h.critical,
        "omega": h.omega,
        "period": h.period,
        "dlambda_dparam": [h.dlambda.re, h.dlambda.im],
        "c1": [h.c1.re, h.c1.im],
        "normalization": maglev::analysis::hopf::HopfPoint::normalization(),
        "l1": h.l1,
        "direction": h.direction.name(),
        "side": if h.above { "above" } else { "below" },
        "amplitude": amp,
        "period_slope": h.period_slope,
    })
}

fn analyze_hopf(model: &str, variant: Option<&str>, param: &str, range: Option<&[f64]>, set: &[String], samples: usize, json: bool) -> Result<(), CliError> {
    let m = maglev::dynamics::scenario::find_model(model, variant)?;
    let sc = maglev::dynamics::scenario::Scenario::new(m, set)?;
    let t = maglev::analysis::hopf::Tracker::new(m, &sc.params, param)?;
    let info = m.info();
    let v = sc.params[t.index];
    let (lo, hi) = match range {
        Some(r) => (r[0], r[1]),
        None if v != 0.0 => (0.5 * v.min(2.0 * v), 2.0 * v.max(0.5 * v)),
        None => (0.0, 1.0),
    };
    if samples < 2 {
        return Err(CliError::Usage("--samples must be at least 2".into()));
    }
    let points = t.crossings(lo, hi, samples)?;
    let unit = info.params[t.index].unit;
    if json {
        let mut first = hopf_json(&points[0], info);
        if points.len() > 1 {
            first["others"] = serde_json::Value::Array(points[1..].iter().map(|h| hopf_json(h, info)).collect());
        }
        sayln!("{}", serde_json::to_string_pretty(&first).expect("JSON values serialise"));
        return Ok(());
    }
    for h in &points {
        sayln!("Hopf point of {} in {} [{}]", info.full_name(), h.param, unit);
        sayln!("  {:<28} {:.9} {unit}", "critical value", h.critical);
        sayln!("  {:<28} {:.6} rad/s ({:.6} Hz)", "crossing frequency omega", h.omega, h.omega / (2.0 * std::f64::consts::PI));
        sayln!("  {:<28} {:.6} s", "period at the crossing", h.period);
        sayln!("  {:<28} {:.6e} {:+.6e}i per {unit}", "d lambda / d param", h.dlambda.re, h.dlambda.im);
        sayln!("  {:<28} {:.6e} {:+.6e}i", "c1", h.c1.re, h.c1.im);
        sayln!("  {:<28} {:.6e} s", "l1 = Re c1 / omega", h.l1);
        sayln!("  {:<28} {} (cycle {} the critical value)", "direction", h.direction.name(), if h.above { "above" } else { "below" });
        sayln!("  {:<28} {:.6e} s per {unit}", "dT / d param on the cycle", h.period_slope);
        sayln!("  half peak-to-peak amplitude ~ coefficient * sqrt(|{} - {:.6}|):", h.param, h.critical);
        for (s, a) in info.states.iter().zip(&h.amplitude) {
            sayln!("    {:<26} {:.6e} {} per sqrt({unit})", s.name, a, s.unit);
        }
        sayln!("  normalisation: {}", maglev::analysis::hopf::HopfPoint::normalization());
    }
    Ok(())
}

fn fmu_build(model: Option<&str>, all: bool, out: &str, binary: Option<&str>) -> Result<(), CliError> {
    use maglev::fmi::package::{build_fmu, default_binary};
    let binary = binary.map(std::path::PathBuf::from).unwrap_or_else(default_binary);
    let selected: Vec<&'static dyn maglev::dynamics::model::Model> = match (model, all) {
        (None, true) => maglev::dynamics::models::ALL.to_vec(),
        (Some(m), false) => {
            let first = maglev::dynamics::scenario::find_model(m, None)?;
            let name = first.info().name;
            maglev::dynamics::models::ALL.iter().copied().filter(|x| x.info().name == name).collect()
        }
        _ => return Err(CliError::Usage("give a model file or --all".into())),
    };
    for m in selected {
        let path = build_fmu(m, &binary, std::path::Path::new(out))?;
        sayln!("{}", path.display());
    }
    Ok(())
}

fn simulate(a: &SimulateArgs) -> Result<(), CliError> {
    use maglev::dynamics::dde::{Method, Options, Simulator};
    use std::io::Write;
    let model = maglev::dynamics::scenario::find_model(&a.model, a.variant.as_deref())?;
    let sc = maglev::dynamics::scenario::Scenario::new(model, &a.set)?;
    if !(a.stop > 0.0 && a.stop.is_finite()) || !(a.dt > 0.0 && a.dt.is_finite()) {
        return Err(CliError::Usage(format!("--stop ({}) and --dt ({}) must be positive", a.stop, a.dt)));
    }
    let method = match a.rk4 {
        Some(step) => Method::Rk4 { step },
        None => Method::Dopri5,
    };
    let opts = Options { method, rtol: a.rtol, atol: a.atol, ..Options::default() };
    let mut sim = Simulator::new(model, &sc.params, &sc.x0, 0.0, opts)?;
    sim.set_inputs(&sc.inputs)?;
    let info = model.info();
    let mut rows = Vec::new();
    let record = |sim: &mut Simulator, rows: &mut Vec<Vec<f64>>| {
        let mut r = vec![sim.time()];
        r.extend_from_slice(sim.state());
        r.extend(sim.outputs());
        rows.push(r);
    };
    record(&mut sim, &mut rows);
    let steps = (a.stop / a.dt).round() as usize;
    let mut failure = None;
    for k in 1..=steps {
        let t = (k as f64 * a.dt).min(a.stop);
        if let Err(e) = sim.advance(t) {
            failure = Some(e);
            break;
        }
        record(&mut sim, &mut rows);
    }
    let mut header = vec!["time [s]".to_string()];
    header.extend(info.states.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
    header.extend(info.outputs.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
    if let Some(path) = &a.csv {
        let mut f = std::fs::File::create(path).map_err(|e| CliError::Write(path.clone(), e))?;
        let mut text = header.join(",") + "\n";
        for r in &rows {
            text.push_str(&r.iter().map(|v| format!("{v:.12e}")).collect::<Vec<_>>().join(","));
            text.push('\n');
        }
        f.write_all(text.as_bytes()).map_err(|e| CliError::Write(path.clone(), e))?;
        eprintln!("wrote {} rows to {path}", rows.len());
    }
    sayln!("{} from t = 0 to {} s ({} accepted steps, {} rejected)", info.full_name(), sim.time(), sim.stats.accepted, sim.stats.rejected);
    let last = rows.last().cloned().unwrap_or_default();
    let tail_from = rows.len() * 3 / 4;
    for (j, h) in header.iter().enumerate().skip(1) {
        let tail: Vec<f64> = rows[tail_from..].iter().map(|r| r[j]).collect();
        let (lo, hi) = tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        sayln!("  {h:<28} final {:>14.6e}   last quarter: min {:>14.6e} max {:>14.6e}", last[j], lo, hi);
    }
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
