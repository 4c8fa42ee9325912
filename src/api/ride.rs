//! The ride of a recorded run (`maglev ride RUN.csv`, `maglev.ride.report`):
//! per car, the statistics of its levitation gaps and the comfort of its
//! body's vertical acceleration ([`crate::analysis::ride`]).
//!
//! A run is a CSV file with a header: the first column is the time (s),
//! the others signals named `component.variable` as a vehicle SSP's
//! components have them (`car1_magnet2.gap`, `car1_body.a_c`), or any
//! names given to the request.

use serde::{Deserialize, Serialize};

use crate::analysis::ride::{gap_stats, sperling, weighted_rms, GapStats, RideError};

/// What cannot be read or measured, naming the column, line or field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RideReportError {
    #[error("{file}: {message}")]
    Csv { file: String, message: String },
    #[error("{file}: no column `{column}` (its columns: {columns})")]
    NoColumn { file: String, column: String, columns: String },
    #[error("{file}: no gap or acceleration columns found: a vehicle run has `car<k>_magnet<j>.gap` and `car<k>_body.a_c`; name others with `gaps` / `accelerations` (--gap, --acceleration). Its columns: {columns}")]
    Nothing { file: String, columns: String },
    #[error("{file}: column `{column}`: {error}")]
    Measure { file: String, column: String, error: RideError },
}

/// A run as read: the time and the named signals.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub file: String,
    pub time: Vec<f64>,
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Run {
    /// Reads a CSV run (`file` names it in messages): a header, then rows of
    /// numbers, all of one length. Quotes around names are dropped.
    pub fn from_csv(file: &str, text: &str) -> Result<Run, RideReportError> {
        let bad = |message: String| RideReportError::Csv { file: file.to_string(), message };
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| bad("the file is empty".into()))?;
        let names: Vec<String> = header.split(',').map(|n| n.trim().trim_matches('"').to_string()).collect();
        if names.len() < 2 {
            return Err(bad(format!("the header `{header}` names fewer than two columns (time and a signal)")));
        }
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (k, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(bad(format!("line {}: {} values, the header has {}", k + 1, cells.len(), names.len())));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    bad(format!("line {}, column `{}`: `{}` is not a number", k + 1, names[c], cell.trim()))
                })?;
                data[c].push(v);
            }
        }
        let time = data.remove(0);
        Ok(Run { file: file.to_string(), time, columns: names.into_iter().skip(1).zip(data).collect() })
    }

    fn column(&self, name: &str) -> Result<&[f64], RideReportError> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice()).ok_or_else(|| {
            RideReportError::NoColumn { file: self.file.clone(), column: name.into(), columns: self.names() }
        })
    }

    fn names(&self) -> String {
        self.columns.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
    }
}

/// Which columns to measure; empty lists take a vehicle run's names.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RideRequest {
    /// Gap columns (m); default every `car<k>_magnet<j>.gap`.
    pub gaps: Vec<String>,
    /// Vertical body accelerations (m/s^2); default every `car<k>_body.a_c`.
    pub accelerations: Vec<String>,
}

/// One gap column's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GapRide {
    pub column: String,
    #[serde(flatten)]
    pub stats: GapStats,
}

/// One acceleration column's comfort.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComfortRide {
    pub column: String,
    /// RMS about the mean, m/s^2.
    pub rms_m_s2: f64,
    /// ISO 2631-1 W_k-weighted RMS, m/s^2.
    pub weighted_rms_m_s2: f64,
    /// Sperling's ride index Wz (vertical).
    pub sperling_wz: f64,
}

/// The measures of one car (`car<k>`, or the whole run for named columns).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarRide {
    pub car: String,
    pub gaps: Vec<GapRide>,
    pub comfort: Vec<ComfortRide>,
}

/// The report of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RideReport {
    pub file: String,
    pub samples: usize,
    pub duration_s: f64,
    pub cars: Vec<CarRide>,
}

/// `car<k>` of a vehicle column name, or "run" for another.
fn car_of(column: &str) -> String {
    match column.split_once('_') {
        Some((car, _))
            if car.strip_prefix("car").is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())) =>
        {
            car.to_string()
        }
        _ => "run".to_string(),
    }
}

