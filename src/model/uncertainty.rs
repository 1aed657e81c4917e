//! Uncertainty description (docs/model.md §7, seed "Controller Synthesis"): real parametric errors of
//! 20 % in the damping (real part r of the elastic poles) and 5 % in the natural frequency
//! (imaginary part i), and a complex multiplicative error on the alpha measurement, W_c = 0.05
//! (mode-shape uncertainty).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::lpv::modal::skew_j;
use crate::lpv::ModalLpv;

/// Seed: "robust to errors of 20% in the damping".
pub const DAMPING_LEVEL: f64 = 0.20;
/// Seed: "and 5% in the natural frequency".
pub const FREQUENCY_LEVEL: f64 = 0.05;
/// Seed: mode-shape uncertainty weight W_c = 0.05 on the alpha measurement.
pub const MODE_SHAPE_WEIGHT: f64 = 0.05;

/// Uncertainty levels of a design (defaults: the seed's).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UncertaintyLevels {
    /// Relative level on r (delta1 channel).
    pub damping: f64,
    /// Relative level on i (delta2 channel).
    pub frequency: f64,
    /// W_c on alpha_meas = (1 + W_c Delta_c) alpha.
    pub mode_shape: f64,
}

impl Default for UncertaintyLevels {
    fn default() -> Self {
        UncertaintyLevels {
            damping: DAMPING_LEVEL,
            frequency: FREQUENCY_LEVEL,
            mode_shape: MODE_SHAPE_WEIGHT,
        }
    }
}

impl UncertaintyLevels {
    /// Refuse negative or non-finite levels, naming the level.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("damping", self.damping),
            ("frequency", self.frequency),
            ("mode_shape", self.mode_shape),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(Error::invalid(
                    format!("uncertainty level {name}"),
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// A_e(T, delta1, delta2) = A_e(T) + delta1 l_r r(T) I_2 + delta2 l_i i(T) J,
    /// J = [0 -1; 1 0]; delta1, delta2 in [-1, 1] (checked).
    pub fn perturbed_a_e(
        &self,
        mode: &ModalLpv,
        t: f64,
        delta1: f64,
        delta2: f64,
    ) -> Result<DMatrix<f64>> {
        for (name, d) in [("delta_damping", delta1), ("delta_frequency", delta2)] {
            if !d.is_finite() || d.abs() > 1.0 {
                return Err(Error::invalid(name, format!("must be in [-1, 1], got {d}")));
            }
        }
        Ok(mode.a(t)
            + DMatrix::identity(2, 2) * (delta1 * self.damping * mode.r(t))
            + skew_j() * (delta2 * self.frequency * mode.i(t)))
    }

    /// The perturbed pole pair's (r, i) at T.
    pub fn perturbed_modal(&self, mode: &ModalLpv, t: f64, delta1: f64, delta2: f64) -> (f64, f64) {
        (
            mode.r(t) * (1.0 + delta1 * self.damping),
            mode.i(t) * (1.0 + delta2 * self.frequency),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::elastic::SEED_MODE;

    #[test]
    fn perturbation_scales_r_and_i() {
        let u = UncertaintyLevels::default();
        let a = u.perturbed_a_e(&SEED_MODE, 5000.0, 1.0, -1.0).unwrap();
        let (r, i) = u.perturbed_modal(&SEED_MODE, 5000.0, 1.0, -1.0);
        assert!((a[(0, 0)] - r).abs() < 1e-14 && (a[(1, 0)] - i).abs() < 1e-13);
        assert!((r - 1.2 * SEED_MODE.r(5000.0)).abs() < 1e-14);
        assert!((i - 0.95 * SEED_MODE.i(5000.0)).abs() < 1e-13);
        assert!(u
            .perturbed_a_e(&SEED_MODE, 0.0, 1.5, 0.0)
            .unwrap_err()
            .to_string()
            .contains("delta_damping"));
        let bad = UncertaintyLevels {
            frequency: -0.1,
            ..u
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("frequency"));
    }
}
