//! Charts as CSV and SVG (plotters): curves, branches with stable and
//! unstable stretches, and stable regions; the numbers come from
//! [`crate::analysis::region`] and the other analyses.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::analysis::region::Curve;

/// Errors writing a chart.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    #[error("cannot write {0}: {1}")]
    Io(String, std::io::Error),
    #[error("cannot draw {0}: {1}")]
    Draw(String, String),
    #[error(transparent)]
    UnknownParam(#[from] crate::dynamics::params::UnknownName),
    #[error(transparent)]
    Analysis(#[from] crate::api::AnalysisError),
}

/// The Okabe-Ito palette (Okabe and Ito 2008): told apart with every common
/// form of colour blindness, and in grey.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// A tick's number as it reads (1500, not 1500.0; 0.045, not 0.045000000000000005).
fn tick(v: &f64) -> String {
    crate::dynamics::number::shown(*v)
}

/// The axes of every chart: their labels, ticks as numbers read.
fn axes(
    chart: &mut ChartContext<
        '_,
        SVGBackend<'_>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    xlabel: &str,
    ylabel: &str,
) -> Result<(), String> {
    // a tick at zero computed as rounding noise (3e-18) reads 0
    let spec = chart.as_coord_spec();
    let (xr, yr) = (spec.get_x_range(), spec.get_y_range());
    let near_zero = |span: f64| move |v: &f64| if v.abs() <= 1e-9 * span { "0".to_string() } else { tick(v) };
    let (xt, yt) = (near_zero(xr.end - xr.start), near_zero(yr.end - yr.start));
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .x_label_formatter(&xt)
        .y_label_formatter(&yt)
        .draw()
        .map_err(|e| e.to_string())
}

/// The corner of the plot with the fewest of `pts` near it, for the legend:
/// legends off the data.
fn emptiest_corner(pts: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    emptiest(pts, x, y).0
}

/// [`emptiest_corner`] with how many of `pts` lie near it.
fn emptiest(pts: &[(f64, f64)], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> (SeriesLabelPosition, usize) {
    let (wx, wy) = ((x1 - x0).max(1e-300), (y1 - y0).max(1e-300));
    let count = |right: bool, upper: bool| {
        pts.iter()
            .filter(|(x, y)| {
                let (u, v) = ((x - x0) / wx, (y - y0) / wy);
                (if right { u > 0.55 } else { u < 0.45 }) && (if upper { v > 0.6 } else { v < 0.4 })
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, count(true, true)),
        (SeriesLabelPosition::UpperLeft, count(false, true)),
        (SeriesLabelPosition::LowerRight, count(true, false)),
        (SeriesLabelPosition::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|c| c.1)
    .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

/// Writes a chart's text to `path` ([`output::write`](crate::report::output::write):
/// its folders created, `-` for standard output).
fn write(path: &Path, text: &str) -> Result<(), ChartError> {
    crate::report::output::write(path, text).map_err(|e| ChartError::Io(path.display().to_string(), e))
}

/// Greek letters by the names labels spell them with.
const GREEK: [(&str, &str); 12] = [
    ("tau", "τ"),
    ("omega", "ω"),
    ("mu", "μ"),
    ("lambda", "λ"),
    ("alpha", "α"),
    ("beta", "β"),
    ("gamma", "γ"),
    ("delta", "δ"),
    ("zeta", "ζ"),
    ("theta", "θ"),
    ("sigma", "σ"),
    ("rho", "ρ"),
];

/// The text of an SVG's `<text>` elements with `base_sub` written as a
/// subscript (`k_d` -> k with a lowered, smaller d; `tau_c` -> τ with c), by
/// `tspan`s shifted with `dy` (which every SVG renderer follows, unlike
/// `baseline-shift`). A base that names a Greek letter is written as it.
fn subscripts(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len() + 256);
    let mut rest = svg;
    while let Some(open) = rest.find("<text") {
        let Some(gt) = rest[open..].find('>').map(|g| open + g + 1) else { break };
        let Some(close) = rest[gt..].find("</text>").map(|c| gt + c) else { break };
        out.push_str(&rest[..gt]);
        out.push_str(&subscript_text(&rest[gt..close]));
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

/// One text's content with its subscripts ([`subscripts`]).
fn subscript_text(t: &str) -> String {
    let word = |c: char| c.is_alphanumeric();
    let mut out = String::new();
    let mut rest = t;
    while let Some(u) = rest.find('_') {
        let base_start =
            rest[..u].rfind(|c: char| !word(c)).map_or(0, |i| i + rest[i..].chars().next().map_or(1, char::len_utf8));
        let sub_len = rest[u + 1..].find(|c: char| !word(c)).unwrap_or(rest.len() - u - 1);
        let base = &rest[base_start..u];
        if base.is_empty() || sub_len == 0 {
            out.push_str(&rest[..=u]);
            rest = &rest[u + 1..];
            continue;
        }
        let sub = &rest[u + 1..u + 1 + sub_len];
        out.push_str(&rest[..base_start]);
        out.push_str(GREEK.iter().find(|(n, _)| *n == base).map_or(base, |(_, g)| g));
        rest = &rest[u + 1 + sub_len..];
        // the remainder inside the raised tspan, closed at the end; a space
        // that starts it, which renderers drop there, as an offset
        let inner = subscript_text(rest);
        let (gap, inner) = match inner.strip_prefix(' ') {
            Some(r) => (" dx=\"0.28em\"", r.to_string()),
            None => ("", inner),
        };
        out.push_str(&format!("<tspan dy=\"0.3em\" font-size=\"75%\">{sub}</tspan><tspan dy=\"-0.3em\"{gap}>"));
        out.push_str(&inner);
        out.push_str("</tspan>");
        return out;
    }
    out.push_str(rest);
    out
}

/// CSV of curves sharing nothing but their labels: `label,x,y` rows.
pub fn curves_csv(path: &Path, xlabel: &str, ylabel: &str, series: &[(String, Curve)]) -> Result<(), ChartError> {
    let mut s = format!("series,{xlabel},{ylabel}\n");
    for (name, pts) in series {
        for (x, y) in pts {
            let _ = writeln!(s, "{name},{x},{}", y.map(|v| v.to_string()).unwrap_or_default());
        }
    }
    write(path, &s)
}

/// A line chart of several series, each with its own x values.
pub fn curves_svg(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Curve)],
) -> Result<(), ChartError> {
    let branches: Vec<(String, Branch)> =
        series.iter().map(|(n, pts)| (n.clone(), pts.iter().map(|&(x, y)| (x, y, true)).collect())).collect();
    lines_svg(path, title, xlabel, ylabel, &branches, None, &[])
}

/// CSV and SVG of a stability region: `x,y,stable` rows, stable cells shaded.
/// Curves drawn over the cells (e.g. a Hopf curve by continuation) are
/// listed in `overlay` as `(name, points)`.
pub fn region_files(
    csv: &Path,
    svg: &Path,
    title: &str,
    (xlabel, xs): (&str, &[f64]),
    (ylabel, ys): (&str, &[f64]),
    grid: &[Vec<bool>],
    overlay: &[(String, Vec<(f64, f64)>)],
) -> Result<(), ChartError> {
    let mut s = format!("{xlabel},{ylabel},stable\n");
    for (j, y) in ys.iter().enumerate() {
        for (i, x) in xs.iter().enumerate() {
            let _ = writeln!(s, "{x},{y},{}", grid[j][i] as u8);
        }
    }
    write(csv, &s)?;
    let err = |e: String| ChartError::Draw(svg.display().to_string(), e);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (720, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (dx, dy) = (xs[1] - xs[0], ys[1] - ys[0]);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .margin_right(36)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(xs[0]..xs[xs.len() - 1] + dx, ys[0]..ys[ys.len() - 1] + dy)
            .map_err(|e| err(e.to_string()))?;
        axes(&mut chart, xlabel, ylabel).map_err(err)?;
        let cells = ys.iter().enumerate().flat_map(|(j, &y)| {
            xs.iter()
                .enumerate()
                .filter(move |(i, _)| grid[j][*i])
                .map(move |(_, &x)| Rectangle::new([(x, y), (x + dx, y + dy)], PALETTE[5].mix(0.45).filled()))
        });
        chart.draw_series(cells).map_err(|e| err(e.to_string()))?;
        let colors = [PALETTE[1], PALETTE[6], PALETTE[2], PALETTE[3]];
        for (k, (name, pts)) in overlay.iter().enumerate() {
            let c = colors[k % colors.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if !overlay.is_empty() {
            chart
                .configure_series_labels()
                .position(emptiest_corner(
                    &overlay
                        .iter()
                        .flat_map(|o| o.1.iter().copied())
                        .chain(ys.iter().enumerate().flat_map(|(j, &y)| {
                            xs.iter().enumerate().filter(move |(i, _)| grid[j][*i]).map(move |(_, &x)| (x, y))
                        }))
                        .collect::<Vec<_>>(),
                    (xs[0], xs[xs.len() - 1] + dx),
                    (ys[0], ys[ys.len() - 1] + dy),
                ))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    write(svg, &subscripts(&text))
}

/// A curve whose points carry a stability verdict: `(x, y, stable)`.
pub type Branch = Vec<(f64, Option<f64>, bool)>;

/// CSV of branches: `series,x,y,stable` rows (y empty where there is no value).
pub fn branches_csv(path: &Path, xlabel: &str, ylabel: &str, series: &[(String, Branch)]) -> Result<(), ChartError> {
    let mut s = format!("series,{xlabel},{ylabel},stable\n");
    for (name, pts) in series {
        for (x, y, st) in pts {
            let _ = writeln!(s, "{name},{x},{},{}", y.map(|v| v.to_string()).unwrap_or_default(), *st as u8);
        }
    }
    write(path, &s)
}

/// A line chart of branches: stable stretches drawn thick, unstable ones
/// thin and faint (the legend says which is which).
pub fn branches_svg(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Branch)],
) -> Result<(), ChartError> {
    lines_svg(path, title, xlabel, ylabel, series, Some("thick: stable, thin: unstable (Floquet)"), &[])
}

/// A point marked on a chart: `(x, y, label)`.
pub type Mark = (f64, f64, String);

/// [`branches_svg`] with marked points (special points of a branch), each a
/// circle with its label.
pub fn branches_svg_marked(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Branch)],
    marks: &[Mark],
) -> Result<(), ChartError> {
    lines_svg(path, title, xlabel, ylabel, series, Some("thick: stable, thin: unstable (Floquet)"), marks)
}

/// A branch of equilibria (a state against the parameter) with its special
/// points marked: thick where the equilibrium is stable by its
/// characteristic roots.
pub fn equilibria_svg(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Branch)],
    marks: &[Mark],
) -> Result<(), ChartError> {
    let key = "thick: stable, thin: unstable (characteristic roots)";
    lines_svg(path, title, xlabel, ylabel, series, Some(key), marks)
}

fn lines_svg(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Branch)],
    footer: Option<&str>,
    marks: &[Mark],
) -> Result<(), ChartError> {
    // the stable/unstable key only where a thin (unstable) line is drawn
    let footer = footer.filter(|_| series.iter().any(|(_, b)| b.iter().any(|p| p.1.is_some() && !p.2)));
    let pts: Vec<(f64, f64)> =
        series.iter().flat_map(|s| s.1.iter().filter_map(|(x, y, _)| y.map(|y| (*x, y)))).collect();
    let err = |e: String| ChartError::Draw(path.display().to_string(), e);
    if pts.is_empty() {
        return Err(err("no points to draw".into()));
    }
    let (x0, x1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let pad = 0.05 * (y1 - y0).max(1e-12 * y1.abs().max(1e-300));
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    // where every corner holds data, headroom above it for the legend (its
    // rows at 16 px of the plot's 400): the legend goes over no line
    let (mut corner, under) = emptiest(&pts, (x0, x1), (y0 - pad, y1 + pad));
    let mut top = y1 + pad;
    if under > 0 {
        let f = ((16 * series.len() + 24) as f64 / 400.0).min(0.5);
        top = y1 + pad + (y1 - y0 + 2.0 * pad) * f / (1.0 - f);
        corner = SeriesLabelPosition::UpperRight;
    }
    // drawn into memory, then written as every other output is
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .margin_right(36)
            .x_label_area_size(40)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, (y0 - pad)..top)
            .map_err(|e| err(e.to_string()))?;
        axes(&mut chart, xlabel, ylabel).map_err(err)?;
        let colors = PALETTE;
        for (k, (name, data)) in series.iter().enumerate() {
            let c = colors[k % colors.len()];
            // runs of equal stability, each joined to the next run's first point
            let mut runs: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
            for &(x, y, st) in data {
                let Some(y) = y else {
                    runs.push((st, Vec::new()));
                    continue;
                };
                match runs.last_mut() {
                    Some((s, run)) if *s == st => run.push((x, y)),
                    Some((_, run)) => {
                        if !run.is_empty() {
                            run.push((x, y));
                        }
                        runs.push((st, vec![(x, y)]));
                    }
                    None => runs.push((st, vec![(x, y)])),
                }
            }
            let mut labelled = false;
            for (st, run) in runs {
                if run.is_empty() {
                    continue;
                }
                let style = if st { c.stroke_width(2) } else { c.mix(0.45).stroke_width(1) };
                let s = chart.draw_series(LineSeries::new(run, style)).map_err(|e| err(e.to_string()))?;
                if !labelled {
                    s.label(name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                    labelled = true;
                }
            }
            if !labelled {
                chart
                    .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), c.stroke_width(2)))
                    .map_err(|e| err(e.to_string()))?
                    .label(format!("{name} (no value)"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1)));
            }
        }
        for (x, y, label) in marks {
            let (x, y) = (*x, *y);
            chart
                .draw_series(std::iter::once(Circle::new((x, y), 4, BLACK.filled())))
                .map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(std::iter::once(Text::new(label.clone(), (x, y), ("sans-serif", 12))))
                .map_err(|e| err(e.to_string()))?;
        }
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        if let Some(text) = footer {
            root.draw(&Text::new(text, (90, 455), ("sans-serif", 13))).map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    write(path, &subscripts(&svg))
}

