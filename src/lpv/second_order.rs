//! The second-order route of the seed ("LPV Modeling"): structural dynamics
//! `M q'' + C q' + K(theta) q + qbar (C_Q x_a + D_Q q) = F u` with stiffness
//! `K(theta) = K_0 + theta K_theta` and unsteady aerodynamics `x_a' = A_Q x_a + B_Q q` scaled by
//! the dynamic pressure qbar. With the state [q; q'; x_a]:
//!
//! ```text
//! A(theta) = [ 0                          I          0
//!              -M^-1 (K(theta) + qbar D_Q)  -M^-1 C   -qbar M^-1 C_Q
//!              B_Q                        0          A_Q ]
//!          = A_o + theta A_theta,  A_theta = [0 0 0; -M^-1 K_theta 0 0; 0 0 0].
//! ```
//!
//! The seed's printed A_o drops the `qbar D_Q` and `-qbar M^-1 C_Q` terms of its own general
//! form; they are kept here (they vanish only without unsteady aerodynamics).

use nalgebra::DMatrix;

use crate::error::{check_finite, Error, Result};
use crate::lpv::{AffineSs, ParameterBox};
use crate::lti::StateSpace;

/// The unsteady-aerodynamics quadruple {A_Q, B_Q, C_Q, D_Q}: x_a' = A_Q x_a + B_Q q, aero
/// force per unit dynamic pressure = C_Q x_a + D_Q q.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct UnsteadyAero {
    /// A_Q: aerodynamic state matrix (n_a x n_a).
    pub A_Q: DMatrix<f64>,
    /// B_Q: aerodynamic states driven by the modal displacements q (n_a x n_q).
    pub B_Q: DMatrix<f64>,
    /// C_Q: aero force per unit dynamic pressure from the aerodynamic states (n_q x n_a).
    pub C_Q: DMatrix<f64>,
    /// D_Q: aero force per unit dynamic pressure from q directly (n_q x n_q).
    pub D_Q: DMatrix<f64>,
}

/// M, C, K(theta) = K_0 + theta K_theta with optional unsteady aerodynamics at dynamic
/// pressure qbar (psf).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderLpv {
    /// Mass matrix M (n_q x n_q, invertible).
    pub mass: DMatrix<f64>,
    /// Damping matrix C (n_q x n_q).
    pub damping: DMatrix<f64>,
    /// Stiffness K_0 at theta = 0 (n_q x n_q).
    pub stiffness_0: DMatrix<f64>,
    /// Stiffness slope K_theta: K(theta) = K_0 + theta K_theta (n_q x n_q).
    pub stiffness_theta: DMatrix<f64>,
    /// Unsteady aerodynamics, or `None` for none.
    pub aero: Option<UnsteadyAero>,
    /// Dynamic pressure qbar (psf) scaling the unsteady aerodynamics.
    pub qbar: f64,
}

impl SecondOrderLpv {
    /// Validate dimensions (n_q x n_q for M, C, K; A_Q n_a x n_a, B_Q n_a x n_q, C_Q n_q x n_a,
    /// D_Q n_q x n_q), finiteness, and an invertible M.
    pub fn validate(&self) -> Result<()> {
        let nq = self.mass.nrows();
        let sq = format!("{nq}x{nq}");
        for (name, m) in [
            ("M", &self.mass),
            ("C", &self.damping),
            ("K_0", &self.stiffness_0),
            ("K_theta", &self.stiffness_theta),
        ] {
            if m.shape() != (nq, nq) {
                return Err(Error::dimension(
                    name,
                    &sq,
                    format!("{}x{}", m.nrows(), m.ncols()),
                ));
            }
            check_finite(name, m)?;
        }
        if !self.qbar.is_finite() {
            return Err(Error::NonFinite {
                field: "qbar".into(),
                detail: self.qbar.to_string(),
            });
        }
        if let Some(q) = &self.aero {
            let na = q.A_Q.nrows();
            for (name, m, shape) in [
                ("A_Q", &q.A_Q, (na, na)),
                ("B_Q", &q.B_Q, (na, nq)),
                ("C_Q", &q.C_Q, (nq, na)),
                ("D_Q", &q.D_Q, (nq, nq)),
            ] {
                if m.shape() != shape {
                    return Err(Error::dimension(
                        name,
                        format!("{}x{}", shape.0, shape.1),
                        format!("{}x{}", m.nrows(), m.ncols()),
                    ));
                }
                check_finite(name, m)?;
            }
        }
        if self.mass.clone().lu().try_inverse().is_none() {
            return Err(Error::invalid("M", "mass matrix is singular"));
        }
        Ok(())
    }

