//! Explicit vertex controllers for fixed `(X, Y)` (docs/synthesis.md §5.1): the step that
//! replaces the per-vertex controller-variable SDP of the decoupled route when its result
//! passes the f64 checks, with the SDP kept as the fallback.
//!
//! With `X, Y` fixed, the change-of-variables bounded-real LMI of vertex `i` (module docs of
//! [`crate::synthesis`]) is affine in `Theta = [A^ B^; C^ D^]`:
//!
//! ```text
//! F(Theta) = Psi + Gamma Theta Lambda + (Gamma Theta Lambda)' < 0,
//! Gamma  = [0 B2; I 0; 0 0; 0 D12]       (block rows n, n, nw, nz; columns n, nu)
//! Lambda = [I 0 0 0; 0 C2 D21 0]         (rows n, ny)
//! ```
//!
//! with `Psi = F(0)`. It is solvable iff `Gamma_perp' Psi Gamma_perp < 0` and
//! `Lambda'_perp' Psi Lambda'_perp < 0`, which are the two projection LMIs the back-off solved
//! (Gahinet-Apkarian 1994). One solution in closed form (Iwasaki-Skelton 1994, "All controllers
//! for the general H-infinity control problem", Automatica 30(8), Thm 1; Skelton, Iwasaki and
//! Grigoriadis 1998, Thm 2.3.12, with `R = I/rho` and `L = 0`):
//!
//! ```text
//! Phi   = (rho Gamma Gamma' - Psi)^-1 > 0,
//! Theta = -rho Gamma' Phi Lambda' (Lambda Phi Lambda')^-1,
//! ```
//!
//! for any `rho` that makes `Phi` positive definite. The pole-region (disk) LMI is affine in
//! the same `Theta` and is NOT part of the formula, so every candidate is evaluated in f64 in
//! both LMIs and accepted when both are negative definite (the acceptance of the SDP route,
//! whose solver reports feasibility; the closed-loop certificate that follows applies the
//! rounding allowance of docs/synthesis.md §7.1); a vertex whose candidates all fail goes to
//! the SDP (the caller's fallback).

use nalgebra::DMatrix;

use super::backoff::VertexValues;
use crate::error::{Error, Result};
use crate::interconnect::{GeneralizedPlant, VaryingBlocks};
use crate::lti::linalg::{eig_range, sym};
use crate::lti::rounding::frobenius;

/// The multiples of the smallest admissible `rho` that are tried, in order.
const RHO_FACTORS: [f64; 4] = [2.0, 10.0, 1e2, 1e3];

/// The affine data `(Psi, Gamma, Lambda)` of one LMI `Psi + Gamma Theta Lambda + (.)' < 0`.
struct AffineLmi {
    psi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    lambda: DMatrix<f64>,
}

impl AffineLmi {
    /// `Psi + He(Gamma Theta Lambda)` and the Frobenius norms of its terms.
    fn at(&self, theta: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
        let g = &self.gamma * theta * &self.lambda;
        let terms = frobenius(&self.psi)
            + 2.0 * frobenius(&self.gamma) * frobenius(theta) * frobenius(&self.lambda);
        (&self.psi + &g + g.transpose(), terms)
    }

    /// How far `Psi + He(Gamma Theta Lambda)` lies below zero relative to `||Psi||_F`: its
    /// largest eigenvalue in f64, negated and divided by `||Psi||_F` (> 0: negative definite).
    fn depth(&self, theta: &DMatrix<f64>) -> f64 {
        let (m, _) = self.at(theta);
        -eig_range(&sym(&m)).1 / frobenius(&self.psi).max(1e-300)
    }
}

