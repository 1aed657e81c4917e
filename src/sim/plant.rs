//! The plant data the closed loop of docs/simulation.md §2 needs, as plain matrices and coefficients.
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
    /// r0: real part of the elastic poles at T = 0 (rad/s).
    pub r0: f64,
    /// r_t: slope of the real part (rad/s per degF).
    pub r_t: f64,
    /// i0: imaginary part of the elastic poles at T = 0 (rad/s).
    pub i0: f64,
    /// i_t: slope of the imaginary part (rad/s per degF).
    pub i_t: f64,
}

/// Everything about the plant that the simulated closed loop uses.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalPlant {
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
    /// C_e (1x2), the elastic mode's contribution to alpha.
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
/// Index of the velocity V (ft/s).
pub const V: usize = 1;
/// Index of the angle of attack alpha (rad).
pub const ALPHA: usize = 2;
/// Index of the pitch angle theta (rad).
pub const THETA: usize = 3;
/// Index of the pitch rate q (rad/s).
pub const Q: usize = 4;

impl PhysicalPlant {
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

/// The plant of the FMU: the model's full augmented rigid body and elastic mode, with the
/// desired mode and uncertainty levels the controller was designed for (its `design`).
pub fn from_model_and_design(design: &crate::controller::Design) -> Result<PhysicalPlant> {
    use crate::model::{rigid, DesiredMode, HypersonicModel};
    let model = HypersonicModel::default();
    let r = rigid::augmented(rigid::RigidModel::Full)?;
    let e = model.elastic()?;
    // the one validation of the design block (the design TOML's rules)
    design.validate()?;
    let desired = DesiredMode {
        frequency_hz: design.desired_frequency_hz,
        damping: design.desired_damping,
    };
    let e0 = e.eval(&[0.0])?;
    let p = PhysicalPlant {
        a_r: r.a,
        b_r: r.b,
        c_r: r.c,
        mode: ModeCoefficients {
            r0: model.mode.r0,
            r_t: model.mode.r_t,
            i0: model.mode.i0,
            i_t: model.mode.i_t,
        },
        b_e: e0.b,
        c_e: e0.c,
        desired: desired.modal(),
        damping_level: design.damping_uncertainty,
        frequency_level: design.frequency_uncertainty,
        mode_shape_weight: design.w_c,
    };
    p.validate()?;
    Ok(p)
}
