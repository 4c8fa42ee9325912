//! `maglev analyze ihb`: the periodic response along the forcing frequency.

use maglev::api::ihb::FrequencyRequest;

use crate::cli::{print_json, sayln, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The frequency parameter (Hz), swept over --range.
    #[arg(long, default_value_t = FrequencyRequest::default().param)]
    pub param: String,
    /// The frequency range, Hz (0 < LO < HI).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
    pub range: Vec<f64>,
    /// Natural continuation on this many equally spaced frequencies
    /// (default: arc-length continuation, which follows folds).
    #[arg(long)]
    pub points: Option<usize>,
    /// Harmonics per state (with arc-length continuation: the first number tried, raised until
    /// the largest response changes by less than 1e-6 with two more).
    #[arg(long, default_value_t = FrequencyRequest::default().harmonics)]
    pub harmonics: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let sc = self.model.scenario()?;
        let req = FrequencyRequest {
            param: self.param.clone(),
            range: match self.range[..] {
                [lo, hi] => Some((lo, hi)),
                _ => None,
            },
            points: self.points,
            harmonics: self.harmonics,
        };
        let r = req.run(sc.model, &sc.params)?;
        if self.json {
            print_json(&r);
            return Ok(());
        }
        let info = sc.model.info();
        let used = r.points.first().map_or(self.harmonics, |s| s.harmonics);
        sayln!(
            "Periodic response of {} by harmonic balance ({used} harmonics, {} continuation), half peak-to-peak amplitude:",
            info.full_name(),
            r.continuation
        );
        let head: Vec<String> = info.states.iter().map(|s| format!("{} [{}]", s.name, s.unit)).collect();
        sayln!(
            "  {:>12} {} {:>12}",
            format!("{} [Hz]", self.param),
            head.iter().map(|h| format!("{h:>16}")).collect::<String>(),
            "|mu|max"
        );
        for s in &r.points {
            let amps: String = info.states.iter().map(|q| format!("{:>16.6e}", s.amplitude[q.name])).collect();
            sayln!(
                "  {:>12.4} {} {:>12.6}{}",
                s.frequency,
                amps,
                s.spectral_radius,
                if s.stable { "" } else { "  unstable" }
            );
        }
        Ok(())
    }
}
