//! The plant data the closed loop of SPEC 5 needs, as plain matrices and coefficients.
//!
//! Filled from [`crate::model`] (every number lives there once, with its provenance) and from
//! the controller file's `design` section (uncertainty levels, W_c, desired mode), so that the
//! FMU scales its uncertainty parameters by the levels the controller was designed for.

use nalgebra::DMatrix;

use crate::error::{check_finite, Error, Result};

/// Coefficients of the elastic pole pair r(T) = r0 + T r_t, i(T) = i0 + T i_t, with
/// A_e(T) = [r -i; i r].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeCoefficients {
    pub r0: f64,
    pub r_t: f64,
    pub i0: f64,
    pub i_t: f64,
}

/// Everything about the plant that the simulated closed loop uses.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantData {
    /// Augmented 5-state rigid body A (states [h, V, alpha, theta, q], augmentation included).
    pub a_r: DMatrix<f64>,
    /// Its input column (input v, the inner-loop elevon command).
    pub b_r: DMatrix<f64>,
    /// Its alpha row.
    pub c_r: DMatrix<f64>,
    /// Elastic mode in temperature.
    pub mode: ModeCoefficients,
    /// B_e (2x1) and C_e (1x2).
    pub b_e: DMatrix<f64>,
    pub c_e: DMatrix<f64>,
    /// Desired elastic mode (r, i) (constant in T).
    pub desired: (f64, f64),
    /// Relative uncertainty level on r (delta_damping is scaled by it).
    pub damping_level: f64,
    /// Relative uncertainty level on i (delta_frequency is scaled by it).
    pub frequency_level: f64,
    /// W_c: alpha_meas = (1 + W_c delta_mode_shape) alpha.
    pub mode_shape_weight: f64,
}

/// Indices of the rigid states in the 5-state vector.
pub const H: usize = 0;
pub const V: usize = 1;
pub const ALPHA: usize = 2;
pub const THETA: usize = 3;
pub const Q: usize = 4;

impl PlantData {
    /// Check shapes and finiteness.
    pub fn validate(&self) -> Result<()> {
        let shapes = [
            ("a_r", &self.a_r, 5, 5),
            ("b_r", &self.b_r, 5, 1),
            ("c_r", &self.c_r, 1, 5),
            ("b_e", &self.b_e, 2, 1),
            ("c_e", &self.c_e, 1, 2),
        ];
        for (name, m, r, c) in shapes {
            if m.shape() != (r, c) {
                return Err(Error::dimension(
                    name,
                    format!("{r}x{c}"),
                    format!("{:?}", m.shape()),
                ));
            }
            check_finite(name, m)?;
        }
        let scalars = [
            self.mode.r0,
            self.mode.r_t,
            self.mode.i0,
            self.mode.i_t,
            self.desired.0,
            self.desired.1,
            self.damping_level,
            self.frequency_level,
            self.mode_shape_weight,
        ];
        if scalars.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid("plant data", "non-finite coefficient"));
        }
        Ok(())
    }

    /// The perturbed pole pair (r, i) at T: r (1 + l_r delta1), i (1 + l_i delta2).
    pub fn perturbed_modal(&self, t: f64, delta1: f64, delta2: f64) -> (f64, f64) {
        let r = self.mode.r0 + t * self.mode.r_t;
        let i = self.mode.i0 + t * self.mode.i_t;
        (
            r * (1.0 + delta1 * self.damping_level),
            i * (1.0 + delta2 * self.frequency_level),
        )
    }

    /// Natural frequency (Hz) and damping ratio of the perturbed elastic mode at T.
    pub fn mode_frequency_damping(&self, t: f64, delta1: f64, delta2: f64) -> (f64, f64) {
        let (r, i) = self.perturbed_modal(t, delta1, delta2);
        let w = r.hypot(i);
        (w / (2.0 * std::f64::consts::PI), -r / w)
    }
}

/// The SPEC 2 numbers for unit tests of the core only, until the model binding is used.
/// TEMPORARY: replaced by `from_model_and_design` when `crate::model` lands.
#[cfg(test)]
pub(crate) fn spec_plant_for_tests() -> PlantData {
    #[rustfmt::skip]
    let a_rigid = DMatrix::from_row_slice(5, 5, &[
        0.0, 0.0, -7702.0808, 7702.0808, 0.0,
        0.0, -0.001346, 21.284, -32.2, 0.0,
        0.0, -9.919e-7, -0.0696, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, -2.08e-6, 2.945, 0.0, 0.0,
    ]);
    let b_r = DMatrix::from_row_slice(5, 1, &[0.0, -37.19, -0.01121, 0.0, -1.49]);
    let mut k = DMatrix::zeros(1, 5);
    k[(0, ALPHA)] = 7.767784;
    k[(0, Q)] = 2.713640;
    let a_r = &a_rigid + &b_r * k;
    let mut c_r = DMatrix::zeros(1, 5);
    c_r[(0, ALPHA)] = 1.0;
    let wn = 2.0 * std::f64::consts::PI * 2.6;
    let z: f64 = 0.23;
    PlantData {
        a_r,
        b_r,
        c_r,
        mode: ModeCoefficients {
            r0: -0.4726,
            r_t: 4.25e-5,
            i0: 17.6449,
            i_t: -1.05e-3,
        },
        b_e: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        c_e: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        desired: (-z * wn, wn * (1.0 - z * z).sqrt()),
        damping_level: 0.2,
        frequency_level: 0.05,
        mode_shape_weight: 0.05,
    }
}
