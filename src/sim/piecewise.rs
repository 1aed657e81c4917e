//! Systems piecewise affine in T: affine on each cell `[T_i, T_i+1]` of a grid (a gridded
//! controller interpolated linearly between its grid points, docs/simulation.md §2.1), and
//! their exact zero-order-hold stepping: one [`ZohPropagator`] per cell over that cell's range,
//! so the a priori bound of docs/simulation.md §5 holds on every cell as it does on the box.
//!
//! The cell used at T is [`crate::lpv::vertex::cell_index`] (the one rule of the LPV type):
//! the cell whose lower end is the last grid point <= T, the last cell closed at the upper
//! bound. At a grid point the two neighbouring cells agree up to rounding (the interpolation
//! is continuous). A one-cell system is exactly the affine system and its propagator.

use nalgebra::DVector;

use crate::error::{Error, Result};
use crate::lpv::vertex::cell_index;
use crate::sim::affine::AffineLinear;
use crate::sim::zoh::{Scheme, ZohPropagator, ZohTolerance};

/// A system affine in T on each cell of `breaks` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseAffine {
    /// The cell ends `T_0 < T_1 < ... < T_N` (degF): cell i is `[T_i, T_i+1]`.
    pub breaks: Vec<f64>,
    /// The affine system of each cell (N of them, equal dimensions).
    pub cells: Vec<AffineLinear>,
}

impl PiecewiseAffine {
    /// Build and check: breaks finite and strictly increasing, one system per cell, all of
    /// the same dimensions.
    pub fn new(breaks: Vec<f64>, cells: Vec<AffineLinear>) -> Result<Self> {
        if breaks.len() < 2 || cells.len() + 1 != breaks.len() {
            return Err(Error::dimension(
                "piecewise cells",
                format!(
                    "{} (one per interval of the breaks)",
                    breaks.len().max(2) - 1
                ),
                cells.len(),
            ));
        }
        if breaks.iter().any(|t| !t.is_finite()) || breaks.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "piecewise breaks",
                format!("must be finite and strictly increasing, got {breaks:?}"),
            ));
        }
        let dims = |s: &AffineLinear| (s.nx(), s.nw(), s.ny());
        if let Some(i) = cells.iter().position(|c| dims(c) != dims(&cells[0])) {
            return Err(Error::dimension(
                format!("piecewise cell {i}"),
                format!("{:?} (states, inputs, outputs)", dims(&cells[0])),
                format!("{:?}", dims(&cells[i])),
            ));
        }
        Ok(PiecewiseAffine { breaks, cells })
    }

    /// One affine system over `[t_lo, t_hi]`.
    pub fn single(sys: AffineLinear, t_lo: f64, t_hi: f64) -> Result<Self> {
        Self::new(vec![t_lo, t_hi], vec![sys])
    }

    /// Index of the cell used at T (clamped to the first and last cell outside the range).
    pub fn cell_of(&self, t: f64) -> usize {
        cell_index(&self.breaks, t)
    }

    /// The affine system used at T.
    pub fn at(&self, t: f64) -> &AffineLinear {
        &self.cells[self.cell_of(t)]
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.cells[0].nx()
    }
    /// Number of inputs w.
    pub fn nw(&self) -> usize {
        self.cells[0].nw()
    }
    /// Number of outputs y.
    pub fn ny(&self) -> usize {
        self.cells[0].ny()
    }

    /// The outputs y = C(T) x + D(T) w of the cell holding T, written into `y`.
    pub fn output_into(&self, t: f64, x: &DVector<f64>, w: &[f64], y: &mut [f64]) {
        self.at(t).output_into(t, x, w, y)
    }

    /// Output `i` alone, of the cell holding T ([`AffineLinear::output_row`]).
    pub fn output_row(&self, t: f64, x: &[f64], w: &[f64], i: usize) -> f64 {
        self.at(t).output_row(t, x, w, i)
    }
}

/// Exact zero-order-hold stepping of a [`PiecewiseAffine`] system: one propagator per cell,
/// each over its cell's T range (module docs).
pub struct PiecewiseZoh {
    breaks: Vec<f64>,
    cells: Vec<ZohPropagator>,
}

