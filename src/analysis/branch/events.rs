//! Special points of a branch: folds of cycles, period doublings, tori
//! (a multiplier at the unit circle) and where the orbit leaves the
//! model's domain, detected between orbits and located on orbits solved
//! between them.

use crate::analysis::harmonic::series::pad_to;

use super::{analyse_all, End, Family, OrbitPoint, Raw};

use crate::analysis::cycle_curve::{self, Kind};
use crate::analysis::harmonic::{self, Balance, Response};
use crate::dynamics::model::{At, Model, C64};
use crate::dynamics::params::with;

/// What happens at a special point (serialised by its [`name`](SpecialKind::name)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpecialKind {
    /// Fold (saddle-node) of cycles: the parameter turns, a real multiplier passes +1.
    Fold,
    /// A real multiplier passes -1.
    PeriodDoubling,
    /// A complex pair passes the unit circle (Neimark-Sacker).
    Torus,
    /// A constraint of the model first fails on the orbit.
    Constraint,
}

impl std::fmt::Display for SpecialKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl SpecialKind {
    pub fn name(self) -> &'static str {
        match self {
            SpecialKind::Fold => "fold",
            SpecialKind::PeriodDoubling => "period-doubling",
            SpecialKind::Torus => "torus",
            SpecialKind::Constraint => "constraint",
        }
    }
}

/// A special point, located between orbits `after` and `after + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecialPoint {
    pub kind: SpecialKind,
    pub param: f64,
    /// s.
    pub period: f64,
    pub after: usize,
    /// The crossing multiplier (interpolated), for the multiplier kinds.
    pub multiplier: Option<C64>,
    pub detail: String,
}

/// The smallest constraint value on the orbit and its index (None without constraints).
pub(crate) fn margin(model: &dyn Model, p: &[f64], r: &Response) -> Option<(f64, usize)> {
    let info = model.info();
    let nc = info.constraints.len();
    if nc == 0 {
        return None;
    }
    let pd = model.pd(p);
    let u = info.default_inputs(p);
    let taus: Vec<f64> = info.delay_values(p);
    let samples = (16 * r.harmonics).max(256);
    let period = r.period();
    let mut out = vec![0.0; nc];
    let mut best = (f64::INFINITY, 0);
    for j in 0..samples {
        let t = period * j as f64 / samples as f64;
        let x = r.at(t);
        let xd: Vec<f64> = taus.iter().flat_map(|&tau| r.at(t - tau)).collect();
        model.constraints(At { t, x: &x, xd: &xd, u: &u, pd: &pd }, &mut out);
        for (k, &v) in out.iter().enumerate() {
            let v = if v.is_nan() { f64::NEG_INFINITY } else { v };
            if v < best.0 {
                best = (v, k);
            }
        }
    }
    Some(best)
}

/// The smallest constraint value at a constant state `x` (an equilibrium).
pub(crate) fn margin_at(model: &dyn Model, p: &[f64], x: &[f64]) -> Option<(f64, usize)> {
    let info = model.info();
    if info.constraints.is_empty() {
        return None;
    }
    let xd: Vec<f64> = info.delays.iter().flat_map(|_| x.iter().copied()).collect();
    let mut out = vec![0.0; info.constraints.len()];
    model.constraints(At { t: 0.0, x, xd: &xd, u: &info.default_inputs(p), pd: &model.pd(p) }, &mut out);
    out.iter().copied().enumerate().map(|(k, v)| (v, k)).min_by(|a, b| a.0.total_cmp(&b.0))
}

