//! Frequency sweeps of the mu bounds with refinement near the peaks.
//!
//! The grid is log-spaced (default: 200 points over `1e-2 .. 1e3` rad/s, docs/analysis.md). Each
//! frequency is warm-started from the previous one (upper bound: its `D, G` give a verified
//! starting bound; lower bound: its power-iteration vectors are an extra start). After the
//! grid, the upper-bound peak is refined by a golden-section search in `log w` over the
//! bracket formed by the peak's two grid neighbours, and the lower-bound peak by a local dense
//! grid over its bracket. Refined points are added to the returned list (sorted by
//! frequency); the peaks are the maxima over all evaluated points, each a verified value.

use super::fast::{mu_upper_fast, FastMuOptions};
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
    check_grid(grid)?;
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
    check_system(s, sys)?;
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

/// Options of [`mu_sweep_screened`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenedSweepOptions {
    /// The fast bound at every frequency (the screening).
    pub fast: FastMuOptions,
    /// The LMI D-G bound at the peak frequencies.
    pub lmi: MuUpperOptions,
    /// The power-iteration lower bound at every frequency.
    pub lower: MuLowerOptions,
    /// Refine near the peaks (golden section on the fast bound, local grid on the lower one).
    pub refine: bool,
    /// Evaluations of each refinement.
    pub refine_evals: usize,
    /// At most this many LMI solves per sweep (module docs of [`mu_sweep_screened`]).
    pub max_lmi_points: usize,
    /// The fast bound of the screening pass (reduced effort, still verified).
    pub screen_fast: FastMuOptions,
    /// The lower bound of the screening pass (reduced effort, still checked).
    pub screen_lower: MuLowerOptions,
    /// Grid points whose screening upper bound is at least this fraction of the largest
    /// screening lower bound get the full `fast` and `lower` effort (docs/analysis.md §7).
    pub screen_fraction: f64,
}

impl Default for ScreenedSweepOptions {
    fn default() -> Self {
        let base = MuSweepOptions::default();
        ScreenedSweepOptions {
            fast: FastMuOptions::default(),
            lmi: base.upper,
            lower: base.lower,
            refine: base.refine,
            refine_evals: base.refine_evals,
            max_lmi_points: 8,
            screen_fast: FastMuOptions {
                max_stages: 1,
                max_iter: 10,
                rel_tol: 1e-6,
                skew_evals: 6,
                ..FastMuOptions::default()
            },
            screen_lower: MuLowerOptions {
                restarts: 0,
                max_iter: 10,
                real_search: false,
                ..base.lower
            },
            screen_fraction: 0.5,
        }
    }
}

/// A screened sweep: [`MuSweep`] whose `upper` at each point is the LMI bound where the LMI
/// ran and the fast bound elsewhere (both verified), with the screening values beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenedSweep {
    /// The sweep (points sorted by frequency; `upper_peak` is the largest point bound).
    pub sweep: MuSweep,
    /// The fast (screening) bound at each point, aligned with `sweep.points`.
    pub fast_upper: Vec<f64>,
    /// The scalings `(D, G)` (padded coordinates) that verify each fast bound, aligned with
    /// `sweep.points`, so a caller can re-check any of them ([`super::verify_upper`]).
    pub fast_scalings: Vec<(CMatrix, CMatrix)>,
    /// The LMI bound at the points where it ran, aligned with `sweep.points`.
    pub lmi_upper: Vec<Option<f64>>,
    /// `(w, value)` of the largest fast bound.
    pub fast_peak: (f64, f64),
    /// Whether `sweep.upper_peak` is an LMI value (false only when `max_lmi_points` ran out
    /// before the largest point bound was an LMI one: the peak is then a fast value, still
    /// verified, and a note says so).
    pub peak_is_lmi: bool,
}