/// The bounded-real LMI of vertex `v` at `gamma` with `X, Y` fixed (module docs).
fn bounded_real(
    p: &GeneralizedPlant,
    v: &VaryingBlocks,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
) -> AffineLmi {
    let n = p.nx();
    let (nw, nz, nu, ny) = (p.nw(), p.nz(), p.nu(), p.ny());
    let dim = 2 * n + nw + nz;
    let mut psi = DMatrix::zeros(dim, dim);
    let ay = &v.a * y;
    psi.view_mut((0, 0), (n, n))
        .copy_from(&(&ay + ay.transpose()));
    psi.view_mut((n, 0), (n, n)).copy_from(&v.a.transpose());
    let xa = x * &v.a;
    psi.view_mut((n, n), (n, n))
        .copy_from(&(&xa + xa.transpose()));
    psi.view_mut((2 * n, 0), (nw, n))
        .copy_from(&v.b1.transpose());
    psi.view_mut((2 * n, n), (nw, n))
        .copy_from(&(x * &v.b1).transpose());
    psi.view_mut((2 * n + nw, 0), (nz, n))
        .copy_from(&(&v.c1 * y));
    psi.view_mut((2 * n + nw, n), (nz, n)).copy_from(&v.c1);
    psi.view_mut((2 * n + nw, 2 * n), (nz, nw))
        .copy_from(&v.d11);
    for k in 2 * n..dim {
        psi[(k, k)] = -gamma;
    }
    let psi = lower_to_symmetric(&psi);
    let mut g = DMatrix::zeros(dim, n + nu);
    g.view_mut((0, n), (n, nu)).copy_from(&p.b2);
    g.view_mut((n, 0), (n, n)).fill_with_identity();
    g.view_mut((2 * n + nw, n), (nz, nu)).copy_from(&p.d12);
    let mut l = DMatrix::zeros(n + ny, dim);
    l.view_mut((0, 0), (n, n)).fill_with_identity();
    l.view_mut((n, n), (ny, n)).copy_from(&p.c2);
    l.view_mut((n, 2 * n), (ny, nw)).copy_from(&p.d21);
    AffineLmi {
        psi,
        gamma: g,
        lambda: l,
    }
}

/// The disk LMI of vertex `v` (radius `r`, divided by `r`; module docs of
/// [`crate::synthesis`]) with `X, Y` fixed.
fn disk(
    p: &GeneralizedPlant,
    v: &VaryingBlocks,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    r: f64,
) -> AffineLmi {
    let n = p.nx();
    let (nu, ny) = (p.nu(), p.ny());
    let s = 1.0 / r;
    let mut psi = DMatrix::zeros(4 * n, 4 * n);
    let eye = DMatrix::<f64>::identity(n, n);
    for k in [0, 2] {
        psi.view_mut((k * n, k * n), (n, n)).copy_from(&-y);
        psi.view_mut(((k + 1) * n, k * n), (n, n)).copy_from(&-&eye);
        psi.view_mut(((k + 1) * n, (k + 1) * n), (n, n))
            .copy_from(&-x);
    }
    // upper-right blocks (A Y, A; 0, X A)/r, mirrored below
    psi.view_mut((2 * n, 0), (n, n))
        .copy_from(&(&v.a * y * s).transpose());
    psi.view_mut((3 * n, 0), (n, n))
        .copy_from(&(v.a.transpose() * s));
    psi.view_mut((3 * n, n), (n, n))
        .copy_from(&(x * &v.a * s).transpose());
    let psi = lower_to_symmetric(&psi);
    let mut g = DMatrix::zeros(4 * n, n + nu);
    g.view_mut((0, n), (n, nu)).copy_from(&p.b2);
    g.view_mut((n, 0), (n, n)).fill_with_identity();
    let mut l = DMatrix::zeros(n + ny, 4 * n);
    l.view_mut((0, 2 * n), (n, n)).fill_with_identity();
    l.view_mut((n, 3 * n), (ny, n)).copy_from(&(&p.c2 * s));
    l.view_mut((0, 2 * n), (n, n)).scale_mut(s);
    AffineLmi {
        psi,
        gamma: g,
        lambda: l,
    }
}

/// The symmetric matrix whose lower triangle (diagonal included) is that of `m`.
fn lower_to_symmetric(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    DMatrix::from_fn(n, n, |r, c| if r >= c { m[(r, c)] } else { m[(c, r)] })
}

/// The smallest `rho` with `rho Gamma Gamma' - Psi > 0`, from the Schur complement on the
/// range of `Gamma` (module docs): with `Gamma = Q R` and `Q_perp`, it is the largest
/// generalized eigenvalue of `S = Q'PsiQ + Q'PsiQ_perp (-Q_perp'PsiQ_perp)^-1 Q_perp'PsiQ`
/// against `R R'`. `None` when `Q_perp' Psi Q_perp` is not negative definite (the projection
/// LMI fails at this point).
fn rho_min(lmi: &AffineLmi) -> Option<f64> {
    let dim = lmi.psi.nrows();
    let k = lmi.gamma.ncols();
    let svd = lmi.gamma.clone().svd(true, false);
    let u = svd.u?;
    // Q: the range of Gamma (thin SVD, k columns); Q_perp: the null space of Gamma'. `None`
    // when Gamma is not of full column rank ([B2; D12] rank-deficient): no formula, the SDP.
    let q = u.columns(0, k).clone_owned();
    let q_perp = crate::lti::linalg::null_space(&lmi.gamma.transpose());
    if q_perp.ncols() + k != dim {
        return None;
    }
    let p11 = q.transpose() * &lmi.psi * &q;
    let p12 = q.transpose() * &lmi.psi * &q_perp;
    let p22 = sym(&(q_perp.transpose() * &lmi.psi * &q_perp));
    let neg = (-&p22).cholesky()?;
    let s = &p11 + &p12 * neg.solve(&p12.transpose());
    // R R' = Q' Gamma Gamma' Q
    let rr = sym(&(q.transpose() * &lmi.gamma * lmi.gamma.transpose() * &q));
    let l = rr.cholesky()?.l();
    let li = l.try_inverse()?;
    let m = sym(&(&li * sym(&s) * li.transpose()));
    let top = m
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    top.is_finite().then_some(top.max(0.0))
}