impl Family<'_> {
    /// The fold of cycles near the turning orbit `b` (between `a` and `c`): the
    /// extremum of the parameter as a function of the first-harmonic amplitude
    /// of the phase state (monotone through a fold), by successive parabolic
    /// interpolation on orbits solved with that amplitude pinned and the
    /// parameter free: the orbit there.
    fn fold_point(&self, abc: [&Raw; 3]) -> Option<Raw> {
        let (model, p, index, state) = (self.model, self.p, self.index, self.state);
        let n = abc.iter().map(|r| r.n).max()?;
        let bal = Balance::new(model, n);
        let nb = bal.nb();
        // mu (and the orbit) at the pinned amplitude `amp`, from the raw orbit `from`
        let solve = |amp: f64, from: &Raw| -> Option<Raw> {
            let mut a = pad_to(&from.a, from.n, n);
            let s = amp / a[state][1];
            for v in a.iter_mut() {
                for k in 1..nb {
                    v[k] *= s;
                }
            }
            a[state][1] = amp;
            a[state][n + 1] = 0.0;
            let (a, omega, q) = harmonic::solve_free(
                &bal,
                &with(p, index, from.mu),
                a,
                from.omega,
                &[state * nb + 1, state * nb + n + 1],
                Some(index),
            )
            .ok()?;
            Some(Raw { mu: q[index], a, omega, n, seen: None })
        };
        let mut pts: Vec<(f64, Raw)> =
            abc.iter().filter_map(|r| Some((r.a[state][1], solve(r.a[state][1], r)?))).collect();
        if pts.len() < 3 {
            return None;
        }
        let mut last = 1;
        for _ in 0..20 {
            let [(x0, r0), (x1, r1), (x2, r2)] = [&pts[0], &pts[1], &pts[2]];
            let (f0, f1, f2) = (r0.mu, r1.mu, r2.mu);
            // vertex of the parabola through the three points
            let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
            let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
            if den == 0.0 {
                break;
            }
            let x = x1 - 0.5 * num / den;
            if !x.is_finite() || (x - x1).abs() <= 1e-12 * x1.abs() {
                break;
            }
            let near = pts.iter().min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))?;
            let r = solve(x, &near.1)?;
            // keep the three amplitudes closest to the new one, in order
            pts.push((x, r));
            pts.sort_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()));
            pts.truncate(3);
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            last = pts.iter().position(|q| q.0 == x)?;
        }
        Some(pts.swap_remove(last).1)
    }
}

impl Family<'_> {
    /// The orbit between orbits `a` and `b` where `g` (of opposite signs at
    /// them) is zero, by Illinois regula falsi on orbits solved at fixed
    /// parameter values.
    fn zero_between(&self, a: &Raw, b: &Raw, g: impl Fn(&Raw) -> Option<f64>) -> Option<Raw> {
        let (mut lo, mut hi) = (
            Raw { mu: a.mu, a: a.a.clone(), omega: a.omega, n: a.n, seen: None },
            Raw { mu: b.mu, a: pad_to(&b.a, b.n, a.n), omega: b.omega, n: a.n, seen: None },
        );
        // g > 0 at lo, <= 0 at hi
        let sign = if g(&lo)? > 0.0 { 1.0 } else { -1.0 };
        let f = |r: &Raw| g(r).map(|v| sign * v);
        let (mut glo, mut ghi) = (f(&lo)?, f(&hi)?);
        if !(glo > 0.0 && ghi <= 0.0 && ghi.is_finite()) {
            return None;
        }
        // Illinois: the end kept twice in a row has its value halved
        let mut side = 0i8;
        let mut last_mu = f64::NAN;
        for _ in 0..40 {
            let mu = lo.mu + (hi.mu - lo.mu) * crossing(glo, ghi);
            let mid = self.at_param(&lo, mu)?;
            let gm = f(&mid)?;
            if gm == 0.0 || (mu - last_mu).abs() <= 1e-14 * mu.abs().max(1e-300) {
                return Some(mid);
            }
            last_mu = mu;
            if gm > 0.0 {
                (lo, glo) = (mid, gm);
                if side == 1 {
                    ghi /= 2.0;
                }
                side = 1;
            } else {
                (hi, ghi) = (mid, gm);
                if side == -1 {
                    glo /= 2.0;
                }
                side = -1;
            }
        }
        Some(lo)
    }
}

