//! Modal data (natural frequency, damping ratio) from the eigenvalues of A, as engineers
//! read structural modes: for a pole `p`, `omega = |p|`, `zeta = -Re(p) / |p|`,
//! `f = omega / (2 pi)`.

use nalgebra::{Complex, DMatrix};

use super::ss::StateSpace;
use crate::error::{Error, Result};

/// One mode: a real pole, or one entry per complex-conjugate pair (the `Im > 0` member).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The pole (for a pair, the member with positive imaginary part).
    pub pole: Complex<f64>,
    /// Natural frequency `|pole|` in rad/s.
    pub omega_rad_s: f64,
    /// Natural frequency in Hz.
    pub freq_hz: f64,
    /// Damping ratio `-Re(pole)/|pole|` (negative for an unstable mode; 0 for a pole at 0).
    pub zeta: f64,
}

impl Mode {
    /// Mode of one pole.
    pub fn from_pole(pole: Complex<f64>) -> Self {
        let omega = pole.norm();
        let zeta = if omega > 0.0 { -pole.re / omega } else { 0.0 };
        Mode {
            pole,
            omega_rad_s: omega,
            freq_hz: omega / (2.0 * std::f64::consts::PI),
            zeta,
        }
    }
}

/// Modes of a square matrix, sorted by `omega`. Eigenvalues with `|Im| <= 1e-12 |p|` count
/// as real (each listed); of a complex pair only the `Im > 0` member is kept.
pub fn modes_of(a: &DMatrix<f64>) -> Result<Vec<Mode>> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(Error::dimension(
            "A",
            format!("{n}x{n}"),
            super::ss::shape(a),
        ));
    }
    crate::error::check_finite("A", a)?;
    if n == 0 {
        return Ok(Vec::new());
    }
    let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 1000 * (n + 10))
        .ok_or_else(|| Error::numerical("modes", "Schur decomposition did not converge"))?;
    let mut out: Vec<Mode> = schur
        .complex_eigenvalues()
        .iter()
        .filter_map(|&p| {
            if p.im.abs() <= 1e-12 * p.norm() {
                Some(Mode::from_pole(Complex::new(p.re, 0.0)))
            } else if p.im > 0.0 {
                Some(Mode::from_pole(p))
            } else {
                None
            }
        })
        .collect();
    out.sort_by(|x, y| x.omega_rad_s.total_cmp(&y.omega_rad_s));
    Ok(out)
}

/// Modes of a system's A matrix (see [`modes_of`]).
pub fn modes(sys: &StateSpace) -> Result<Vec<Mode>> {
    sys.validate()?;
    modes_of(&sys.a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modal_block_analytic() {
        // [r -i; i r] has poles r +/- j i: omega = sqrt(r^2 + i^2), zeta = -r / omega.
        // Seed Table 2 at T = 0 (r = -0.4726, i = 17.6449): 2.809 Hz, zeta 0.0268.
        let (r, i) = (-0.4726, 17.6449);
        let a = DMatrix::from_row_slice(2, 2, &[r, -i, i, r]);
        let m = modes_of(&a).unwrap();
        assert_eq!(m.len(), 1);
        let w = f64::hypot(r, i);
        assert!((m[0].pole - Complex::new(r, i)).norm() < 1e-13 * w);
        assert!((m[0].omega_rad_s - w).abs() < 1e-13 * w);
        assert!((m[0].zeta + r / w).abs() < 1e-13);
        assert!((m[0].freq_hz - w / (2.0 * std::f64::consts::PI)).abs() < 1e-13);
        assert!((m[0].freq_hz - 2.809).abs() < 5e-4 && (m[0].zeta - 0.0268).abs() < 5e-5);
    }

    #[test]
    fn sorted_pairs_and_reals() {
        // Blocks: real -5, pair at 1 rad/s, real 0, pair at 30 rad/s (unstable).
        let mut a = DMatrix::zeros(6, 6);
        a[(0, 0)] = -5.0;
        a.view_mut((1, 1), (2, 2))
            .copy_from(&DMatrix::from_row_slice(2, 2, &[-0.6, -0.8, 0.8, -0.6]));
        a.view_mut((4, 4), (2, 2))
            .copy_from(&DMatrix::from_row_slice(
                2,
                2,
                &[3.0, -29.8496, 29.8496, 3.0],
            ));
        let m = modes_of(&a).unwrap();
        let w: Vec<f64> = m.iter().map(|x| x.omega_rad_s).collect();
        assert_eq!(m.len(), 4);
        assert!(w.windows(2).all(|p| p[0] <= p[1]));
        assert_eq!(m[0].zeta, 0.0);
        assert!((m[1].omega_rad_s - 1.0).abs() < 1e-13 && (m[1].zeta - 0.6).abs() < 1e-13);
        assert!((m[2].zeta - 1.0).abs() < 1e-15);
        assert!(m[3].zeta < 0.0);
        assert!(modes_of(&DMatrix::zeros(2, 3)).is_err());
    }
}
