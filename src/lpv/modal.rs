//! The modal (r, i) route of the seed ("LPV Modeling", eq. for A(theta) = [r -i; i r]):
//! a structural mode with poles r +/- j i, where r = r_0 + T r_T and i = i_0 + T i_T are affine in
//! temperature. Unlike (omega, zeta), which enter A nonlinearly, r and i give an affine LPV
//! model directly. Natural frequency omega_n = sqrt(r^2 + i^2), damping zeta = -r / omega_n.

use std::f64::consts::PI;

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::lpv::{AffineSs, ParameterBox};
use crate::lti::StateSpace;

/// One row of a modal table such as the seed's Table 2: temperature (degF), natural
/// frequency (Hz), damping ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalRow {
    /// Temperature T (degF).
    pub temperature_deg_f: f64,
    /// Natural frequency (Hz).
    pub omega_hz: f64,
    /// Damping ratio zeta (dimensionless).
    pub zeta: f64,
}

/// r(T) = r0 + T r_t, i(T) = i0 + T i_t (rad/s and rad/s per degF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalLpv {
    /// r0: real part of the poles at T = 0 (rad/s).
    pub r0: f64,
    /// r_T: slope of the real part in temperature (rad/s per degF).
    pub r_t: f64,
    /// i0: imaginary part of the poles at T = 0 (rad/s).
    pub i0: f64,
    /// i_T: slope of the imaginary part in temperature (rad/s per degF).
    pub i_t: f64,
}

/// The 2x2 skew generator J = [0 -1; 1 0] that carries the imaginary part i.
pub fn skew_j() -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0])
}

impl ModalLpv {
    /// Read (r0, r_T, i0, i_T) off A_0 = [r0 -i0; i0 r0] and A_T = [r_T -i_T; i_T r_T]
    /// (refusing matrices not of that form, beyond `tol`).
    pub fn from_matrices(a0: &DMatrix<f64>, a_t: &DMatrix<f64>, tol: f64) -> Result<Self> {
        let read = |name: &str, m: &DMatrix<f64>| -> Result<(f64, f64)> {
            if m.shape() != (2, 2) {
                return Err(Error::dimension(
                    name,
                    "2x2",
                    format!("{}x{}", m.nrows(), m.ncols()),
                ));
            }
            if (m[(0, 0)] - m[(1, 1)]).abs() > tol || (m[(0, 1)] + m[(1, 0)]).abs() > tol {
                return Err(Error::invalid(name, "not of the modal form [r -i; i r]"));
            }
            Ok((m[(0, 0)], m[(1, 0)]))
        };
        let (r0, i0) = read("A_0", a0)?;
        let (r_t, i_t) = read("A_T", a_t)?;
        Ok(ModalLpv { r0, r_t, i0, i_t })
    }

    /// r(T).
    pub fn r(&self, t: f64) -> f64 {
        self.r0 + t * self.r_t
    }
    /// i(T).
    pub fn i(&self, t: f64) -> f64 {
        self.i0 + t * self.i_t
    }

    /// A(T) = [r -i; i r].
    pub fn a(&self, t: f64) -> DMatrix<f64> {
        let (r, i) = (self.r(t), self.i(t));
        DMatrix::from_row_slice(2, 2, &[r, -i, i, r])
    }

    /// A_0 and A_T.
    pub fn coefficients(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let a0 = DMatrix::from_row_slice(2, 2, &[self.r0, -self.i0, self.i0, self.r0]);
        let at = DMatrix::from_row_slice(2, 2, &[self.r_t, -self.i_t, self.i_t, self.r_t]);
        (a0, at)
    }

    /// (natural frequency in Hz, damping ratio) at T.
    pub fn mode(&self, t: f64) -> (f64, f64) {
        modal_to_mode(self.r(t), self.i(t))
    }