#[cfg(test)]
mod subscript_tests {
    use super::subscript_text;

    /// Subscripts of plain and Greek bases; text without one unchanged.
    #[test]
    fn labels() {
        assert_eq!(
            subscript_text("k_d [V s/m]"),
            "k<tspan dy=\"0.3em\" font-size=\"75%\">d</tspan><tspan dy=\"-0.3em\" dx=\"0.28em\">[V s/m]</tspan>"
        );
        assert_eq!(
            subscript_text("tau_c(k_p)"),
            "τ<tspan dy=\"0.3em\" font-size=\"75%\">c</tspan><tspan dy=\"-0.3em\">(k<tspan dy=\"0.3em\" font-size=\"75%\">p</tspan><tspan dy=\"-0.3em\">)</tspan></tspan>"
        );
        assert_eq!(subscript_text("amplitude [mm]"), "amplitude [mm]");
        assert_eq!(subscript_text("a _ b_"), "a _ b_");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The legend goes to the corner the data leave empty, and ticks read as numbers.
    #[test]
    fn legends_off_the_data_and_plain_ticks() {
        // a curve falling from the upper left to the lower right leaves the other two corners
        let falling: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64, 100.0 - k as f64)).collect();
        let at = emptiest_corner(&falling, (0.0, 100.0), (0.0, 100.0));
        assert!(matches!(at, SeriesLabelPosition::UpperRight | SeriesLabelPosition::LowerLeft));
        // data only in the upper half: a lower corner
        let high: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64, 80.0 + (k % 7) as f64)).collect();
        let at = emptiest_corner(&high, (0.0, 100.0), (0.0, 100.0));
        assert!(matches!(at, SeriesLabelPosition::LowerRight | SeriesLabelPosition::LowerLeft));
        assert_eq!(tick(&1500.0), "1500");
        assert_eq!(tick(&(0.015 + 0.03)), "0.045");
    }
}