impl Family<'_> {
    /// Where the smallest constraint value reaches zero between orbits `a`
    /// (inside) and `b` (outside): the parameter and the period.
    fn constraint_crossing(&self, a: &Raw, b: &Raw) -> Option<(f64, f64)> {
        let (model, p, index) = (self.model, self.p, self.index);
        let g = |r: &Raw| {
            margin(model, &with(p, index, r.mu), &harmonic::finish(model, r.omega, r.n, r.a.clone())).map(|m| m.0)
        };
        let r = self.zero_between(a, b, g)?;
        Some((r.mu, 2.0 * std::f64::consts::PI / r.omega))
    }
}

impl Family<'_> {
    /// Where the largest nontrivial multiplier reaches the unit circle between
    /// orbits `a` and `b`: the orbit there and that multiplier.
    fn multiplier_crossing(&self, nodes: usize, ab: [&Raw; 2]) -> Option<(Raw, C64)> {
        let (model, p, index) = (self.model, self.p, self.index);
        let lead = |r: &Raw| -> Option<C64> {
            let o = analyse_all(model, p, index, std::slice::from_ref(r), nodes).pop()?.ok()?;
            o.reliable.then(|| o.multipliers.first().copied()).flatten()
        };
        let r = self.zero_between(ab[0], ab[1], |r| lead(r).map(|z| z.norm() - 1.0))?;
        let z = lead(&r)?;
        Some((r, z))
    }
}

impl Family<'_> {
    /// The orbit at `mu = target` from a nearby one: Newton with the parameter fixed.
    pub(super) fn at_param(&self, near: &Raw, target: f64) -> Option<Raw> {
        let (model, p, index, state) = (self.model, self.p, self.index, self.state);
        let bal = Balance::new(model, near.n);
        let nb = bal.nb();
        let q = with(p, index, target);
        let (a, omega, _) =
            harmonic::solve_free(&bal, &q, near.a.clone(), near.omega, &[state * nb + near.n + 1], None).ok()?;
        Some(Raw { mu: target, a, omega, n: near.n, seen: None })
    }
}

/// Linear interpolation weight where `f` crosses zero between `f0` and `f1`.
fn crossing(f0: f64, f1: f64) -> f64 {
    if f0 == f1 {
        0.5
    } else {
        (f0 / (f0 - f1)).clamp(0.0, 1.0)
    }
}