    /// Fit r0, r_T, i0, i_T to a table: each row gives r = -zeta omega_n, i = omega_n sqrt(1 -
    /// zeta^2) (omega_n = 2 pi f); r and i are then fitted as lines in T, exactly through two
    /// rows, by least squares through more. Refuses fewer than two rows, non-finite entries,
    /// non-positive frequencies, zeta outside [0, 1), and a table whose temperatures coincide.
    pub fn fit(rows: &[ModalRow]) -> Result<Self> {
        if rows.len() < 2 {
            return Err(Error::invalid(
                "modal table",
                format!(
                    "needs at least two (T, omega, zeta) rows, got {}",
                    rows.len()
                ),
            ));
        }
        let mut ts = Vec::with_capacity(rows.len());
        let mut rs = Vec::with_capacity(rows.len());
        let mut is = Vec::with_capacity(rows.len());
        for (k, row) in rows.iter().enumerate() {
            let field = |f: &str| format!("modal table row {k} {f}");
            for (f, v) in [
                ("temperature_deg_f", row.temperature_deg_f),
                ("omega_hz", row.omega_hz),
                ("zeta", row.zeta),
            ] {
                if !v.is_finite() {
                    return Err(Error::NonFinite {
                        field: field(f),
                        detail: v.to_string(),
                    });
                }
            }
            if row.omega_hz <= 0.0 {
                return Err(Error::invalid(
                    field("omega_hz"),
                    format!("must be > 0, got {}", row.omega_hz),
                ));
            }
            if !(0.0..1.0).contains(&row.zeta) {
                return Err(Error::invalid(
                    field("zeta"),
                    format!("must be in [0, 1), got {}", row.zeta),
                ));
            }
            let wn = 2.0 * PI * row.omega_hz;
            ts.push(row.temperature_deg_f);
            rs.push(-row.zeta * wn);
            is.push(wn * (1.0 - row.zeta * row.zeta).sqrt());
        }
        let (r0, r_t) = fit_line(&ts, &rs)?;
        let (i0, i_t) = fit_line(&ts, &is)?;
        Ok(ModalLpv { r0, r_t, i0, i_t })
    }

    /// The mode as an affine LPV system x' = A(T) x + B u, y = C x + D u over [t_lo, t_hi].
    pub fn to_affine(
        &self,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        parameter: ParameterBox,
    ) -> Result<AffineSs> {
        let (a0, at) = self.coefficients();
        let zb = DMatrix::zeros(b.nrows(), b.ncols());
        let zc = DMatrix::zeros(c.nrows(), c.ncols());
        let zd = DMatrix::zeros(d.nrows(), d.ncols());
        let nominal = StateSpace::new(a0, b, c, d)?;
        let term = StateSpace::new(at, zb, zc, zd)?;
        AffineSs::new(nominal, vec![term], parameter)
    }
}

/// (Hz, zeta) of the pole pair r +/- j i.
pub fn modal_to_mode(r: f64, i: f64) -> (f64, f64) {
    let wn = r.hypot(i);
    (wn / (2.0 * PI), -r / wn)
}