/// Sweep with the fast bound ([`super::fast`]) at every frequency and the LMI D-G bound
/// ([`super::mu`]) only where it matters (docs/analysis.md §7). The grid is swept twice: a
/// screening pass at reduced effort (`screen_fast`, `screen_lower`), then the full effort at
/// the points whose screening bound is at least `screen_fraction` times the largest checked
/// lower bound (elsewhere the screening values stay: verified, possibly looser, and far below
/// the peak). After the grid and the refinement (full effort), the LMI runs at the point with the largest current bound (LMI value where it
/// ran, fast value elsewhere) until that point is an LMI one. Since both bounds are verified
/// at each point, the peak is the largest verified bound over all evaluated frequencies, and
/// it is an LMI value: every point without an LMI solve has a fast bound below it.
pub fn mu_sweep_screened<F: FnMut(f64) -> Result<CMatrix>>(
    s: &BlockStructure,
    grid: &[f64],
    mut f: F,
    opts: &ScreenedSweepOptions,
) -> Result<ScreenedSweep> {
    check_grid(grid)?;
    let mut notes = Vec::new();
    let mut ms: Vec<CMatrix> = Vec::new();
    let mut fast: Vec<MuUpper> = Vec::new();
    let mut lows: Vec<Option<MuLower>> = Vec::new();
    let mut ws: Vec<f64> = Vec::new();
    let full = Effort {
        lower: &opts.lower,
        fast: &opts.fast,
    };
    // Pass 1, the screening: every grid point at the reduced effort (both bounds still
    // verified / checked).
    let screen = Effort {
        lower: &opts.screen_lower,
        fast: &opts.screen_fast,
    };
    for &w in grid {
        let m = f(w)?;
        let (u, l) = bounds_at(
            s,
            &m,
            w,
            (fast.last(), lows.last().and_then(|l| l.as_ref())),
            &screen,
            &mut notes,
        )?;
        ms.push(m);
        fast.push(u);
        lows.push(Some(l));
        ws.push(w);
    }
    // Pass 2: the full effort where the screening bound is not far below the largest checked
    // lower bound (a point whose verified upper bound is below `screen_fraction` times a
    // lower bound of mu elsewhere is far from the peak). Each bound keeps the better value.
    let lmax = lows
        .iter()
        .map(|l| l.as_ref().map_or(0.0, |l| l.value))
        .fold(0.0, f64::max);
    for i in 0..ms.len() {
        if fast[i].beta < opts.screen_fraction * lmax {
            continue;
        }
        let (u, l) = bounds_at(
            s,
            &ms[i],
            ws[i],
            (Some(&fast[i]), lows[i].as_ref()),
            &full,
            &mut notes,
        )?;
        if u.beta < fast[i].beta {
            fast[i] = u;
        }
        if lows[i].as_ref().is_none_or(|x| l.value > x.value) {
            lows[i] = Some(l);
        }
    }
    let mut eval = |w: f64,
                    warm_u: Option<&MuUpper>,
                    warm_l: Option<&MuLower>,
                    notes: &mut Vec<String>|
     -> Result<(CMatrix, MuUpper, MuLower)> {
        let m = f(w)?;
        let (u, l) = bounds_at(s, &m, w, (warm_u, warm_l), &full, notes)?;
        Ok((m, u, l))
    };
    let ng = grid.len();
    if opts.refine && ng >= 3 && grid[0] > 0.0 {
        // Upper peak: golden section on log w of the fast bound over the neighbours' bracket.
        let k = argmax(fast.iter().map(|u| u.beta));
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(ng - 1));
        let (mut a, mut b) = (grid[lo].ln(), grid[hi].ln());
        let gr = 0.5 * (5f64.sqrt() - 1.0);
        let (wu, wl) = (fast[k].clone(), lows[k].clone());
        let mut at = |x: f64, notes: &mut Vec<String>| -> Result<f64> {
            let (m, u, l) = eval(x.exp(), Some(&wu), wl.as_ref(), notes)?;
            let v = u.beta;
            ms.push(m);
            fast.push(u);
            lows.push(Some(l));
            ws.push(x.exp());
            Ok(v)
        };
        let mut x1 = b - gr * (b - a);
        let mut x2 = a + gr * (b - a);
        let mut f1 = at(x1, &mut notes)?;
        let mut f2 = at(x2, &mut notes)?;
        for _ in 2..opts.refine_evals {
            if f1 >= f2 {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - gr * (b - a);
                f1 = at(x1, &mut notes)?;
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + gr * (b - a);
                f2 = at(x2, &mut notes)?;
            }
        }
        // Lower peak: local dense grid over its bracket.
        let k = argmax(
            lows[..ng]
                .iter()
                .map(|l| l.as_ref().map_or(0.0, |l| l.value)),
        );
        let lk = lows[k].as_ref().map_or(0.0, |l| l.value);
        if lk > 0.0 {
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(ng - 1));
            let (a, b) = (grid[lo].ln(), grid[hi].ln());
            let nl = (opts.refine_evals / 2).max(2);
            let (wu, wl) = (fast[k].clone(), lows[k].clone());
            for i in 1..nl {
                let x = a + (b - a) * i as f64 / nl as f64;
                if (x - grid[k].ln()).abs() < 1e-12 {
                    continue;
                }
                let (m, u, l) = eval(x.exp(), Some(&wu), wl.as_ref(), &mut notes)?;
                ms.push(m);
                fast.push(u);
                lows.push(Some(l));
                ws.push(x.exp());
            }
        }
    }
    // LMI at the points with the largest current bound until the largest is an LMI value.
    let np = ws.len();
    let mut lmi: Vec<Option<MuUpper>> = vec![None; np];
    let bound =
        |i: usize, lmi: &[Option<MuUpper>]| lmi[i].as_ref().map_or(fast[i].beta, |u| u.beta);
    let mut solves = 0;
    let mut runs = 0;
    let peak_is_lmi = loop {
        let k = argmax((0..np).map(|i| bound(i, &lmi)));
        if lmi[k].is_some() {
            break true;
        }
        if runs >= opts.max_lmi_points {
            notes.push(format!(
                "the LMI ran at {runs} points (max_lmi_points) and the largest bound, at w = \
                 {:.6e} rad/s, is still a fast (screening) value",
                ws[k]
            ));
            break false;
        }
        let lv = lows[k].as_ref().map(|l| l.value);
        let u = mu_upper_warm(s, &ms[k], Some(&fast[k]), lv, &opts.lmi)?;
        for n in &u.notes {
            notes.push(format!("w = {:.6e} rad/s (LMI bound): {n}", ws[k]));
        }
        solves += u.sdp_solves;
        runs += 1;
        lmi[k] = Some(u);
    };
    let mut rows: Vec<ScreenedRow> = (0..np)
        .map(|i| {
            let (u, lm) = match &lmi[i] {
                Some(u) => (u, Some(u.beta)),
                None => (&fast[i], None),
            };
            (
                MuPoint {
                    w: ws[i],
                    upper: u.beta,
                    lower: lows[i].as_ref().map_or(0.0, |l| l.value),
                    converged: u.converged,
                    upper_slack: u.slack(),
                    sdp_solves: u.sdp_solves,
                },
                fast[i].beta,
                lm,
                (fast[i].d.clone(), fast[i].g.clone()),
            )
        })
        .collect();
    rows.sort_by(|p, q| p.0.w.total_cmp(&q.0.w));
    let pts: Vec<MuPoint> = rows.iter().map(|r| r.0.clone()).collect();
    let fast_upper: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let lmi_upper: Vec<Option<f64>> = rows.iter().map(|r| r.2).collect();
    let fast_scalings: Vec<(CMatrix, CMatrix)> = rows.into_iter().map(|r| r.3).collect();
    let ku = argmax(pts.iter().map(|p| p.upper));
    let kl = argmax(pts.iter().map(|p| p.lower));
    let kf = argmax(fast_upper.iter().copied());
    Ok(ScreenedSweep {
        fast_peak: (pts[kf].w, fast_upper[kf]),
        sweep: MuSweep {
            upper_peak: (pts[ku].w, pts[ku].upper),
            lower_peak: (pts[kl].w, pts[kl].lower),
            points: pts,
            notes,
            sdp_solves: solves,
        },
        fast_upper,
        fast_scalings,
        lmi_upper,
        peak_is_lmi,
    })
}

