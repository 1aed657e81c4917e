//! Polytopic LPV H-infinity synthesis (change of variables, Scherer-Gahinet-Chilali 1997)
//! and the independent closed-loop bounded-real certificate (docs/synthesis.md).
//!
//! # Generalized plant
//!
//! At vertex `i` of the parameter box (corners in binary order: bit `k` of the vertex index
//! is 0 for the lower and 1 for the upper bound of parameter `k`)
//!
//! ```text
//! x' = A_i x + B1_i w + B2 u
//! z  = C1_i x + D11_i w + D12 u
//! y  = C2 x + D21 w                (D22 = 0)
//! ```
//!
//! `B2, C2, D12, D21` must not depend on the parameters and `D22` must vanish; a plant that
//! breaks this is refused by [`GeneralizedPlant::new`], naming the matrix.
//!
//! # Synthesis LMIs
//!
//! Common `X, Y` (n x n, symmetric), per vertex `(A^_i, B^_i, C^_i, D^_i)`:
//!
//! ```text
//! [ He(A_i Y + B2 C^_i)            (.)'                      (.)'       (.)'
//!   A^_i + (A_i + B2 D^_i C2)'     He(X A_i + B^_i C2)       (.)'       (.)'
//!   (B1_i + B2 D^_i D21)'          (X B1_i + B^_i D21)'      -gamma I   (.)'
//!   C1_i Y + D12 C^_i              C1_i + D12 D^_i C2        D11_i + D12 D^_i D21   -gamma I ] < 0
//! [ X  I ; I  Y ] > 0
//! ```
//!
//! This is the bounded-real LMI of the closed loop after the congruence with
//! `Pi_1 = [Y I; M' 0]` (`X_cl Pi_1 = Pi_2 = [I X; 0 N']`), with
//! `Pi_1' X_cl A_cl Pi_1 = [A Y + B2 C^, A + B2 D^ C2; A^, X A + B^ C2]`.
//!
//! Closed-loop pole region, the Chilali-Gahinet disk `|s| <= r`: `A_cl` has its eigenvalues in
//! the disk iff some `X_cl > 0` satisfies `[-r X_cl, X_cl A_cl; A_cl' X_cl, -r X_cl] < 0`.
//! The congruence with `diag(Pi_1, Pi_1)` turns it into, per vertex (divided by `r`),
//!
//! ```text
//! [ -Y        -I       (A_i Y + B2 C^_i)/r   (A_i + B2 D^_i C2)/r
//!   -I        -X       A^_i/r                (X A_i + B^_i C2)/r
//!   (.)'      (.)'     -Y                    -I
//!   (.)'      (.)'     -I                    -X                   ] < 0.
//! ```
//!
//! Steps: (1) minimize gamma: `gamma_opt`; (2) back-off: fix `gamma = (1 + eps) gamma_opt` and
//! maximize `t` with `[X I; I Y] >= t I`, `X <= kappa I`, `Y <= kappa I` (this keeps
//! `I - X Y` away from singularity; minimizing trace X + trace Y would do the opposite);
//! (3) reconstruction, per vertex, from `I - X Y = N M'` (SVD, `N = U S^1/2`, `M = V S^1/2`):
//!
//! ```text
//! D_K = D^
//! C_K = (C^ - D_K C2 Y) M^-T
//! B_K = N^-1 (B^ - X B2 D_K)
//! A_K = N^-1 (A^ - X (A - B2 D_K C2) Y - B^ C2 Y - X B2 C^) M^-T
//! ```
//!
//! Since `X, Y` are common and the map is affine in `(A_i, A^_i, ...)`, the controller of an
//! interior parameter is the multilinear (box) interpolation of the vertex controllers, and the
//! closed loop is then in the convex hull of the vertex closed loops.
//!
//! # Certificate
//!
//! [`certify`] minimizes gamma in the closed-loop bounded-real LMI with ONE `P`
//!
//! ```text
//! P > 0,   [ A_i' P + P A_i   P B_i     C_i'
//!            B_i' P           -gamma I  D_i'
//!            C_i              D_i       -gamma I ] < 0    at every vertex i,
//! ```
//!
//! independently of the synthesis variables, then checks the returned `P` in f64 by
//! eigenvalues, enlarging gamma in small relative steps if the check fails.
//!
//! # Files, one per stage
//!
//! [`lmis`] (the LMIs above), [`gamma`] (step 1), [`backoff`] (step 2), [`mod@reconstruct`]
//! (step 3), [`certificate`], [`frozen`] (the frozen-parameter verification grid), [`report`]
//! (solver reports). [`synthesize`] is the sequence of the three steps; each returns a typed
//! result ([`GammaMin`], [`Backoff`], [`Reconstruction`]).