/// `Theta = -rho Gamma' Phi Lambda' (Lambda Phi Lambda')^-1`, `Phi = (rho Gamma Gamma' - Psi)^-1`.
fn central_solution(lmi: &AffineLmi, rho: f64) -> Option<DMatrix<f64>> {
    let h = sym(&(&lmi.gamma * lmi.gamma.transpose() * rho - &lmi.psi));
    let phi = h.cholesky()?.inverse();
    let lpl = sym(&(&lmi.lambda * &phi * lmi.lambda.transpose()));
    let rhs = (&lmi.gamma.transpose() * &phi * lmi.lambda.transpose()).transpose();
    // Theta' = (Lambda Phi Lambda')^-1 (Gamma' Phi Lambda')'
    let theta_t = lpl.cholesky()?.solve(&rhs);
    Some(theta_t.transpose() * -rho)
}

/// The explicit controller variables of vertex `i` at `gamma` with `X, Y` fixed (module docs),
/// or `None` when no candidate passes both f64 checks (the caller then solves the SDP).
/// Returns the values and the accepted candidate's smaller relative depth (bounded-real, disk;
/// [`AffineLmi::depth`]).
pub fn vertex_values(
    p: &GeneralizedPlant,
    i: usize,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
    disk_radius: Option<f64>,
) -> Result<Option<(VertexValues, f64)>> {
    let v = p
        .vertices
        .get(i)
        .ok_or_else(|| Error::invalid("explicit vertex controller", format!("no vertex {i}")))?;
    let br = bounded_real(p, v, x, y, gamma);
    let dk = disk_radius.map(|r| disk(p, v, x, y, r));
    let Some(r0) = rho_min(&br) else {
        return Ok(None);
    };
    let scale = frobenius(&br.psi) / frobenius(&br.gamma).powi(2).max(1e-300);
    let base = r0.max(1e-12 * scale);
    let mut best: Option<(DMatrix<f64>, f64)> = None;
    for f in RHO_FACTORS {
        let Some(theta) = central_solution(&br, base * f) else {
            continue;
        };
        if !theta.iter().all(|t| t.is_finite()) {
            continue;
        }
        // negative definite in f64, not the rounding allowance (module docs)
        let slack = match &dk {
            Some(d) => br.depth(&theta).min(d.depth(&theta)),
            None => br.depth(&theta),
        };
        if slack > 0.0 && best.as_ref().is_none_or(|b| slack > b.1) {
            best = Some((theta, slack));
        }
    }
    let n = p.nx();
    let (nu, ny) = (p.nu(), p.ny());
    Ok(best.map(|(t, s)| {
        (
            VertexValues {
                ah: t.view((0, 0), (n, n)).clone_owned(),
                bh: t.view((0, n), (n, ny)).clone_owned(),
                ch: t.view((n, 0), (nu, n)).clone_owned(),
                dh: t.view((n, n), (nu, ny)).clone_owned(),
            },
            s,
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interconnect::FrozenPlant;
    use crate::lpv::ParameterBox;
    use crate::lti::rounding::{Definiteness, DefinitenessCheck};
    use crate::sdp::{AffineMat, Sdp};
    use crate::synthesis::lmis::{cov_problem, vertex_vars};
    use crate::synthesis::SynthesisOptions;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
    }

    fn random_plant(rng: &mut ChaCha8Rng) -> GeneralizedPlant {
        let (n, nw, nz, nu, ny) = (3, 2, 2, 1, 1);
        let b2 = random(rng, n, nu);
        let c2 = random(rng, ny, n);
        let d12 = random(rng, nz, nu);
        let d21 = random(rng, ny, nw);
        let corners = (0..2)
            .map(|_| FrozenPlant {
                a: random(rng, n, n),
                b1: random(rng, n, nw),
                b2: b2.clone(),
                c1: random(rng, nz, n),
                c2: c2.clone(),
                d11: random(rng, nz, nw) * 0.1,
                d12: d12.clone(),
                d21: d21.clone(),
                d22: DMatrix::zeros(ny, nu),
            })
            .collect();
        GeneralizedPlant::new(ParameterBox::unnamed(&[[0.0, 1.0]]).unwrap(), corners).unwrap()
    }

    /// The affine data (Psi, Gamma, Lambda) reproduce the SDP layer's change-of-variables LMIs
    /// ([`cov_problem`], an independent assembly) at random controller variables, bounded-real
    /// and disk, to rounding (1e-12 relative).
    #[test]
    fn affine_form_matches_the_sdp_assembly() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..5 {
            let p = random_plant(&mut rng);
            let n = p.nx();
            let x = sym(&random(&mut rng, n, n));
            let y = sym(&random(&mut rng, n, n));
            let (gamma, r) = (2.5, 7.0);
            let opts = SynthesisOptions {
                disk_radius: Some(r),
                margin: 0.0,
                ..SynthesisOptions::default()
            };
            let mut sdp = Sdp::new();
            let kv = [vertex_vars(&p, &mut sdp)];
            cov_problem(
                &p,
                &[1],
                &kv,
                &AffineMat::constant(&x),
                &AffineMat::constant(&y),
                Ok(gamma),
                &opts,
                &mut sdp,
            )
            .unwrap();
            let vals: Vec<f64> = (0..sdp.n_vars())
                .map(|_| rng.random_range(-2.0..2.0))
                .collect();
            let k = &kv[0];
            let theta = {
                let mut t = DMatrix::zeros(n + p.nu(), n + p.ny());
                t.view_mut((0, 0), (n, n)).copy_from(&k.ah.value(&vals));
                t.view_mut((0, n), (n, p.ny()))
                    .copy_from(&k.bh.value(&vals));
                t.view_mut((n, 0), (p.nu(), n))
                    .copy_from(&k.ch.value(&vals));
                t.view_mut((n, n), (p.nu(), p.ny()))
                    .copy_from(&k.dh.value(&vals));
                t
            };
            let v = &p.vertices[1];
            let checks = sdp.check(&vals);
            for (lmi, (name, extreme)) in
                [bounded_real(&p, v, &x, &y, gamma), disk(&p, v, &x, &y, r)]
                    .iter()
                    .zip(&checks)
            {
                let (m, terms) = lmi.at(&theta);
                let hi = eig_range(&m).1;
                assert!(
                    (hi - extreme).abs() <= 1e-12 * terms,
                    "{name}: affine form {hi} vs SDP assembly {extreme}"
                );
            }
        }
    }

    /// The closed-form solution solves `Psi + He(Gamma Theta Lambda) < 0` whenever a solution
    /// exists: problems built around a known solution `Theta_0` (`Psi = -I - He(Gamma Theta_0
    /// Lambda)`), with random full-rank Gamma, Lambda, for every tried `rho` factor.
    #[test]
    fn central_solution_solves_feasible_problems() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..20 {
            let (dim, k, m) = (9, 3, 2);
            let gamma = random(&mut rng, dim, k);
            let lambda = random(&mut rng, m, dim);
            let theta0 = random(&mut rng, k, m) * 3.0;
            let h = &gamma * &theta0 * &lambda;
            let psi = -DMatrix::<f64>::identity(dim, dim) - &h - h.transpose();
            let lmi = AffineLmi { psi, gamma, lambda };
            let r0 = rho_min(&lmi).expect("projection condition holds");
            for f in RHO_FACTORS {
                let t = central_solution(&lmi, r0 * f).expect("Phi > 0 above rho_min");
                let (m, terms) = lmi.at(&t);
                let c = DefinitenessCheck::of(&m, Definiteness::Negative, terms);
                assert!(
                    c.passes(),
                    "rho = {f} rho_min: largest eigenvalue {:e}",
                    c.extreme_eig
                );
            }
            // below rho_min, rho Gamma Gamma' - Psi is not positive definite
            assert!(central_solution(&lmi, 0.5 * r0).is_none() || r0 == 0.0);
        }
    }

    /// An infeasible problem (the projection condition fails: Psi positive on the null space of
    /// Gamma') gives no rho and no candidate.
    #[test]
    fn infeasible_problem_gives_no_solution() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let gamma = random(&mut rng, 6, 2);
        let lambda = random(&mut rng, 2, 6);
        let lmi = AffineLmi {
            psi: DMatrix::identity(6, 6),
            gamma,
            lambda,
        };
        assert!(rho_min(&lmi).is_none());
    }
}
