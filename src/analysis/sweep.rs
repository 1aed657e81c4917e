//! Frequency sweeps of the mu bounds with refinement near the peaks.
//!
//! The grid is log-spaced (default: 200 points over `1e-2 .. 1e3` rad/s, docs/analysis.md). Each
//! frequency is warm-started from the previous one (upper bound: its `D, G` give a verified
//! starting bound; lower bound: its power-iteration vectors are an extra start). After the
//! grid, the upper-bound peak is refined by a golden-section search in `log w` over the
//! bracket formed by the peak's two grid neighbours, and the lower-bound peak by a local dense
//! grid over its bracket. Refined points are added to the returned list (sorted by
//! frequency); the peaks are the maxima over all evaluated points, each a verified value.

use super::lower::{mu_lower, MuLower, MuLowerOptions};
use super::mu::{mu_upper_warm, MuUpper, MuUpperOptions};
use super::structure::BlockStructure;
use crate::error::{Error, Result};
use crate::lti::{CMatrix, StateSpace};

/// Bounds at one frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct MuPoint {
    /// Frequency, rad/s.
    pub w: f64,
    /// Verified upper bound.
    pub upper: f64,
    /// Checked lower bound (0 if none passed the check).
    pub lower: f64,
    /// Whether the upper-bound iteration met its tolerance.
    pub converged: bool,
    /// The verified slack of the upper bound over its rounding allowance ([`super::MuUpper::slack`]).
    pub upper_slack: f64,
    /// SDP steps used.
    pub sdp_solves: usize,
}

/// A sweep: points sorted by frequency and the two peaks.
#[derive(Debug, Clone, PartialEq)]
pub struct MuSweep {
    /// The evaluated frequencies with their bounds, sorted by frequency.
    pub points: Vec<MuPoint>,
    /// `(w, value)` of the largest upper bound.
    pub upper_peak: (f64, f64),
    /// `(w, value)` of the largest lower bound.
    pub lower_peak: (f64, f64),
    /// Solver notes (non-`Solved` statuses, failed steps), prefixed by the frequency.
    pub notes: Vec<String>,
    /// Total SDP steps.
    pub sdp_solves: usize,
}

/// Sweep options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuSweepOptions {
    /// Options of the D-G upper bound at each frequency.
    pub upper: MuUpperOptions,
    /// Options of the power-iteration lower bound at each frequency.
    pub lower: MuLowerOptions,
    /// Refine near the peaks.
    pub refine: bool,
    /// Golden-section evaluations for the upper peak (and points of the local lower grid).
    pub refine_evals: usize,
    /// Compute the lower bound (it is cheap; off only for timing the upper bound alone).
    pub with_lower: bool,
}

impl Default for MuSweepOptions {
    fn default() -> Self {
        MuSweepOptions {
            upper: MuUpperOptions::default(),
            lower: MuLowerOptions::default(),
            refine: true,
            refine_evals: 12,
            with_lower: true,
        }
    }
}

/// `n >= 2` log-spaced frequencies from `w_min` to `w_max` (rad/s), both included.
pub fn log_grid(w_min: f64, w_max: f64, n: usize) -> Result<Vec<f64>> {
    if !(w_min > 0.0 && w_max > w_min && w_max.is_finite()) {
        return Err(Error::invalid(
            "frequency grid",
            format!("need 0 < w_min < w_max < inf, got {w_min} .. {w_max}"),
        ));
    }
    if n < 2 {
        return Err(Error::invalid("frequency grid", "need at least 2 points"));
    }
    let (a, b) = (w_min.log10(), w_max.log10());
    Ok((0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect())
}

/// The default grid (docs/analysis.md §5): 200 log-spaced points over `1e-2 .. 1e3` rad/s.
pub fn default_grid() -> Vec<f64> {
    log_grid(1e-2, 1e3, 200).expect("valid constants")
}

struct Evaluator<'a, F> {
    s: &'a BlockStructure,
    f: F,
    opts: MuSweepOptions,
    notes: Vec<String>,
    solves: usize,
}

impl<F: FnMut(f64) -> Result<CMatrix>> Evaluator<'_, F> {
    fn eval(
        &mut self,
        w: f64,
        warm_u: Option<&MuUpper>,
        warm_l: Option<&MuLower>,
    ) -> Result<(MuPoint, MuUpper, Option<MuLower>)> {
        let m = (self.f)(w)?;
        // The (cheap) lower bound first: it can end the upper-bound iteration early.
        let l = if self.opts.with_lower {
            Some(mu_lower(self.s, &m, warm_l, &self.opts.lower)?)
        } else {
            None
        };
        let lv = l.as_ref().map(|l| l.value);
        let u = mu_upper_warm(self.s, &m, warm_u, lv, &self.opts.upper)?;
        for n in &u.notes {
            self.notes.push(format!("w = {w:.6e} rad/s: {n}"));
        }
        self.solves += u.sdp_solves;
        Ok((
            MuPoint {
                w,
                upper: u.beta,
                lower: l.as_ref().map_or(0.0, |l| l.value),
                converged: u.converged,
                upper_slack: u.slack(),
                sdp_solves: u.sdp_solves,
            },
            u,
            l,
        ))
    }
}

