//! Rigid-body model P_r (docs/model.md §2).
//!
//! The seed does not publish its rigid-body matrices. This is the public Mach 8 linearization
//! of the generic airbreathing hypersonic vehicle: Parker, Serrani, Yurkovich, Bolender and
//! Doman, "Control-Oriented Modeling of an Air-Breathing Hypersonic Vehicle", JGCD 30(3), 2007
//! (the Bolender-Doman vehicle), trimmed at V = 7702.0808 ft/s, alpha = theta = 1.5153 deg.
//! States x_r = [h (ft), V (ft/s), alpha (rad), theta (rad), q (rad/s)], input elevon (rad).
//!
//! Its short period is unstable (+1.68, -1.75); the seed's inner loop sees a rigid body
//! already stabilized by the outer loop, modelled here as a fixed stability augmentation on
//! the RIGID states only: delta_e,rigid = v + k_alpha alpha + k_q q, v the inner-loop command.

use nalgebra::DMatrix;

use crate::error::Result;
use crate::lti::StateSpace;

/// Trim airspeed of the linearization (ft/s), Parker et al. 2007.
pub const TRIM_VELOCITY_FT_S: f64 = 7702.0808;
/// Trim angle of attack = pitch angle (deg), Parker et al. 2007.
pub const TRIM_ALPHA_DEG: f64 = 1.5153;
/// Trim Mach number (seed Table 1 and Parker et al. 2007).
pub const TRIM_MACH: f64 = 8.0;

/// Stability-augmentation gain on alpha (rad/rad), placing the short-period approximation
/// (alpha, q rows) at omega = 3 rad/s, zeta = 0.7 (docs/model.md §2).
pub const K_ALPHA: f64 = 7.767784;
/// Stability-augmentation gain on q (rad per rad/s), same design.
pub const K_Q: f64 = 2.713640;

/// Rigid-body state names, in state order, with units.
pub const STATE_NAMES: [&str; 5] = ["h_ft", "V_ft_s", "alpha_rad", "theta_rad", "q_rad_s"];

/// Index of alpha in the 5-state vector.
pub const ALPHA: usize = 2;
/// Index of q in the 5-state vector.
pub const Q: usize = 4;

/// A_rigid of Parker et al. 2007 at the trim point above (row-major).
#[rustfmt::skip]
const A_RIGID: [f64; 25] = [
    0.0,  0.0,        -7702.0808, 7702.0808, 0.0,
    0.0, -0.001346,      21.284,    -32.2,     0.0,
    0.0, -9.919e-7,      -0.0696,     0.0,     1.0,
    0.0,  0.0,            0.0,        0.0,     1.0,
    0.0, -2.08e-6,        2.945,      0.0,     0.0,
];
/// Elevon column of B_rigid, Parker et al. 2007.
const B_RIGID: [f64; 5] = [0.0, -37.19, -0.01121, 0.0, -1.49];

/// Which rigid-body model: the full 5-state body (simulation, FMU), the 4-state body without
/// altitude (stability checks; a harder synthesis model), or the short-period pair (alpha, q),
/// the default synthesis model (the phugoid is three decades below the structural mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigidModel {
    /// All five states (h, V, alpha, theta, q).
    Full,
    /// (V, alpha, theta, q): altitude removed.
    FourState,
    /// The short-period pair (alpha, q).
    ShortPeriod,
}

impl RigidModel {
    /// Indices of the retained states in the 5-state vector.
    pub fn states(self) -> &'static [usize] {
        match self {
            RigidModel::Full => &[0, 1, 2, 3, 4],
            RigidModel::FourState => &[1, 2, 3, 4],
            RigidModel::ShortPeriod => &[ALPHA, Q],
        }
    }

    /// Name as used in config files.
    pub fn name(self) -> &'static str {
        match self {
            RigidModel::Full => "full",
            RigidModel::FourState => "four_state",
            RigidModel::ShortPeriod => "short_period",
        }
    }
}

/// The open-loop (unaugmented) rigid body: input elevon (rad), output alpha (rad).
pub fn open_loop() -> StateSpace {
    let a = DMatrix::from_row_slice(5, 5, &A_RIGID);
    let b = DMatrix::from_column_slice(5, 1, &B_RIGID);
    let mut c = DMatrix::zeros(1, 5);
    c[(0, ALPHA)] = 1.0;
    StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).expect("constant model is valid")
}

/// The augmented rigid body P_r restricted to `which` states: input v (the inner-loop elevon
/// command, rad), output alpha (rad). A = A_rigid + B_rigid [0 0 k_alpha 0 k_q], then the
/// retained rows/columns (a truncation: h does not feed back; the phugoid coupling into
/// (alpha, q) is dropped for `ShortPeriod`).
pub fn augmented(which: RigidModel) -> Result<StateSpace> {
    let ol = open_loop();
    let mut k = DMatrix::zeros(1, 5);
    k[(0, ALPHA)] = K_ALPHA;
    k[(0, Q)] = K_Q;
    let a_full = &ol.a + &ol.b * k;
    let idx = which.states();
    let n = idx.len();
    let a = DMatrix::from_fn(n, n, |i, j| a_full[(idx[i], idx[j])]);
    let b = DMatrix::from_fn(n, 1, |i, _| ol.b[(idx[i], 0)]);
    let c = DMatrix::from_fn(1, n, |_, j| ol.c[(0, idx[j])]);
    StateSpace::new(a, b, c, DMatrix::zeros(1, 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut p: Vec<nalgebra::Complex<f64>>) -> Vec<nalgebra::Complex<f64>> {
        p.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        p
    }

    #[test]
    fn open_loop_short_period_is_unstable() {
        let p = sorted(open_loop().poles());
        let re: Vec<f64> = p.iter().map(|z| z.re).collect();
        assert!(re.iter().any(|&r| (r - 1.68).abs() < 0.01), "{p:?}");
        assert!(re.iter().any(|&r| (r + 1.75).abs() < 0.01), "{p:?}");
    }

    #[test]
    fn augmented_eigenvalues_match_spec() {
        // docs/model.md §2 check values: 0, -2.10005 +/- 2.14236j, -6.1896e-4 +/- 5.3920e-3j
        let p = sorted(augmented(RigidModel::Full).unwrap().poles());
        let expect = sorted(vec![
            nalgebra::Complex::new(0.0, 0.0),
            nalgebra::Complex::new(-2.10005, 2.14236),
            nalgebra::Complex::new(-2.10005, -2.14236),
            nalgebra::Complex::new(-6.1896e-4, 5.3920e-3),
            nalgebra::Complex::new(-6.1896e-4, -5.3920e-3),
        ]);
        for (a, e) in p.iter().zip(&expect) {
            assert!((a - e).norm() < 1e-5, "{a} vs {e}");
        }
    }

    #[test]
    fn short_period_approximation_is_at_3_rad_s_zeta_0_7() {
        let sp = augmented(RigidModel::ShortPeriod).unwrap();
        // characteristic polynomial s^2 + 2 zeta w s + w^2 with w = 3, zeta = 0.7
        let tr = sp.a.trace();
        let det = sp.a.determinant();
        assert!((tr + 2.0 * 0.7 * 3.0).abs() < 1e-5, "{tr}");
        assert!((det - 9.0).abs() < 1e-5, "{det}");
        let four = augmented(RigidModel::FourState).unwrap();
        assert_eq!(four.nx(), 4);
        assert!(four.is_stable(1e-6));
    }
}