use std::time::Instant;

use nalgebra::DMatrix;

use crate::error::{Error, Result};
pub use crate::interconnect::{FrozenPlant, GeneralizedPlant, VaryingBlocks};
pub use crate::lpv::VertexSystem;
pub use crate::lti::linalg::{eigenvalues_sym, max_abs, null_space};
use crate::lti::{lft_lower, StateSpace};
use crate::sdp::SdpSettings;

pub mod backoff;
pub mod certificate;
pub mod dk;
pub mod explicit;
pub mod frozen;
pub mod gamma;
pub mod lmis;
pub mod physical;
pub mod rate;
pub mod reconstruct;
pub mod report;

pub use crate::lti::bounded_real::bounded_real_matrix;
pub use backoff::{Backoff, VertexValues};
pub use certificate::{certify, Certificate, CertifyOptions};
pub use frozen::{frozen_grid, FrozenPoint};
pub use gamma::{minimize_gamma, GammaMin};
pub use lmis::LmiForm;
pub use reconstruct::{factor_coupling, reconstruct, Reconstruction};
pub use report::SolveReport;

/// A gain-scheduled controller: vertex controllers (inputs y, output u) interpolated
/// multilinearly over the box, [`VertexSystem::at`].
pub type LpvController = VertexSystem;

/// Closed loop of a plant (with `D22 = 0`) and a controller `u = K y`, from `w` to `z`: the
/// lower LFT [`lft_lower`] (formula there).
pub fn closed_loop(p: &FrozenPlant, k: &StateSpace) -> Result<StateSpace> {
    if max_abs(&p.d22) != 0.0 {
        return Err(Error::invalid("D22", "closed_loop needs D22 = 0"));
    }
    if k.nu() != p.c2.nrows() || k.ny() != p.b2.ncols() {
        return Err(Error::dimension(
            "controller",
            format!("{} inputs, {} outputs", p.c2.nrows(), p.b2.ncols()),
            format!("{} inputs, {} outputs", k.nu(), k.ny()),
        ));
    }
    lft_lower(&p.system()?, k)
}

/// Options of [`synthesize`].
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisOptions {
    /// Back-off eps: the conditioning re-solve runs at `(1 + eps) gamma_opt` (default 0.05).
    pub backoff: f64,
    /// Closed-loop pole disk radius `r_max` in rad/s; `None` switches the region off.
    pub disk_radius: Option<f64>,
    /// Bound `X, Y <= kappa I` of the back-off problem.
    pub kappa: f64,
    /// Strictness margin of the synthesis LMIs.
    pub margin: f64,
    /// How the SDPs are organized (default [`SynthesisMethod::Decoupled`]).
    pub method: SynthesisMethod,
    /// With `Decoupled` and a disk: minimize gamma in the joint change-of-variables problem
    /// with the disk (exact gamma_opt with the pole region) instead of the projection form
    /// (which cannot carry the disk and gives the gamma_opt without it).
    pub joint_gamma: bool,
    /// With `Decoupled`: try the explicit controller formula for each vertex first
    /// ([`explicit`], docs/synthesis.md §5.1) and solve the vertex SDP only where its result
    /// fails the f64 checks of the bounded-real or the disk LMI.
    pub explicit_vertices: bool,
    /// Settings of every synthesis SDP solve.
    pub sdp: SdpSettings,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            backoff: 0.05,
            disk_radius: Some(1e4),
            kappa: 1e4,
            margin: 1e-8,
            method: SynthesisMethod::Decoupled,
            joint_gamma: false,
            explicit_vertices: true,
            sdp: SdpSettings::default(),
        }
    }
}