/// Sweep the bounds of `M(jw) = f(w)` over `grid` (rad/s, positive, increasing).
pub fn mu_sweep<F: FnMut(f64) -> Result<CMatrix>>(
    s: &BlockStructure,
    grid: &[f64],
    f: F,
    opts: &MuSweepOptions,
) -> Result<MuSweep> {
    if grid.is_empty() {
        return Err(Error::invalid("frequency grid", "empty"));
    }
    for (i, w) in grid.iter().enumerate() {
        if !(w.is_finite() && *w >= 0.0) || (i > 0 && *w <= grid[i - 1]) {
            return Err(Error::invalid(
                "frequency grid",
                format!("entry {i} = {w}: need finite, >= 0, strictly increasing"),
            ));
        }
    }
    let mut ev = Evaluator {
        s,
        f,
        opts: *opts,
        notes: Vec::new(),
        solves: 0,
    };
    let mut pts: Vec<MuPoint> = Vec::with_capacity(grid.len() + 2 * opts.refine_evals);
    let mut ups: Vec<MuUpper> = Vec::with_capacity(grid.len());
    let mut lows: Vec<Option<MuLower>> = Vec::with_capacity(grid.len());
    for &w in grid {
        let (p, u, l) = ev.eval(w, ups.last(), lows.last().and_then(|l| l.as_ref()))?;
        pts.push(p);
        ups.push(u);
        lows.push(l);
    }
    let mut extra: Vec<MuPoint> = Vec::new();
    if opts.refine && grid.len() >= 3 && grid[0] > 0.0 {
        // Upper peak: golden section on log w over the neighbours' bracket.
        let k = argmax(pts.iter().map(|p| p.upper));
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(grid.len() - 1));
        let (mut a, mut b) = (grid[lo].ln(), grid[hi].ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = b - g * (b - a);
        let mut x2 = a + g * (b - a);
        let warm = ups[k].clone();
        let warm_l = lows[k].clone();
        let (p1, _, _) = ev.eval(x1.exp(), Some(&warm), warm_l.as_ref())?;
        let (p2, _, _) = ev.eval(x2.exp(), Some(&warm), warm_l.as_ref())?;
        let (mut f1, mut f2) = (p1.upper, p2.upper);
        extra.push(p1);
        extra.push(p2);
        for _ in 2..opts.refine_evals {
            if f1 >= f2 {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - g * (b - a);
                let (p, _, _) = ev.eval(x1.exp(), Some(&warm), warm_l.as_ref())?;
                f1 = p.upper;
                extra.push(p);
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + g * (b - a);
                let (p, _, _) = ev.eval(x2.exp(), Some(&warm), warm_l.as_ref())?;
                f2 = p.upper;
                extra.push(p);
            }
        }
        // Lower peak: local dense grid over its bracket (the lower bound is not smooth).
        let k = argmax(pts.iter().map(|p| p.lower));
        if pts[k].lower > 0.0 {
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(grid.len() - 1));
            let (a, b) = (grid[lo].ln(), grid[hi].ln());
            let nl = (opts.refine_evals / 2).max(2);
            for i in 1..nl {
                let x = a + (b - a) * i as f64 / nl as f64;
                if (x - grid[k].ln()).abs() < 1e-12 {
                    continue;
                }
                let (p, _, _) = ev.eval(x.exp(), Some(&ups[k]), lows[k].as_ref())?;
                extra.push(p);
            }
        }
    }
    pts.extend(extra);
    pts.sort_by(|p, q| p.w.total_cmp(&q.w));
    let ku = argmax(pts.iter().map(|p| p.upper));
    let kl = argmax(pts.iter().map(|p| p.lower));
    Ok(MuSweep {
        upper_peak: (pts[ku].w, pts[ku].upper),
        lower_peak: (pts[kl].w, pts[kl].lower),
        points: pts,
        notes: ev.notes,
        sdp_solves: ev.solves,
    })
}

/// [`mu_sweep`] on the frequency response `M(jw)` of a state-space system (its outputs are
/// `z`, its inputs `w`).
pub fn mu_sweep_ss(
    s: &BlockStructure,
    sys: &StateSpace,
    grid: &[f64],
    opts: &MuSweepOptions,
) -> Result<MuSweep> {
    if sys.ny() != s.rows() || sys.nu() != s.cols() {
        return Err(Error::dimension(
            "system for the mu sweep",
            format!("{} outputs x {} inputs", s.rows(), s.cols()),
            format!("{} outputs x {} inputs", sys.ny(), sys.nu()),
        ));
    }
    mu_sweep(s, grid, |w| sys.freq_response(w), opts)
}

fn argmax(v: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, x) in v.enumerate() {
        if x > best.1 {
            best = (i, x);
        }
    }
    best.0
}