impl PiecewiseZoh {
    /// Propagators for every cell of `sys` with the tolerance `tol`.
    pub fn new(sys: &PiecewiseAffine, tol: ZohTolerance) -> Result<Self> {
        let cells = sys
            .cells
            .iter()
            .enumerate()
            .map(|(i, c)| ZohPropagator::new(c, sys.breaks[i], sys.breaks[i + 1], tol))
            .collect::<Result<_>>()?;
        Ok(PiecewiseZoh {
            breaks: sys.breaks.clone(),
            cells,
        })
    }

    /// One step `x <- Phi(T) x + Gamma(T) w` of length `h` with the cell holding T.
    pub fn step(&mut self, x: &mut DVector<f64>, t: f64, w: &[f64], h: f64) -> Result<()> {
        if !t.is_finite() {
            return Err(Error::invalid("T", format!("non-finite {t}")));
        }
        let i = cell_index(&self.breaks, t);
        self.cells[i].step(x, t, w, h)
    }

    /// The scheme of every cell for step size `h`.
    pub fn schemes(&mut self, h: f64) -> Result<Vec<Scheme>> {
        self.cells.iter_mut().map(|c| c.scheme(h)).collect()
    }

    /// Matrix exponentials computed so far, over all cells.
    pub fn exponentials(&self) -> u64 {
        self.cells.iter().map(ZohPropagator::exponentials).sum()
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::ControllerFile;
    use crate::sim::closed_loop::{closed_loop, closed_loop_piecewise, out};
    use crate::sim::{fixture, LoopSettings, ScheduledController, Scheduling};

    /// The controller under test: HYPERLPV_CONTROLLER when it names a file (a synthesized
    /// controller with certificates), else the test fixture.
    fn box_file() -> ControllerFile {
        match std::env::var("HYPERLPV_CONTROLLER") {
            Ok(p) if std::path::Path::new(&p).exists() => {
                ControllerFile::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
            }
            _ => fixture::fixture_controller(),
        }
    }

    fn eleven_points() -> Vec<f64> {
        (0..=10).map(|k| 500.0 * k as f64).collect()
    }

    /// Issue 13 item 5: a box controller sampled on an 11-point grid and stored gridded runs
    /// the same loop in the simulation core: per-cell coefficients against the box loop at
    /// frozen temperatures, and the seed's Fig. 9 scenario stepped cell by cell against the
    /// one-cell propagator of the box loop.
    #[test]
    fn a_sampled_box_controller_runs_the_same_loop() {
        let boxed = box_file();
        let gridded = boxed.sampled_on_grid(&eleven_points()).unwrap();
        // the gridded file round-trips through JSON and validation (certificates re-checked)
        let gridded = ControllerFile::from_json(&gridded.to_json()).unwrap();
        assert_eq!(gridded.vertices.len(), 11);
        let plant = crate::sim::plant::from_model_and_design(&boxed.design).unwrap();
        let kb = ScheduledController::from_file(&boxed).unwrap();
        let kg = ScheduledController::from_file(&gridded).unwrap();
        assert_eq!(kg.cells(), 10);
        let s = LoopSettings {
            delta_damping: 0.4,
            delta_frequency: -0.7,
            delta_mode_shape: 0.2,
            ..Default::default()
        };
        assert!(
            closed_loop(&plant, &kg, &s).is_err(),
            "gridded: per cell only"
        );
        let lb = closed_loop(&plant, &kb, &s).unwrap();
        let lg = closed_loop_piecewise(&plant, &kg, &s).unwrap();
        assert_eq!(lg.cells.len(), 10);
        let mut worst = 0.0f64;
        for t in [
            0.0, 1.0, 499.9, 500.0, 1234.5, 2500.0, 4321.0, 4999.0, 5000.0,
        ] {
            let g = lg.at(t);
            for (mb, mg) in [
                (lb.a(t), g.a(t)),
                (lb.b(t), g.b(t)),
                (&lb.c0 + &lb.c1 * t, &g.c0 + &g.c1 * t),
                (&lb.d0 + &lb.d1 * t, &g.d0 + &g.d1 * t),
            ] {
                worst = worst.max((&mb - &mg).amax() / mb.amax().max(1.0));
            }
        }
        eprintln!("frozen loop matrices: max relative difference {worst:.2e}");
        assert!(worst < 1e-12, "{worst:e}");
        // the frozen scheduling modes use the end points of the grid
        for sch in [Scheduling::FrozenLow, Scheduling::FrozenHigh] {
            assert_eq!(kb.at(1234.0, sch).unwrap(), kg.at(1234.0, sch).unwrap());
        }
        // Fig. 9: 0.1 rad elevon step, T 0 -> 5000 degF over 10 s, h = 1e-2
        let tol = ZohTolerance::default();
        let one = PiecewiseAffine::single(lb.clone(), kb.t_lo, kb.t_hi).unwrap();
        let mut pb = ZohPropagator::new(&lb, kb.t_lo, kb.t_hi, tol).unwrap();
        let mut p1 = PiecewiseZoh::new(&one, tol).unwrap();
        let mut pg = PiecewiseZoh::new(&lg, tol).unwrap();
        for s in pg.schemes(1e-2).unwrap() {
            if let Scheme::Table { bound, .. } = s {
                assert!(bound <= tol.local, "cell bound {bound:e}");
            }
        }
        let n = lb.nx();
        let (mut xb, mut x1, mut xg) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
        let (mut yb, mut yg) = (vec![0.0; out::COUNT], vec![0.0; out::COUNT]);
        let (mut diff, mut scale) = (0.0f64, 0.0f64);
        let h = 1e-2;
        for k in 0..1000 {
            let t = 5000.0 * (k as f64 * h) / 10.0;
            pb.step(&mut xb, t, &[0.1], h).unwrap();
            p1.step(&mut x1, t, &[0.1], h).unwrap();
            pg.step(&mut xg, t, &[0.1], h).unwrap();
            let t1 = 5000.0 * ((k + 1) as f64 * h) / 10.0;
            lb.output_into(t1, &xb, &[0.1], &mut yb);
            lg.output_into(t1, &xg, &[0.1], &mut yg);
            diff = diff.max((yb[out::ALPHA] - yg[out::ALPHA]).abs());
            scale = scale.max(yb[out::ALPHA].abs());
        }
        assert_eq!(
            xb.as_slice(),
            x1.as_slice(),
            "one cell: the box propagator bit for bit"
        );
        eprintln!("Fig. 9 alpha: max |box - gridded| {diff:.2e}, max |alpha| {scale:.2e}");
        assert!(diff <= 1e-9 * scale, "{diff:e} vs {scale:e}");
    }

    /// Each cell is stepped by the propagator of the cell's own affine loop over the cell's
    /// range (bit for bit), whose a priori bound (docs/simulation.md §5, tested against fresh
    /// exponentials in `zoh`) is within the requested 1e-12 for the FMU's step sizes.
    #[test]
    fn every_cell_is_its_own_propagator_within_the_bound() {
        let file = fixture::fixture_controller()
            .sampled_on_grid(&eleven_points())
            .unwrap();
        let plant = crate::sim::plant::from_model_and_design(&file.design).unwrap();
        let k = ScheduledController::from_file(&file).unwrap();
        let sys = closed_loop_piecewise(&plant, &k, &LoopSettings::default()).unwrap();
        let tol = ZohTolerance::default();
        let mut prop = PiecewiseZoh::new(&sys, tol).unwrap();
        for h in [1e-3, 1e-2] {
            for s in prop.schemes(h).unwrap() {
                match s {
                    Scheme::Table { bound, .. } => assert!(bound <= tol.local, "{bound:e}"),
                    other => panic!("expected a table per cell, got {other:?}"),
                }
            }
        }
        for &t in &[0.0, 730.0, 2500.0, 2999.999, 5000.0] {
            let cell = sys.cell_of(t);
            let c = &sys.cells[cell];
            let mut own =
                ZohPropagator::new(c, sys.breaks[cell], sys.breaks[cell + 1], tol).unwrap();
            let x0 = DVector::from_fn(c.nx(), |i, _| ((i * 7 % 5) as f64 - 2.0) * 1e-2);
            let (mut x, mut y) = (x0.clone(), x0);
            prop.step(&mut x, t, &[0.1], 1e-3).unwrap();
            own.step(&mut y, t, &[0.1], 1e-3).unwrap();
            assert_eq!(x.as_slice(), y.as_slice(), "T {t}, cell {cell}");
        }
        assert_eq!(sys.cell_of(5000.0), 9);
        assert_eq!(sys.cell_of(500.0), 1);
    }
}