/// One point of a screened sweep before sorting: the point, its fast bound, its LMI bound
/// (where it ran) and the fast bound's scalings `(D, G)`.
type ScreenedRow = (MuPoint, f64, Option<f64>, (CMatrix, CMatrix));

/// The options of one evaluation of [`mu_sweep_screened`] (screening or full effort).
struct Effort<'a> {
    lower: &'a MuLowerOptions,
    fast: &'a FastMuOptions,
}

/// The lower bound, then the fast upper bound (ended early near the lower bound) at one
/// frequency `w`; `warm`: previous results (upper, lower).
fn bounds_at(
    s: &BlockStructure,
    m: &CMatrix,
    w: f64,
    warm: (Option<&MuUpper>, Option<&MuLower>),
    effort: &Effort,
    notes: &mut Vec<String>,
) -> Result<(MuUpper, MuLower)> {
    let l = mu_lower(s, m, warm.1, effort.lower)?;
    let u = mu_upper_fast(s, m, warm.0, Some(l.value), effort.fast)?;
    for n in &u.notes {
        notes.push(format!("w = {w:.6e} rad/s (fast bound): {n}"));
    }
    Ok((u, l))
}

/// [`mu_sweep_screened`] on the frequency response of a state-space system.
pub fn mu_sweep_screened_ss(
    s: &BlockStructure,
    sys: &StateSpace,
    grid: &[f64],
    opts: &ScreenedSweepOptions,
) -> Result<ScreenedSweep> {
    check_system(s, sys)?;
    mu_sweep_screened(s, grid, |w| sys.freq_response(w), opts)
}

fn check_system(s: &BlockStructure, sys: &StateSpace) -> Result<()> {
    if sys.ny() != s.rows() || sys.nu() != s.cols() {
        return Err(Error::dimension(
            "system for the mu sweep",
            format!("{} outputs x {} inputs", s.rows(), s.cols()),
            format!("{} outputs x {} inputs", sys.ny(), sys.nu()),
        ));
    }
    Ok(())
}

fn check_grid(grid: &[f64]) -> Result<()> {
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
    Ok(())
}
