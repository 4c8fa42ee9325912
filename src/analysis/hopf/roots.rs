//! The characteristic roots of a delay model followed from sample to
//! sample of a parameter: Newton on `det Delta` from the last sample's
//! roots, confirmed by the argument principle, paired across an interval.

use crate::analysis::spectrum::{Linearization, Root};
use crate::dynamics::model::C64;

/// The root of `theirs` that is `l0` of `own` followed to the other end of
/// an interval, when the pairing is unambiguous: each the other's nearest,
/// and the nearest closer by 4 times than the next. The roots of both ends
/// are exact (eigenvalues, or Newton confirmed by the count), so a clear
/// pairing needs no Newton.
pub(super) fn partner(l0: C64, own: &[Root], theirs: &[Root]) -> Option<C64> {
    let nearest = |z: C64, list: &[Root]| -> Option<(C64, f64, f64)> {
        let mut best: Option<(C64, f64)> = None;
        let mut second = f64::INFINITY;
        for r in list {
            let d = (r.lambda - z).norm();
            match best {
                Some((_, bd)) if d >= bd => second = second.min(d),
                _ => {
                    if let Some((_, bd)) = best {
                        second = second.min(bd);
                    }
                    best = Some((r.lambda, d));
                }
            }
        }
        best.map(|(l, d)| (l, d, second))
    };
    let (l1, d, second) = nearest(l0, theirs)?;
    let (back, _, _) = nearest(l1, own)?;
    (back == l0 && d < 0.25 * second).then_some(l1)
}

/// Adds the root `l` to `roots` in the form they are listed in (the member
/// of a conjugate pair with `Im >= 0`, a real root's rounding-level
/// imaginary part dropped) unless it is there already (to 1e-9).
fn add_root(roots: &mut Vec<Root>, l: C64, error: f64) {
    let l = if l.im < 0.0 { l.conj() } else { l };
    let l = if l.im.abs() < 1e-12 * l.norm().max(1.0) { C64::new(l.re, 0.0) } else { l };
    if !roots.iter().any(|o| (o.lambda - l).norm() < 1e-9 * l.norm().max(1.0)) {
        roots.push(Root { lambda: l, error });
    }
}

/// Chebyshev nodes of the collocation that starts a set of roots to be
/// confirmed by the argument principle: its eigenvalues need only be close
/// enough for Newton, the count says whether any is missing.
pub(super) const COARSE_NODES: usize = 12;

/// Evaluations of the characteristic matrix allowed for one count by the
/// argument principle: for the paper models a count takes 50-250; a count
/// that needs more (a long delay's many roots near the line, or a far line
/// of large `exp(-c tau)`) is left to collocation.
const COUNT_BUDGET: usize = 4000;

/// The evaluations a count may take for `n` states: [`COUNT_BUDGET`], or as
/// many as cost the same as 4000 evaluations of 20 states where the
/// matrices are smaller (an evaluation is an `n x n` LU, `n^3 / 3`
/// operations; 3 states: 1.2 million evaluations, about 0.3 s). A long
/// delay needs many: the contour reaches `8 n` times the root bound and
/// `det Delta(c + i omega)` turns at a rate of the delay.
pub(crate) fn count_budget(n: usize) -> usize {
    let n = n.max(1) as f64;
    (COUNT_BUDGET as f64 * (20.0 / n).powi(3)).max(COUNT_BUDGET as f64) as usize
}

/// States beyond which a count is not tried: each of its evaluations is an
/// `n x n` complex LU, and the walk's length grows with `n` (a 500-state
/// model: 0.05 s an evaluation, thousands of them), where the shifts of
/// [`crate::analysis::spectrum::arnoldi`] take seconds.
pub(super) const COUNT_MAX_STATES: usize = 64;

/// Whether the argument principle is affordable for `lin`.
pub(super) fn countable(lin: &Linearization) -> bool {
    lin.n() <= COUNT_MAX_STATES
}

