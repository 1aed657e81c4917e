//! Desired model P_des = P_r + P_e,des (docs/model.md §9, seed "Controller Synthesis"): "a highly
//! damped structural mode with a natural frequency near the open-loop structural frequency for
//! the cold model", omega = 2.6 Hz and zeta = 0.23 in the seed. P_e,des has the plant's B_e,
//! C_e; P_des uses the same rigid model as the plant in each context.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::lpv::modal::mode_to_modal;
use crate::lti::StateSpace;

/// Seed: desired natural frequency (Hz).
pub const DESIRED_FREQUENCY_HZ: f64 = 2.6;
/// Seed: desired damping ratio.
pub const DESIRED_DAMPING: f64 = 0.23;

/// The desired elastic mode (configurable; defaults: the seed's).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesiredMode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping: f64,
}

impl Default for DesiredMode {
    fn default() -> Self {
        DesiredMode {
            frequency_hz: DESIRED_FREQUENCY_HZ,
            damping: DESIRED_DAMPING,
        }
    }
}

impl DesiredMode {
    /// Refuse non-positive frequency or damping outside (0, 1).
    pub fn validate(&self) -> Result<()> {
        if !(self.frequency_hz.is_finite() && self.frequency_hz > 0.0) {
            return Err(Error::invalid(
                "desired frequency_hz",
                format!("must be > 0, got {}", self.frequency_hz),
            ));
        }
        if !(self.damping.is_finite() && self.damping > 0.0 && self.damping < 1.0) {
            return Err(Error::invalid(
                "desired damping",
                format!("must be in (0, 1), got {}", self.damping),
            ));
        }
        Ok(())
    }

    /// (r, i) of the desired poles.
    pub fn modal(&self) -> (f64, f64) {
        mode_to_modal(self.frequency_hz, self.damping)
    }

    /// P_e,des: [r -i; i r] with the plant's B_e, C_e.
    pub fn elastic(&self) -> Result<StateSpace> {
        self.validate()?;
        let (r, i) = self.modal();
        StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[r, -i, i, r]),
            super::elastic::b_e(),
            super::elastic::c_e(),
            DMatrix::zeros(1, 1),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn desired_poles_match_spec() {
        // docs/model.md §9: r = -3.75734, i = 15.89832
        let (r, i) = DesiredMode::default().modal();
        assert!(
            (r + 3.75734).abs() < 1e-5 && (i - 15.89832).abs() < 1e-5,
            "{r} {i}"
        );
        assert!(DesiredMode {
            damping: 1.2,
            ..Default::default()
        }
        .elastic()
        .is_err());
    }
}