/// How the synthesis SDPs are organized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SynthesisMethod {
    /// gamma minimization and back-off in the change of variables, all vertices jointly.
    Joint,
    /// gamma minimization and back-off in the (small) projection form for (X, Y), then the
    /// per-vertex controller variables with (X, Y) fixed (the vertex problems decouple),
    /// minimizing gamma_i with the disk; the joint back-off problem is the fallback where a
    /// vertex problem fails or exceeds the back-off gamma.
    Decoupled,
}

/// Result of [`synthesize`] (before certification).
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// The synthesis LMI bound (minimum gamma); NOT a certified number.
    pub gamma_opt: f64,
    /// Whether `gamma_opt` was minimized with the disk constraint (joint change-of-variables
    /// minimization with a disk). In the default decoupled mode it is not: gamma_opt is the
    /// optimum WITHOUT the pole region (docs/synthesis.md §5).
    pub gamma_opt_with_disk: bool,
    /// The gamma the back-off solve was run at, `(1 + eps) gamma_opt` (synthesis bound).
    pub gamma_backoff: f64,
    /// The achieved `t` of the back-off problem.
    pub t_backoff: f64,
    /// Lyapunov variable X common to all vertices, from the back-off solve (plant state
    /// coordinates, i.e. the scaled synthesis coordinates for [`crate::interconnect::ScaledPlant`];
    /// docs/synthesis.md §2).
    pub x: DMatrix<f64>,
    /// Lyapunov variable Y common to all vertices, from the back-off solve (same coordinates as
    /// `x`).
    pub y: DMatrix<f64>,
    /// Condition number of M in `I - X Y = N M'`, `sqrt(s_max / s_min)` of `I - X Y`
    /// (docs/synthesis.md §6).
    pub cond_m: f64,
    /// Condition number of N in `I - X Y = N M'` (equal to `cond_m`, docs/synthesis.md §6).
    pub cond_n: f64,
    /// The reconstructed vertex controllers (not yet certified).
    pub controller: LpvController,
    /// Report of every SDP solve, in order.
    pub solves: Vec<SolveReport>,
}

fn check_options(opts: &SynthesisOptions) -> Result<()> {
    if !(opts.backoff.is_finite() && opts.backoff >= 0.0) {
        return Err(Error::invalid(
            "backoff",
            format!("must be >= 0, got {}", opts.backoff),
        ));
    }
    if let Some(r) = opts.disk_radius {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(
                "disk_radius",
                format!("must be > 0, got {r}"),
            ));
        }
    }
    if !(opts.kappa.is_finite() && opts.kappa > 0.0) {
        return Err(Error::invalid(
            "kappa",
            format!("must be > 0, got {}", opts.kappa),
        ));
    }
    Ok(())
}