/// (r, i) of the pole pair of natural frequency `omega_hz` and damping `zeta`.
pub fn mode_to_modal(omega_hz: f64, zeta: f64) -> (f64, f64) {
    let wn = 2.0 * PI * omega_hz;
    (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
}

/// Least-squares line y = c0 + c1 t (exact through two points).
fn fit_line(t: &[f64], y: &[f64]) -> Result<(f64, f64)> {
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let ym = y.iter().sum::<f64>() / n;
    let stt: f64 = t.iter().map(|v| (v - tm) * (v - tm)).sum();
    if stt <= 0.0 {
        return Err(Error::invalid(
            "modal table temperatures",
            "all rows have the same temperature",
        ));
    }
    let sty: f64 = t.iter().zip(y).map(|(a, b)| (a - tm) * (b - ym)).sum();
    let c1 = sty / stt;
    Ok((ym - c1 * tm, c1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seed's A_e(T) coefficients, as printed (seed eq. for A_e(theta)).
    fn seed() -> ModalLpv {
        ModalLpv {
            r0: -0.4726,
            r_t: 4.25e-5,
            i0: 17.6449,
            i_t: -1.05e-3,
        }
    }

    #[test]
    fn exact_rows_give_back_the_seed_matrices() {
        let s = seed();
        let rows: Vec<ModalRow> = [0.0, 5000.0]
            .iter()
            .map(|&t| {
                let (f, z) = s.mode(t);
                ModalRow {
                    temperature_deg_f: t,
                    omega_hz: f,
                    zeta: z,
                }
            })
            .collect();
        let fit = ModalLpv::fit(&rows).unwrap();
        let (a0, at) = fit.coefficients();
        let (s0, st) = s.coefficients();
        assert!((a0 - s0).amax() < 1e-9, "{fit:?}");
        assert!((at - st).amax() < 1e-9, "{fit:?}");
    }

    #[test]
    fn rounded_table_two_gives_documented_fit() {
        // The seed's Table 2 is rounded (2.8 Hz/0.026, 1.9 Hz/0.021) while its A_e gives
        // 2.8093 Hz/0.02677 and 1.9731 Hz/0.02098. Fitting the rounded rows gives
        // r0 = -0.457416, r_T = 4.13434e-5, i0 = 17.586971, i_T = -1.130310e-3: |r0| 3.2 % and
        // i0 0.33 % below the printed A_0, and i_T 7.6 % steeper than the printed A_T
        // (the 1.9 Hz hot value is rounded down from 1.973 Hz).
        let rows = [
            ModalRow {
                temperature_deg_f: 0.0,
                omega_hz: 2.8,
                zeta: 0.026,
            },
            ModalRow {
                temperature_deg_f: 5000.0,
                omega_hz: 1.9,
                zeta: 0.021,
            },
        ];
        let fit = ModalLpv::fit(&rows).unwrap();
        // independent route: the two-point interpolation of the exact conversions
        let (rc, ic) = mode_to_modal(2.8, 0.026);
        let (rh, ih) = mode_to_modal(1.9, 0.021);
        assert!((fit.r0 - rc).abs() < 1e-12 && (fit.i0 - ic).abs() < 1e-12);
        assert!((fit.r_t - (rh - rc) / 5000.0).abs() < 1e-15);
        assert!((fit.i_t - (ih - ic) / 5000.0).abs() < 1e-15);
        assert!((fit.r0 - -0.457416).abs() < 1e-6, "{fit:?}");
        assert!((fit.r_t - 4.13434e-5).abs() < 1e-9, "{fit:?}");
        assert!((fit.i0 - 17.586971).abs() < 1e-6, "{fit:?}");
        assert!((fit.i_t - -1.130310e-3).abs() < 1e-9, "{fit:?}");
        // and it reproduces the rounded table exactly
        let (f, z) = fit.mode(5000.0);
        assert!((f - 1.9).abs() < 1e-12 && (z - 0.021).abs() < 1e-12);
    }

    #[test]
    fn least_squares_through_more_rows() {
        let s = seed();
        // rows exactly on the lines are recovered
        let rows: Vec<ModalRow> = [0.0, 1000.0, 2500.0, 5000.0]
            .iter()
            .map(|&t| {
                let (f, z) = s.mode(t);
                ModalRow {
                    temperature_deg_f: t,
                    omega_hz: f,
                    zeta: z,
                }
            })
            .collect();
        let fit = ModalLpv::fit(&rows).unwrap();
        assert!((fit.r0 - s.r0).abs() < 1e-9 && (fit.i_t - s.i_t).abs() < 1e-12);
        // a perturbed middle row: the fit matches the normal equations solved by nalgebra
        let mut rows2 = rows.clone();
        rows2[1].omega_hz *= 1.01;
        let fit = ModalLpv::fit(&rows2).unwrap();
        let a = DMatrix::from_fn(4, 2, |k, j| {
            if j == 0 {
                1.0
            } else {
                rows2[k].temperature_deg_f
            }
        });
        let y =
            nalgebra::DVector::from_fn(4, |k, _| mode_to_modal(rows2[k].omega_hz, rows2[k].zeta).1);
        let coef = (a.transpose() * &a)
            .lu()
            .solve(&(a.transpose() * y))
            .unwrap();
        assert!((fit.i0 - coef[0]).abs() < 1e-9 && (fit.i_t - coef[1]).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_tables_naming_the_field() {
        let one = [ModalRow {
            temperature_deg_f: 0.0,
            omega_hz: 2.8,
            zeta: 0.026,
        }];
        assert!(ModalLpv::fit(&one)
            .unwrap_err()
            .to_string()
            .contains("at least two"));
        let mut rows = [
            one[0],
            ModalRow {
                temperature_deg_f: 5000.0,
                omega_hz: f64::NAN,
                zeta: 0.02,
            },
        ];
        let e = ModalLpv::fit(&rows).unwrap_err().to_string();
        assert!(e.contains("row 1") && e.contains("omega_hz"), "{e}");
        rows[1].omega_hz = 1.9;
        rows[1].zeta = 1.5;
        assert!(ModalLpv::fit(&rows)
            .unwrap_err()
            .to_string()
            .contains("zeta"));
        rows[1].zeta = 0.02;
        rows[1].temperature_deg_f = 0.0;
        assert!(ModalLpv::fit(&rows)
            .unwrap_err()
            .to_string()
            .contains("same temperature"));
    }

    #[test]
    fn modal_form_poles_are_r_plus_minus_j_i() {
        let s = seed();
        let sys = s
            .to_affine(
                DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
                DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
                DMatrix::zeros(1, 1),
                ParameterBox::single("T", 0.0, 5000.0).unwrap(),
            )
            .unwrap();
        let p = sys.eval(&[2000.0]).unwrap().poles();
        let (r, i) = (s.r(2000.0), s.i(2000.0));
        let mut ims: Vec<f64> = p.iter().map(|z| z.im).collect();
        ims.sort_by(f64::total_cmp);
        assert!((p[0].re - r).abs() < 1e-12 && (ims[1] - i).abs() < 1e-12);
        assert!(
            ModalLpv::from_matrices(&s.coefficients().0, &s.coefficients().1, 1e-15).unwrap() == s
        );
        assert!(
            ModalLpv::from_matrices(&DMatrix::identity(2, 2), &skew_j().transpose(), 0.0).is_ok()
        );
        assert!(ModalLpv::from_matrices(
            &DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]),
            &skew_j(),
            1e-9
        )
        .is_err());
    }
}
