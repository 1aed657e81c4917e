//! The independent certificate (module docs of [`crate::synthesis`]): the closed-loop
//! bounded-real LMI with one `P` for every vertex closed loop, checked a posteriori in f64.

use nalgebra::DMatrix;

use super::report::SolveReport;
use crate::error::{Error, Result};
use crate::lti::bounded_real::bounded_real_matrix;
use crate::lti::linalg::{eig_range, sym};
use crate::lti::StateSpace;
use crate::sdp::{AffineMat, Lmi, Sdp, SdpSettings, Sense};

/// Options of [`certify`].
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// Strictness margin of the SDP constraints.
    pub margin: f64,
    /// Largest total relative enlargement of gamma in the a-posteriori check.
    pub max_enlargement: f64,
    /// Settings of the certificate SDP solve.
    pub sdp: SdpSettings,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        CertifyOptions {
            margin: 1e-9,
            max_enlargement: 1e-3,
            sdp: SdpSettings::default(),
        }
    }
}

/// A checked bounded-real certificate: one `P` for every vertex closed loop.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The certified gamma (checked in f64 by eigenvalues).
    pub gamma: f64,
    /// gamma returned by the SDP, before the a-posteriori enlargement.
    pub gamma_sdp: f64,
    /// The common Lyapunov matrix P > 0 (closed-loop state coordinates: plant states, then
    /// controller states).
    pub p: DMatrix<f64>,
    /// Smallest eigenvalue of P.
    pub min_eig_p: f64,
    /// Largest eigenvalue of the bounded-real matrix, per vertex, at `gamma`.
    pub max_eig_lmi: Vec<f64>,
    /// Solver report of the certificate SDP.
    pub solve: SolveReport,
}

/// Minimum gamma of the bounded-real LMI with one `P` for all `systems`, checked a posteriori
/// (see the module docs). An SDP failure is an [`Error::Solver`]; a `P` that does not pass
/// the eigenvalue check within `max_enlargement` is an [`Error::Numerical`].
pub fn certify(systems: &[StateSpace], opts: &CertifyOptions) -> Result<Certificate> {
    let first = systems
        .first()
        .ok_or_else(|| Error::invalid("certify", "no closed-loop systems"))?;
    let (n, m, q) = (first.nx(), first.nu(), first.ny());
    for (i, s) in systems.iter().enumerate() {
        if (s.nx(), s.nu(), s.ny()) != (n, m, q) {
            return Err(Error::dimension(
                format!("closed loop {i}"),
                format!("{n} states, {m} inputs, {q} outputs"),
                format!("{} states, {} inputs, {} outputs", s.nx(), s.nu(), s.ny()),
            ));
        }
    }
    let mut sdp = Sdp::new();
    let pv = sdp.symmetric(n);
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    let pe = pv.expr();
    for (i, s) in systems.iter().enumerate() {
        let mut f = Lmi::new(n + m + q);
        f.add(0, 0, &pe.rmul(&s.a).he())?;
        f.add(n, 0, &pe.rmul(&s.b).transpose())?;
        f.add(n, n, &AffineMat::scaled_identity(&g, m, -1.0))?;
        f.add(n + m, 0, &AffineMat::constant(&s.c))?;
        f.add(n + m, n, &AffineMat::constant(&s.d))?;
        f.add(n + m, n + m, &AffineMat::scaled_identity(&g, q, -1.0))?;
        sdp.constrain(
            &format!("closed-loop bounded-real vertex {i}"),
            f,
            Sense::Nsd,
            opts.margin,
        );
    }
    let mut pl = Lmi::new(n);
    pl.add(0, 0, &pe)?;
    sdp.constrain("P > 0", pl, Sense::Psd, opts.margin);
    let sol = sdp.solve("certificate", &opts.sdp)?;
    let report = SolveReport::from("certificate", &sol);
    let p = sym(&sol.value(&pv));
    let gamma_sdp = sol.scalar(&g);
    let min_eig_p = eig_range(&p).0;
    if min_eig_p.is_nan() || min_eig_p <= 0.0 {
        return Err(Error::numerical(
            "certify",
            format!(
                "returned P is not positive definite (min eigenvalue {min_eig_p:e}; solver {})",
                sol.status
            ),
        ));
    }
    let mut gamma = gamma_sdp;
    let mut step = 1e-9;
    loop {
        let eigs: Vec<f64> = systems
            .iter()
            .map(|s| eig_range(&bounded_real_matrix(s, &p, gamma)).1)
            .collect();
        if eigs.iter().all(|e| *e < 0.0) {
            return Ok(Certificate {
                gamma,
                gamma_sdp,
                p,
                min_eig_p,
                max_eig_lmi: eigs,
                solve: report,
            });
        }
        step *= 2.0;
        if step > opts.max_enlargement {
            return Err(Error::numerical(
                "certify",
                format!(
                    "the bounded-real matrix at the returned P is not negative definite even with \
                     gamma enlarged by {:.1e} relative (max eigenvalues {eigs:?}; solver {})",
                    opts.max_enlargement, sol.status
                ),
            ));
        }
        gamma = gamma_sdp * (1.0 + step);
    }
}
