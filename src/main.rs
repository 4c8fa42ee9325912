//! The `maglev` command line: parses the arguments and hands each subcommand
//! to its module in `cli/`, a thin shell over the library.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "maglev", version = maglev::VERSION, about = "Maglev levitation dynamics: generated models, analysis, FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a model file: parse, resolve, differentiate; errors with file:line:col.
    Check(cli::check::Args),
    /// Print the Rust code generated for a model file.
    Gen(cli::gen::Args),
    /// Recompute the papers' numbers from the generated models, and write the stability charts.
    Reproduce(cli::reproduce::Args),
    /// List the built-in models and their variants.
    Models(cli::models::Args),
    /// Build FMI 2.0 Co-Simulation FMUs.
    #[command(subcommand)]
    Fmu(cli::fmu::Command),
    /// A vehicle as an SSP 1.0 system of FMUs.
    #[command(subcommand)]
    Ssp(cli::ssp::Command),
    /// Bifurcation analysis.
    #[command(subcommand)]
    Analyze(cli::analyze::Command),
    /// Simulate a model from its equilibrium (or a state set with --set) by the method of steps.
    Simulate(cli::simulate::Args),
    /// Gap statistics and ride comfort (ISO 2631-1 W_k, Sperling's Wz) of a recorded run (CSV).
    Ride(cli::ride::Args),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Check(a) => a.run(),
        Command::Gen(a) => a.run(),
        Command::Reproduce(a) => a.run(),
        Command::Models(a) => a.run(),
        Command::Fmu(c) => c.run(),
        Command::Ssp(c) => c.run(),
        Command::Analyze(c) => c.run(),
        Command::Simulate(a) => a.run(),
        Command::Ride(a) => a.run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.message());
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every subcommand and every one of its options says what it is for
    /// (`--help` shows no bare flag).
    #[test]
    fn every_command_and_option_has_a_help_text() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id != "help" && id != "version" && arg.get_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                let p = format!("{path} {}", sub.get_name());
                if sub.get_about().is_none() {
                    missing.push(p.clone());
                }
                walk(sub, &p, missing);
            }
        }
        let mut missing = Vec::new();
        walk(&super::Cli::command(), "maglev", &mut missing);
        assert!(missing.is_empty(), "without a help text: {missing:?}");
    }

    /// docs/cli.md names every command (`maglev analyze hopf`) and, in that
    /// command's entry, every option it takes.
    #[test]
    fn docs_cli_md_names_every_command_and_option() {
        let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/cli.md")).unwrap();
        // a command's entry: from its first "`maglev <path>" to the next entry of another command
        let entry = |path: &str| -> Option<String> {
            let start = doc.find(&format!("`{path} ")).or_else(|| doc.find(&format!("`{path}`")))?;
            let rest = &doc[start + 1..];
            let end = rest.find("\n- `maglev ").map_or(rest.len(), |e| e + 1);
            Some(rest[..end].to_string())
        };
        fn leaves(cmd: &clap::Command, path: String, out: &mut Vec<(String, Vec<String>)>) {
            let subs: Vec<_> = cmd.get_subcommands().filter(|s| s.get_name() != "help").collect();
            if subs.is_empty() {
                let flags = cmd
                    .get_arguments()
                    .filter_map(|a| a.get_long())
                    .filter(|l| *l != "help" && *l != "version")
                    .map(|l| format!("--{l}"))
                    .collect();
                out.push((path.clone(), flags));
            }
            for s in subs {
                leaves(s, format!("{path} {}", s.get_name()), out);
            }
        }
        let mut commands = Vec::new();
        leaves(&super::Cli::command(), "maglev".into(), &mut commands);
        let mut missing = Vec::new();
        for (path, flags) in commands {
            match entry(&path) {
                None => missing.push(path),
                Some(text) => missing
                    .extend(flags.into_iter().filter(|f| !text.contains(f.as_str())).map(|f| format!("{path} {f}"))),
            }
        }
        assert!(missing.is_empty(), "docs/cli.md does not name: {missing:?}");
    }
}