    /// (A_o, A_theta) of the module doc.
    pub fn state_matrices(&self) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        self.validate()?;
        let nq = self.mass.nrows();
        let na = self.aero.as_ref().map_or(0, |q| q.A_Q.nrows());
        let n = 2 * nq + na;
        let lu = self.mass.clone().lu();
        let minv = |m: &DMatrix<f64>| lu.solve(m).expect("M checked invertible");
        let mut a0 = DMatrix::zeros(n, n);
        let mut at = DMatrix::zeros(n, n);
        a0.view_mut((0, nq), (nq, nq))
            .copy_from(&DMatrix::identity(nq, nq));
        let mut k_eff = self.stiffness_0.clone();
        if let Some(q) = &self.aero {
            k_eff += &q.D_Q * self.qbar;
            a0.view_mut((nq, 2 * nq), (nq, na))
                .copy_from(&(-minv(&q.C_Q) * self.qbar));
            a0.view_mut((2 * nq, 0), (na, nq)).copy_from(&q.B_Q);
            a0.view_mut((2 * nq, 2 * nq), (na, na)).copy_from(&q.A_Q);
        }
        a0.view_mut((nq, 0), (nq, nq)).copy_from(&(-minv(&k_eff)));
        a0.view_mut((nq, nq), (nq, nq))
            .copy_from(&(-minv(&self.damping)));
        at.view_mut((nq, 0), (nq, nq))
            .copy_from(&(-minv(&self.stiffness_theta)));
        Ok((a0, at))
    }

    /// The affine LPV system with force input distribution F (n_q x m: B = [0; M^-1 F; 0]) and
    /// displacement sensors S (p x n_q: C = [S 0 0]), D = 0.
    pub fn to_affine(
        &self,
        force: DMatrix<f64>,
        sensors: DMatrix<f64>,
        parameter: ParameterBox,
    ) -> Result<AffineSs> {
        let (a0, at) = self.state_matrices()?;
        let nq = self.mass.nrows();
        let n = a0.nrows();
        if force.nrows() != nq {
            return Err(Error::dimension("F", format!("{nq} rows"), force.nrows()));
        }
        if sensors.ncols() != nq {
            return Err(Error::dimension(
                "S",
                format!("{nq} columns"),
                sensors.ncols(),
            ));
        }
        let (m, p) = (force.ncols(), sensors.nrows());
        let mut b = DMatrix::zeros(n, m);
        b.view_mut((nq, 0), (nq, m)).copy_from(
            &self
                .mass
                .clone()
                .lu()
                .solve(&force)
                .expect("M checked invertible"),
        );
        let mut c = DMatrix::zeros(p, n);
        c.view_mut((0, 0), (p, nq)).copy_from(&sensors);
        let nominal = StateSpace::new(a0, b, c, DMatrix::zeros(p, m))?;
        let term = StateSpace::new(
            at,
            DMatrix::zeros(n, m),
            DMatrix::zeros(p, n),
            DMatrix::zeros(p, m),
        )?;
        AffineSs::new(nominal, vec![term], parameter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lpv::modal::modal_to_mode;
    use crate::lpv::{ModalLpv, ModalRow};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn one_dof() -> SecondOrderLpv {
        SecondOrderLpv {
            mass: DMatrix::from_element(1, 1, 2.0),
            damping: DMatrix::from_element(1, 1, 1.9),
            stiffness_0: DMatrix::from_element(1, 1, 2.0 * 17.6512f64.powi(2)),
            stiffness_theta: DMatrix::from_element(1, 1, -0.06),
            aero: None,
            qbar: 0.0,
        }
    }

    #[test]
    fn one_dof_matches_the_modal_route_at_the_vertices() {
        let so = one_dof();
        let sys = so
            .to_affine(
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_element(1, 1, 1.0),
                ParameterBox::single("T", 0.0, 5000.0).unwrap(),
            )
            .unwrap();
        // analytic mode of m q'' + c q' + k q: r = -c/2m, i = sqrt(k/m - r^2)
        let analytic = |t: f64| {
            let (m, c, k) = (2.0, 1.9, 2.0 * 17.6512f64.powi(2) - 0.06 * t);
            let r = -c / (2.0 * m);
            (r, (k / m - r * r).sqrt())
        };
        let rows: Vec<ModalRow> = [0.0, 5000.0]
            .iter()
            .map(|&t| {
                let (r, i) = analytic(t);
                let (f, z) = modal_to_mode(r, i);
                ModalRow {
                    temperature_deg_f: t,
                    omega_hz: f,
                    zeta: z,
                }
            })
            .collect();
        let modal = ModalLpv::fit(&rows).unwrap();
        for t in [0.0, 5000.0] {
            let p = sys.eval(&[t]).unwrap().poles();
            let pim = p.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
            assert!((p[0].re - modal.r(t)).abs() < 1e-10, "T={t}");
            assert!((pim - modal.i(t)).abs() < 1e-10, "T={t}");
        }
        // in between the stiffness route is not affine in (r, i): close, not equal
        let p = sys.eval(&[2500.0]).unwrap().poles();
        let pim = p.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
        assert!((pim - modal.i(2500.0)).abs() / pim < 0.05);
    }

    #[test]
    fn state_matrix_satisfies_the_equations_of_motion_with_aero() {
        // independent route: for random (q, q', x_a), x' = A x must satisfy
        // M q'' + C q' + K q + qbar (C_Q x_a + D_Q q) = 0 and x_a' = A_Q x_a + B_Q q.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut r = |a: usize, b: usize| DMatrix::from_fn(a, b, |_, _| rng.random_range(-1.0..1.0));
        let (nq, na) = (3, 2);
        let so = SecondOrderLpv {
            mass: r(nq, nq) + DMatrix::identity(nq, nq) * 3.0,
            damping: r(nq, nq),
            stiffness_0: r(nq, nq),
            stiffness_theta: r(nq, nq),
            aero: Some(UnsteadyAero {
                A_Q: r(na, na),
                B_Q: r(na, nq),
                C_Q: r(nq, na),
                D_Q: r(nq, nq),
            }),
            qbar: 1017.0,
        };
        let (a0, at) = so.state_matrices().unwrap();
        let theta = 0.37;
        let a = &a0 + &at * theta;
        let x = r(2 * nq + na, 1);
        let xd = &a * &x;
        let (q, qd, xa) = (x.rows(0, nq), x.rows(nq, nq), x.rows(2 * nq, na));
        let aero = so.aero.as_ref().unwrap();
        let k = &so.stiffness_0 + &so.stiffness_theta * theta;
        let res = &so.mass * xd.rows(nq, nq)
            + &so.damping * qd
            + &k * q
            + (&aero.C_Q * xa + &aero.D_Q * q) * so.qbar;
        assert!(res.amax() < 1e-9 * (1.0 + so.qbar), "{res}");
        assert!((xd.rows(0, nq) - qd).amax() < 1e-14);
        assert!((xd.rows(2 * nq, na) - (&aero.A_Q * xa + &aero.B_Q * q)).amax() < 1e-12);
    }

    #[test]
    fn refuses_bad_dimensions_and_singular_mass() {
        let mut so = one_dof();
        so.damping = DMatrix::zeros(2, 2);
        assert!(so.validate().unwrap_err().to_string().contains('C'));
        let mut so = one_dof();
        so.mass[(0, 0)] = 0.0;
        assert!(so.validate().unwrap_err().to_string().contains("singular"));
        let mut so = one_dof();
        so.stiffness_theta[(0, 0)] = f64::NAN;
        assert!(so.validate().unwrap_err().to_string().contains("K_theta"));
    }
}