/// Special points between consecutive orbits; a constraint failure ends the
/// branch there unless ignored (the orbits beyond it are dropped).
pub(super) fn special_points(
    model: &dyn Model,
    points: &mut Vec<OrbitPoint>,
    ignore: bool,
    end: &mut End,
) -> Vec<SpecialPoint> {
    let info = model.info();
    let mut out = Vec::new();
    let mut constraint_seen = vec![false; info.constraints.len()];
    let mut cut = None;
    for i in 0..points.len().saturating_sub(1) {
        let (a, b) = (&points[i], &points[i + 1]);
        let lerp = |w: f64, x: f64, y: f64| x + w * (y - x);
        let period = |w: f64| lerp(w, a.response.period(), b.response.period());
        // a fold: the parameter turns (at b, between a and the next)
        if let Some(c) = points.get(i + 2) {
            let (d1, d2) = (b.param - a.param, c.param - b.param);
            if d1 * d2 < 0.0 {
                // vertex of the parabola through the three (index, param) pairs
                let curv = d2 - d1;
                let s = if curv != 0.0 { -d1 / curv + 0.5 } else { 1.0 };
                let param = b.param + d1 * (s - 1.0) + 0.5 * curv * (s - 1.0) * (s - 1.0);
                out.push(SpecialPoint {
                    kind: SpecialKind::Fold,
                    param,
                    period: b.response.period(),
                    after: i + 1,
                    multiplier: None,
                    detail: format!("the branch turns back (stable {} -> {})", a.stable, c.stable),
                });
            }
        }
        // the leading nontrivial multiplier crosses the unit circle (both orbits' multipliers trusted)
        let trusted = a.reliable && b.reliable;
        let (ma, mb) = if trusted { (a.multipliers.first(), b.multipliers.first()) } else { (None, None) };
        if let (Some(&za), Some(&zb)) = (ma, mb) {
            let (fa, fb) = (za.norm() - 1.0, zb.norm() - 1.0);
            if fa * fb < 0.0 {
                let w = crossing(fa, fb);
                let z = za + (zb - za) * w;
                let complex = za.im.abs() > 1e-6 * za.norm() && zb.im.abs() > 1e-6 * zb.norm();
                let kind = if complex {
                    SpecialKind::Torus
                } else if z.re < 0.0 {
                    SpecialKind::PeriodDoubling
                } else {
                    SpecialKind::Fold
                };
                // a fold already found by the turning parameter is not
                // repeated; nor is it called a torus where the collocation
                // splits its double multiplier +1 (the critical one and the
                // trivial one) into a complex pair next to 1
                let fold_pair = kind == SpecialKind::Fold || (kind == SpecialKind::Torus && (z - 1.0).norm() < 1e-3);
                let near_fold = |out: &[SpecialPoint]| {
                    out.iter().any(|s| s.kind == SpecialKind::Fold && s.after.abs_diff(i + 1) <= 1)
                        || points.get(i + 2).is_some_and(|c| (b.param - a.param) * (c.param - b.param) < 0.0)
                        || i.checked_sub(1).is_some_and(|k| (a.param - points[k].param) * (b.param - a.param) < 0.0)
                };
                let known = fold_pair && near_fold(&out);
                if !known {
                    out.push(SpecialPoint {
                        kind,
                        param: lerp(w, a.param, b.param),
                        period: period(w),
                        after: i,
                        multiplier: Some(z),
                        detail: format!("|mu| {:.6} -> {:.6}", za.norm(), zb.norm()),
                    });
                }
            }
        }
        // a constraint first fails
        if let (Some((ga, _)), Some((gb, kb))) = (a.margin, b.margin) {
            if ga > 0.0 && gb <= 0.0 && !constraint_seen[kb] {
                constraint_seen[kb] = true;
                let w = if gb.is_finite() { crossing(ga, gb) } else { 1.0 };
                let c = &info.constraints[kb];
                out.push(SpecialPoint {
                    kind: SpecialKind::Constraint,
                    param: lerp(w, a.param, b.param),
                    period: period(w),
                    after: i,
                    multiplier: None,
                    detail: format!("{} ({})", c.message, c.name),
                });
                if !ignore && cut.is_none() {
                    cut =
                        Some((i + 1, format!("{} ({}) first at {:.9e}", c.message, c.name, lerp(w, a.param, b.param))));
                }
            }
        }
    }
    // an orbit outside the domain from the start
    if let Some((g, k)) = points.first().and_then(|p| p.margin) {
        if g <= 0.0 && !ignore {
            let c = &info.constraints[k];
            cut = Some((0, format!("{} ({}) already next to the Hopf point", c.message, c.name)));
        }
    }
    if let Some((keep, why)) = cut {
        // keep the first orbit outside the domain as evidence, drop the rest
        points.truncate(keep + 1);
        out.retain(|s| s.after < keep);
        *end = End::Constraint(why);
    }
    out.sort_by_key(|s| s.after);
    out
}

