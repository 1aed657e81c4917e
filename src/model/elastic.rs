//! Elastic mode P_e (docs/model.md §4, seed "Aerothermoelastic Effects").
//!
//! A_e(T) = [-0.4726 -17.6449; 17.6449 -0.4726] + T [4.25e-5 1.05e-3; -1.05e-3 4.25e-5],
//! T in [0, 5000] degF: the seed's equation for A_e(theta), in the modal (r, i) form.
//! B_e = [0; 1], C_e = [1 0], D_e = 0 are this project's representative choice (the seed does
//! not publish them): the elastic contribution to alpha per radian of elevon is
//! -omega_d / ((s - r)^2 + omega_d^2), a static share of about a third of the rigid response.

use nalgebra::DMatrix;

use crate::error::Result;
use crate::lpv::{AffineSs, ModalLpv, ParameterBox};

/// Name of the scheduling parameter.
pub const TEMPERATURE: &str = "temperature";
/// Lower end of the temperature range (degF), seed "Aerothermoelastic Effects".
pub const T_MIN_DEG_F: f64 = 0.0;
/// Upper end of the temperature range (degF), seed (X-30 and HyperX flight range).
pub const T_MAX_DEG_F: f64 = 5000.0;

/// The seed's A_e(T) coefficients (r0, r_T, i0, i_T).
pub const SEED_MODE: ModalLpv = ModalLpv {
    r0: -0.4726,
    r_t: 4.25e-5,
    i0: 17.6449,
    i_t: -1.05e-3,
};

/// The seed's Table 2 as printed (rounded): (T degF, omega Hz, zeta).
pub const SEED_TABLE_2: [(f64, f64, f64); 2] = [(0.0, 2.8, 0.026), (5000.0, 1.9, 0.021)];

/// B_e (this project's choice, docs/model.md §4).
pub fn b_e() -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 1, &[0.0, 1.0])
}

/// C_e (this project's choice, docs/model.md §4).
pub fn c_e() -> DMatrix<f64> {
    DMatrix::from_row_slice(1, 2, &[1.0, 0.0])
}

/// The temperature box [0, 5000] degF.
pub fn temperature_box() -> ParameterBox {
    ParameterBox::single(TEMPERATURE, T_MIN_DEG_F, T_MAX_DEG_F).expect("constant box is valid")
}

/// The elastic mode as an affine LPV system in temperature (input elevon v, output alpha_e).
pub fn elastic_lpv(mode: &ModalLpv) -> Result<AffineSs> {
    mode.to_affine(b_e(), c_e(), DMatrix::zeros(1, 1), temperature_box())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_2_check_values() {
        // docs/model.md §5: 2.8093 Hz, 0.02677 at 0 degF; 1.9731 Hz, 0.02098 at 5000
        let (f0, z0) = SEED_MODE.mode(0.0);
        let (f1, z1) = SEED_MODE.mode(5000.0);
        assert!(
            (f0 - 2.8093).abs() < 1e-4 && (z0 - 0.02677).abs() < 1e-4,
            "{f0} {z0}"
        );
        assert!(
            (f1 - 1.9731).abs() < 1e-4 && (z1 - 0.02098).abs() < 1e-4,
            "{f1} {z1}"
        );
        // and they round to the seed's printed Table 2
        assert_eq!((f0 * 10.0).round() / 10.0, SEED_TABLE_2[0].1);
        assert!((z1 - SEED_TABLE_2[1].2).abs() < 5e-4);
    }

    #[test]
    fn elastic_static_share_is_about_a_third_of_the_rigid_response() {
        let e = elastic_lpv(&SEED_MODE).unwrap().eval(&[0.0]).unwrap();
        let rigid = super::super::rigid::augmented(super::super::rigid::RigidModel::Full).unwrap();
        let ge = e.eval(nalgebra::Complex::new(0.0, 0.0)).unwrap()[(0, 0)].re;
        // rigid static alpha gain from v (5-state has an integrator in h, but alpha has a
        // finite DC gain): evaluate at a tiny frequency
        let gr = rigid.freq_response(1e-6).unwrap()[(0, 0)].re;
        let share = ge / gr;
        assert!(
            share > 0.2 && share < 0.5,
            "elastic/rigid static share {share}"
        );
    }
}