impl RideRequest {
    pub fn run(&self, run: &Run) -> Result<RideReport, RideReportError> {
        let pick = |given: &[String], suffix: &str, part: &str| -> Vec<String> {
            if !given.is_empty() {
                return given.to_vec();
            }
            run.columns
                .iter()
                .map(|(n, _)| n.clone())
                .filter(|n| n.ends_with(suffix) && n.contains(part) && car_of(n) != "run")
                .collect()
        };
        let gaps = pick(&self.gaps, ".gap", "_magnet");
        let accelerations = pick(&self.accelerations, ".a_c", "_body");
        if gaps.is_empty() && accelerations.is_empty() {
            return Err(RideReportError::Nothing { file: run.file.clone(), columns: run.names() });
        }
        let measure = |column: &str, e: RideError| RideReportError::Measure {
            file: run.file.clone(),
            column: column.to_string(),
            error: e,
        };
        let mut cars: Vec<CarRide> = Vec::new();
        let mut car = |name: String| -> usize {
            match cars.iter().position(|c| c.car == name) {
                Some(k) => k,
                None => {
                    cars.push(CarRide { car: name, gaps: vec![], comfort: vec![] });
                    cars.len() - 1
                }
            }
        };
        let mut slots = Vec::new();
        for g in &gaps {
            let stats = gap_stats(&run.time, run.column(g)?).map_err(|e| measure(g, e))?;
            slots.push((car(car_of(g)), Some(GapRide { column: g.clone(), stats }), None));
        }
        for a in &accelerations {
            let x = run.column(a)?;
            let rms = gap_stats(&run.time, x).map_err(|e| measure(a, e))?.rms_m;
            let comfort = ComfortRide {
                column: a.clone(),
                rms_m_s2: rms,
                weighted_rms_m_s2: weighted_rms(&run.time, x).map_err(|e| measure(a, e))?,
                sperling_wz: sperling(&run.time, x).map_err(|e| measure(a, e))?,
            };
            slots.push((car(car_of(a)), None, Some(comfort)));
        }
        for (k, g, c) in slots {
            cars[k].gaps.extend(g);
            cars[k].comfort.extend(c);
        }
        let duration = match (run.time.first(), run.time.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        };
        Ok(RideReport { file: run.file.clone(), samples: run.time.len(), duration_s: duration, cars })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv() -> String {
        let mut s = String::from("time,car1_magnet1.gap,car1_body.a_c,car2_magnet1.gap,other\n");
        for i in 0..400 {
            let t = i as f64 * 0.01;
            let a = 0.2 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
            s += &format!("{t},{},{a},{},1\n", 0.01 + 1e-4 * a, 0.011);
        }
        s
    }

    #[test]
    fn a_vehicle_run_is_measured_per_car() {
        let run = Run::from_csv("run.csv", &csv()).unwrap();
        let r = RideRequest::default().run(&run).unwrap();
        assert_eq!(r.samples, 400);
        assert_eq!(r.cars.iter().map(|c| c.car.as_str()).collect::<Vec<_>>(), ["car1", "car2"]);
        assert_eq!(r.cars[0].gaps.len(), 1);
        assert_eq!(r.cars[0].comfort.len(), 1);
        assert!((r.cars[1].gaps[0].stats.mean_m - 0.011).abs() < 1e-15);
        // a 0.2 m/s^2 sine: RMS 0.2/sqrt 2
        assert!((r.cars[0].comfort[0].rms_m_s2 - 0.2 / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_files_and_names_are_said() {
        let e = Run::from_csv("r.csv", "time,x\n0,1\n0.1,oops\n").unwrap_err().to_string();
        assert!(e.contains("line 3, column `x`: `oops` is not a number"), "{e}");
        let e = Run::from_csv("r.csv", "time,x\n0,1,2\n").unwrap_err().to_string();
        assert!(e.contains("line 2: 3 values, the header has 2"), "{e}");
        let run = Run::from_csv("r.csv", "time,x\n0,1\n0.1,2\n").unwrap();
        let e = RideRequest::default().run(&run).unwrap_err().to_string();
        assert!(e.contains("no gap or acceleration columns") && e.contains("columns: x"), "{e}");
        let req = RideRequest { gaps: vec!["y".into()], ..Default::default() };
        assert!(req.run(&run).unwrap_err().to_string().contains("no column `y`"));
        let req = RideRequest { gaps: vec!["x".into()], ..Default::default() };
        assert!(req.run(&run).unwrap_err().to_string().contains("column `x`: gap: 2 sample(s)"));
    }
}