/// Whether `roots` (conjugate pairs listed once) are all the roots right of
/// a line `Re lambda = c` with `c <= 0` and `c` below the rightmost of them,
/// by the argument principle ([`crate::analysis::winding`]): then their
/// unstable count and their rightmost root are the model's. Where the count
/// is larger, the roots missing are looked for by Newton from the walk's
/// dips of `|det Delta|` (a root near the line, e.g. one that just crossed
/// it) and added. The roots right of the line get `error` 0: they are the
/// complete set there, whatever collocation would have given.
pub(super) fn complete(lin: &Linearization, roots: &mut Vec<Root>) -> bool {
    if !countable(lin) {
        return false;
    }
    let Some(c) = count_line(lin, roots) else { return false };
    let Ok(count) = crate::analysis::winding::roots_right_of(lin, c, count_budget(lin.n())) else { return false };
    let right = |roots: &[Root]| -> usize {
        roots.iter().filter(|r| r.lambda.re > c).map(|r| if r.lambda.im > 0.0 { 2 } else { 1 }).sum()
    };
    if right(roots) < count.roots {
        let starts = count.dips.iter().map(|&w| C64::new(c, w)).chain(std::iter::once(C64::new(c, 0.0)));
        for start in starts {
            if let Some(l) = lin.refine(start).filter(|l| l.is_finite() && l.re > c) {
                add_root(roots, l, 0.0);
            }
        }
        roots.sort_by(|a, b| b.lambda.re.total_cmp(&a.lambda.re));
    }
    if right(roots) != count.roots {
        return false;
    }
    for r in roots.iter_mut().filter(|r| r.lambda.re > c) {
        r.error = 0.0;
    }
    true
}

/// The line for [`complete`]: 0 itself when clear of every root and below
/// the rightmost, else a point of the first gap below both: its middle, or
/// nearer its upper end where the middle is far left of a long delay
/// (`exp(-c tau)`, and with it the contour, grows; `-c tau <= 1` keeps them
/// small). None when there is no such gap, or only one far left (where
/// collocation is the cheaper way).
pub(super) fn count_line(lin: &Linearization, roots: &[Root]) -> Option<f64> {
    let mut re: Vec<f64> = roots.iter().map(|r| r.lambda.re).collect();
    re.sort_by(|a, b| b.total_cmp(a));
    let &first = re.first()?;
    let size = roots.iter().map(|r| r.lambda.norm()).fold(1.0, f64::max);
    let margin = 1e-6 * size;
    let top = first.min(0.0);
    let tau_max = lin.delays.iter().copied().fold(0.0, f64::max);
    let clear = |c: f64| re.iter().all(|r| (r - c).abs() > margin);
    let c = if clear(0.0) && first > margin {
        0.0
    } else {
        // (below the last root: as far below it as it is from 0, or 1 rad/s)
        let last = re[re.len() - 1];
        let floor = last - last.abs().max(1.0);
        re.windows(2)
            .map(|w| (w[0], 0.5 * (w[0] + w[1])))
            .chain(std::iter::once((last, 0.5 * (last + floor))))
            .map(|(upper, mid)| {
                let near = if tau_max > 0.0 { mid.max(-1.0 / tau_max) } else { mid };
                if near < upper - margin {
                    near
                } else {
                    mid
                }
            })
            .find(|&c| c < top - margin && clear(c))?
    };
    (-c * tau_max <= 3.0).then_some(c)
}

/// The roots `prev` followed to the linearisation `lin` by Newton, each its
/// collocation error estimate carried along. A root that does not converge,
/// jumps or merges with another is dropped: whether the rest are all the
/// roots that matter is for [`complete`] to say. A real root is also
/// followed from just off the axis, so that two real roots meeting and
/// leaving as a pair are followed. None when no root is left.
pub(super) fn track(lin: &Linearization, prev: &[Root]) -> Option<Vec<Root>> {
    let mut out: Vec<Root> = Vec::with_capacity(prev.len());
    for r in prev {
        let near = |l: &C64| l.is_finite() && (l - r.lambda).norm() <= 0.25 * r.lambda.norm().max(1.0);
        if let Some(l) = lin.refine(r.lambda).filter(near) {
            add_root(&mut out, l, r.error);
            // a pair that met on the real axis leaves as two real roots: the
            // other one mirrored about where the pair was
            if r.lambda.im > 0.0 && l.im.abs() < 1e-12 * l.norm().max(1.0) {
                if let Some(l2) = lin.refine(C64::new(2.0 * r.lambda.re - l.re, 0.0)).filter(near) {
                    add_root(&mut out, l2, r.error);
                }
            }
        }
        if r.lambda.im == 0.0 {
            let off = C64::new(r.lambda.re, 1e-3 * r.lambda.norm().max(1e-3));
            if let Some(l) = lin.refine(off).filter(near) {
                add_root(&mut out, l, r.error);
            }
        }
    }
    out.sort_by(|a, b| b.lambda.re.total_cmp(&a.lambda.re));
    (!out.is_empty()).then_some(out)
}