/// Every special point moved to where its defining condition holds, to the
/// accuracy of the orbits: a constraint's zero, a multiplier on the unit
/// circle, the parameter's extremum at a fold; `end` says where the
/// constraint first fails.
pub(super) fn locate(fam: &Family, raws: &[Raw], special: &mut [SpecialPoint], nodes: usize, end: &mut End) {
    let param = &fam.model.info().params[fam.index].name;
    // where a constraint first fails, to the accuracy of the orbits
    for sp in special.iter_mut().filter(|s| s.kind == SpecialKind::Constraint) {
        if let (Some(a), Some(b)) = (raws.get(sp.after), raws.get(sp.after + 1)) {
            if let Some((mu, period)) = fam.constraint_crossing(a, b) {
                sp.param = mu;
                sp.period = period;
            }
        }
    }
    // the parameter's scale: the extent of the branch
    let (lo, hi) = raws.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.mu), b.max(r.mu)));
    let scale = (hi - lo).max(1e-12);
    // a fold or period doubling solved on its defining system from the
    // orbit located (or, where locating failed, from the nearest orbit of
    // the branch): the same parameter, the period as exact as it
    // (cycle_curve::refine); kept only where it lies within `window` of
    // the orbit it started from (the local step of the branch)
    let refined = |kind: Kind, r: &Raw, window: f64, theta: f64| -> Option<(f64, f64)> {
        let ix = (fam.index, fam.state);
        match cycle_curve::refine(fam.model, kind, fam.p, ix, (&r.a, r.omega, r.n), r.mu, scale, theta) {
            Some(x) if (x.param - r.mu).abs() <= window && x.period.is_finite() => Some((x.param, x.period)),
            _ => None,
        }
    };
    let located = |r: &Raw| (r.mu, 2.0 * std::f64::consts::PI / r.omega);
    // period doubling and tori: where the leading multiplier reaches the unit circle
    if nodes > 0 {
        for sp in special.iter_mut().filter(|s| s.multiplier.is_some()) {
            if let (Some(a), Some(b)) = (raws.get(sp.after), raws.get(sp.after + 1)) {
                if let Some((r, z)) = fam.multiplier_crossing(nodes, [a, b]) {
                    let window = (b.mu - a.mu).abs();
                    (sp.param, sp.period) = match sp.kind {
                        SpecialKind::PeriodDoubling => {
                            refined(Kind::PeriodDoubling, &r, window, 0.0).unwrap_or_else(|| located(&r))
                        }
                        SpecialKind::Torus => {
                            refined(Kind::Torus, &r, window, z.arg().abs()).unwrap_or_else(|| located(&r))
                        }
                        // a real multiplier through +1 where the sampled parameter did not
                        // turn (a fold flatter than the steps): the fold's own system
                        SpecialKind::Fold => refined(Kind::Fold, &r, window, 0.0).unwrap_or_else(|| located(&r)),
                        _ => located(&r),
                    };
                    sp.multiplier = Some(z);
                }
            }
        }
    }
    // folds: the extremum of the parameter against the amplitude
    for sp in special.iter_mut().filter(|s| s.kind == SpecialKind::Fold && s.multiplier.is_none()) {
        if let (Some(a), Some(b), Some(c)) =
            (sp.after.checked_sub(1).and_then(|k| raws.get(k)), raws.get(sp.after), raws.get(sp.after + 1))
        {
            let window = (b.mu - a.mu).abs() + (c.mu - b.mu).abs();
            let vertex = fam.fold_point([a, b, c]);
            let from_vertex = vertex.as_ref().and_then(|r| refined(Kind::Fold, r, window, 0.0));
            if let Some(v) = from_vertex.or_else(|| refined(Kind::Fold, b, window, 0.0)) {
                (sp.param, sp.period) = v;
            } else if let Some(r) = &vertex {
                (sp.param, sp.period) = located(r);
            }
        }
    }
    if let End::Constraint(why) = end {
        if let Some(sp) = special.iter().find(|s| s.kind == SpecialKind::Constraint) {
            *why = format!("{} first at {} = {}", sp.detail, param, crate::dynamics::number::shown(sp.param));
        }
    }
}