/// Polytopic LPV H-infinity synthesis (module docs for the LMIs): gamma minimization, back-off,
/// reconstruction. `log` receives progress lines.
pub fn synthesize(
    p: &GeneralizedPlant,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Synthesis> {
    check_options(opts)?;
    let joint_gamma_min =
        opts.method == SynthesisMethod::Joint || opts.disk_radius.is_some() && opts.joint_gamma;
    let form = if joint_gamma_min {
        LmiForm::ChangeOfVariables
    } else {
        LmiForm::Projection
    };
    let gamma = minimize_gamma(p, form, opts, log)?;
    let b = backoff::backoff(p, (1.0 + opts.backoff) * gamma.gamma_opt, opts, log)?;
    let rec = reconstruct(p, &b)?;
    let mut solves = vec![gamma.solve];
    solves.extend(b.solves);
    Ok(Synthesis {
        gamma_opt: gamma.gamma_opt,
        gamma_opt_with_disk: joint_gamma_min && opts.disk_radius.is_some(),
        gamma_backoff: b.gamma,
        t_backoff: b.t,
        x: b.x,
        y: b.y,
        cond_m: rec.cond_m,
        cond_n: rec.cond_n,
        controller: rec.controller,
        solves,
    })
}

/// Refuse a vertex closed loop whose spectral abscissa is not negative, NaN included (a NaN
/// marks a failed eigenvalue computation, [`StateSpace::poles`]; docs/synthesis.md §7 step 1).
fn require_stable_vertex_loops(cls: &[StateSpace]) -> Result<()> {
    for (i, c) in cls.iter().enumerate() {
        if !c.is_stable(0.0) {
            let sa = c.spectral_abscissa();
            return Err(Error::numerical(
                "synthesis",
                format!("reconstructed closed loop at vertex {i} is not stable (max Re = {sa:e})"),
            ));
        }
    }
    Ok(())
}

/// Everything a certified synthesis run produced.
#[derive(Debug, Clone)]
pub struct CertifiedDesign {
    /// The synthesis result (gamma_opt, X, Y, controller).
    pub synthesis: Synthesis,
    /// The independent certificate; its `gamma` is gamma_certified (docs/synthesis.md §7).
    pub certificate: Certificate,
    /// The vertex closed loops w -> z the certificate was computed for, in box-corner order.
    pub closed_loops: Vec<StateSpace>,
    /// Wall-clock time of synthesis and certification (s).
    pub elapsed_s: f64,
}

/// Synthesize, then certify the reconstructed vertex closed loops.
pub fn synthesize_and_certify(
    p: &GeneralizedPlant,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<CertifiedDesign> {
    let t0 = Instant::now();
    let syn = synthesize(p, opts, log)?;
    let cls = (0..p.vertices.len())
        .map(|i| closed_loop(&p.vertex_matrices(i), &syn.controller.vertices[i]))
        .collect::<Result<Vec<_>>>()?;
    require_stable_vertex_loops(&cls)?;
    log("certificate: solving the closed-loop bounded-real LMI...");
    let cert = certify(
        &cls,
        &CertifyOptions {
            sdp: opts.sdp,
            ..CertifyOptions::default()
        },
    )?;
    log(&format!(
        "certificate: gamma_certified = {:.6} (P from {}{}); smallest slack over the rounding \
         allowance {:.3e}{}",
        cert.gamma,
        cert.source,
        cert.solve.as_ref().map_or(String::new(), |r| format!(
            ", {} after {} iterations, {:.2} s",
            r.status, r.iterations, r.solve_time_s
        )),
        cert.min_slack(),
        cert.strict_slack.map_or(String::new(), |s| format!(
            " (re-solved with strict slack {s:.3e})"
        ))
    ));
    Ok(CertifiedDesign {
        synthesis: syn,
        certificate: cert,
        closed_loops: cls,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::lpv::ParameterBox;

    fn unit_box() -> ParameterBox {
        ParameterBox::unnamed(&[[0.0, 1.0]]).unwrap()
    }

    fn single_thread() {
        // SAFETY: tests set the same value; OpenBLAS reads it once at first use.
        unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    }

    fn first_order(a: f64, b: f64, c: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_element(1, 1, a),
            DMatrix::from_element(1, 1, b),
            DMatrix::from_element(1, 1, c),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn certificate_of_first_order_system_is_its_dc_gain() {
        single_thread();
        // G = 2/(s + 3): ||G||_inf = 2/3.
        let c = certify(&[first_order(-3.0, 1.0, 2.0)], &CertifyOptions::default()).unwrap();
        assert!(
            c.gamma >= 2.0 / 3.0 - 1e-9 && c.gamma < 2.0 / 3.0 * (1.0 + 1e-5),
            "{}",
            c.gamma
        );
        assert!(c.p_check.passes() && c.vertex_checks[0].passes(), "{c:?}");
        assert!(c.min_slack() > 0.0);
    }

    /// The strict-slack re-solve of docs/synthesis.md §7.1, forced: a first solve with a
    /// NEGATIVE margin (the LMIs may be +1e-6 indefinite) returns a point on the wrong side of
    /// zero, which no enlargement of gamma is allowed to rescue (`max_enlargement` 0), so the
    /// certificate must come from the re-solve with `LMI <= -s I`, and still be 2/3.
    #[test]
    fn a_point_that_misses_the_allowance_is_re_solved_with_a_strict_slack() {
        single_thread();
        let sys = first_order(-3.0, 1.0, 2.0);
        let relaxed = CertifyOptions {
            margin: -1e-6,
            max_enlargement: 0.0,
            ..CertifyOptions::default()
        };
        let c = certify(std::slice::from_ref(&sys), &relaxed).unwrap();
        let s = c.strict_slack.expect("the re-solve ran");
        assert!(s > 0.0, "{s:e}");
        assert!(c.p_check.passes() && c.vertex_checks[0].passes(), "{c:?}");
        // the slack costs gamma about s (the -gamma I blocks must reach -s)
        assert!(
            c.gamma >= 2.0 / 3.0 - 1e-9 && c.gamma < 2.0 / 3.0 * (1.0 + 1e-5) + 2.0 * s,
            "{} (s = {s:e})",
            c.gamma
        );
        // the default options accept the first point (no re-solve)
        let d = certify(&[sys], &CertifyOptions::default()).unwrap();
        assert!(d.strict_slack.is_none());
    }

    #[test]
    fn vertex_loop_check_refuses_unstable_and_nan_abscissa() {
        let stable = first_order(-1.0, 1.0, 1.0);
        assert!(require_stable_vertex_loops(std::slice::from_ref(&stable)).is_ok());
        let marginal = first_order(0.0, 1.0, 1.0);
        let e = require_stable_vertex_loops(&[stable.clone(), marginal]).unwrap_err();
        assert!(e.to_string().contains("vertex 1"), "{e}");
        // A NaN in A makes the spectral abscissa NaN; `sa >= 0.0` would let it pass.
        let mut nan = stable.clone();
        nan.a[(0, 0)] = f64::NAN;
        assert!(nan.spectral_abscissa().is_nan());
        let e = require_stable_vertex_loops(&[nan]).unwrap_err();
        assert!(
            e.to_string().contains("vertex 0") && e.to_string().contains("NaN"),
            "{e}"
        );
    }

    #[test]
    fn refuses_parameter_dependent_b2_and_nonzero_d22() {
        let base = FrozenPlant {
            a: DMatrix::from_element(1, 1, -1.0),
            b1: DMatrix::from_element(1, 1, 1.0),
            b2: DMatrix::from_element(1, 1, 1.0),
            c1: DMatrix::from_element(1, 1, 1.0),
            c2: DMatrix::from_element(1, 1, 1.0),
            d11: DMatrix::zeros(1, 1),
            d12: DMatrix::from_element(1, 1, 1.0),
            d21: DMatrix::from_element(1, 1, 1.0),
            d22: DMatrix::zeros(1, 1),
        };
        let mut other = base.clone();
        other.b2[(0, 0)] = 2.0;
        let e = GeneralizedPlant::new(unit_box(), vec![base.clone(), other]).unwrap_err();
        assert!(
            e.to_string().contains("B2") && e.to_string().contains("depends"),
            "{e}"
        );
        let mut other = base.clone();
        other.d21[(0, 0)] = 3.0;
        let e = GeneralizedPlant::new(unit_box(), vec![base.clone(), other]).unwrap_err();
        assert!(e.to_string().contains("D21"), "{e}");
        let mut other = base.clone();
        other.d22[(0, 0)] = 0.1;
        let e = GeneralizedPlant::new(unit_box(), vec![base.clone(), other]).unwrap_err();
        assert!(e.to_string().contains("D22"), "{e}");
        let e = GeneralizedPlant::new(ParameterBox::unnamed(&[]).unwrap(), vec![base.clone()])
            .unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let e = GeneralizedPlant::new(
            ParameterBox::unnamed(&[[1.0, 1.0]]).unwrap(),
            vec![base.clone(), base],
        )
        .unwrap_err();
        assert!(e.to_string().contains("parameter box"), "{e}");
    }
}
