//! The frozen-parameter verification grid: closed-loop H-infinity norm and poles of the
//! plant and the scheduled controller frozen at each grid point.

use super::{closed_loop, FrozenPlant, LpvController};
use crate::error::Result;

/// One point of the frozen-parameter verification grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenPoint {
    /// The frozen parameter values (degF for temperature).
    pub theta: Vec<f64>,
    /// Closed-loop H-infinity norm (w to z) at the frozen parameter: the lower end of the
    /// bracket of [`crate::lti::hinf_norm`].
    pub hinf: f64,
    /// The upper end of that bracket (what a check against a bound must use); infinite when
    /// the iteration did not converge and no level could be proven.
    pub hinf_upper: f64,
    /// Frequency (rad/s) at which the H-infinity norm is attained.
    pub peak_frequency_rad_s: f64,
    /// Largest real part of the closed-loop poles.
    pub spectral_abscissa: f64,
}

/// Frozen-parameter check on a grid: `plant_at(theta)` gives the plant (synthesis model), and
/// the closed loop with `K(theta)` is evaluated for its H-infinity norm and poles.
pub fn frozen_grid<F>(
    controller: &LpvController,
    thetas: &[Vec<f64>],
    mut plant_at: F,
) -> Result<Vec<FrozenPoint>>
where
    F: FnMut(&[f64]) -> Result<FrozenPlant>,
{
    thetas
        .iter()
        .map(|th| {
            let p = plant_at(th)?;
            let cl = closed_loop(&p, &controller.at(th)?)?;
            let sa = cl.spectral_abscissa();
            let (h, hu, w) = if sa < 0.0 {
                let r = crate::lti::hinf::hinf_norm(&cl, 1e-6)?;
                (r.value, r.upper, r.peak_frequency_rad_s)
            } else {
                (f64::INFINITY, f64::INFINITY, f64::NAN)
            };
            Ok(FrozenPoint {
                theta: th.clone(),
                hinf: h,
                hinf_upper: hu,
                peak_frequency_rad_s: w,
                spectral_abscissa: sa,
            })
        })
        .collect()
}
