//! The LFT form of an affine LPV system (seed Fig. 1): `P(theta) = F_l(P_hat, Theta)` with an
//! LTI plant `P_hat` and the parameter block `Theta = diag(theta_1 I_{q_1}, ..., theta_n I_{q_n})`
//! closing its lower loop `w = Theta z`.
//!
//! Construction: each coefficient `[A_k B_k; C_k D_k]` is factored by a rank-revealing SVD as
//! `F_k G_k` with `F_k = U sqrt(S)`, `G_k = sqrt(S) V'` (q_k = its rank), so that
//! `z_k = G_k [x; u]`, `[x'; y] += F_k w_k`. `P_hat`'s `z -> w` feedthrough is zero, so the
//! lower LFT is always well posed and reproduces the affine evaluation exactly.

use nalgebra::DMatrix;

use crate::error::Result;
use crate::lpv::AffineSs;
use crate::lti::{ops, StateSpace};

/// The LFT form of an [`AffineSs`].
#[derive(Debug, Clone, PartialEq)]
pub struct LftForm {
    /// P_hat: inputs [u; w_1..w_n], outputs [y; z_1..z_n].
    pub p_hat: StateSpace,
    /// q_k: the repetition of theta_k in Theta (rank of its coefficient).
    pub block_sizes: Vec<usize>,
    /// Inputs and outputs of the original system.
    pub nu: usize,
    /// Outputs of the original system.
    pub ny: usize,
}

impl LftForm {
    /// Build the LFT form of `sys`. Coefficient singular values below `rank_tol * sigma_max`
    /// are dropped (they contribute at most that relative error).
    pub fn from_affine(sys: &AffineSs, rank_tol: f64) -> Result<Self> {
        let (n, m, p) = (sys.nx(), sys.nu(), sys.ny());
        let mut fx = Vec::new(); // n x q_k
        let mut fy = Vec::new(); // p x q_k
        let mut gx = Vec::new(); // q_k x n
        let mut gu = Vec::new(); // q_k x m
        let mut sizes = Vec::new();
        for t in &sys.terms {
            let mut mk = DMatrix::zeros(n + p, n + m);
            mk.view_mut((0, 0), (n, n)).copy_from(&t.a);
            mk.view_mut((0, n), (n, m)).copy_from(&t.b);
            mk.view_mut((n, 0), (p, n)).copy_from(&t.c);
            mk.view_mut((n, n), (p, m)).copy_from(&t.d);
            let svd = mk.clone().svd(true, true);
            let (u, vt) = (svd.u.expect("u requested"), svd.v_t.expect("v_t requested"));
            let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
            let keep: Vec<usize> = (0..svd.singular_values.len())
                .filter(|&i| smax > 0.0 && svd.singular_values[i] > rank_tol * smax)
                .collect();
            let q = keep.len();
            let mut f = DMatrix::zeros(n + p, q);
            let mut g = DMatrix::zeros(q, n + m);
            for (c, &i) in keep.iter().enumerate() {
                let s = svd.singular_values[i].sqrt();
                f.set_column(c, &(u.column(i) * s));
                g.set_row(c, &(vt.row(i) * s));
            }
            fx.push(f.rows(0, n).into_owned());
            fy.push(f.rows(n, p).into_owned());
            gx.push(g.columns(0, n).into_owned());
            gu.push(g.columns(n, m).into_owned());
            sizes.push(q);
        }
        let qt: usize = sizes.iter().sum();
        let mut b = DMatrix::zeros(n, m + qt);
        let mut c = DMatrix::zeros(p + qt, n);
        let mut d = DMatrix::zeros(p + qt, m + qt);
        b.view_mut((0, 0), (n, m)).copy_from(&sys.nominal.b);
        c.view_mut((0, 0), (p, n)).copy_from(&sys.nominal.c);
        d.view_mut((0, 0), (p, m)).copy_from(&sys.nominal.d);
        let mut off = 0;
        for k in 0..sizes.len() {
            let q = sizes[k];
            b.view_mut((0, m + off), (n, q)).copy_from(&fx[k]);
            d.view_mut((0, m + off), (p, q)).copy_from(&fy[k]);
            c.view_mut((p + off, 0), (q, n)).copy_from(&gx[k]);
            d.view_mut((p + off, 0), (q, m)).copy_from(&gu[k]);
            off += q;
        }
        let p_hat = StateSpace::new(sys.nominal.a.clone(), b, c, d)?;
        Ok(LftForm {
            p_hat,
            block_sizes: sizes,
            nu: m,
            ny: p,
        })
    }

    /// The parameter block Theta = diag(theta_k I_{q_k}) as a static gain.
    pub fn theta_block(&self, theta: &[f64]) -> Result<StateSpace> {
        if theta.len() != self.block_sizes.len() {
            return Err(crate::Error::dimension(
                "theta",
                self.block_sizes.len(),
                theta.len(),
            ));
        }
        let qt: usize = self.block_sizes.iter().sum();
        let mut d = DMatrix::zeros(qt, qt);
        let mut off = 0;
        for (&q, &t) in self.block_sizes.iter().zip(theta) {
            for i in 0..q {
                d[(off + i, off + i)] = t;
            }
            off += q;
        }
        StateSpace::gain(d)
    }

    /// Close the lower loop with Theta: `F_l(P_hat, Theta)`, via the generic LFT of [`ops`].
    pub fn close(&self, theta: &[f64]) -> Result<StateSpace> {
        ops::lft_lower(&self.p_hat, &self.theta_block(theta)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lpv::ParameterBox;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
    }

    fn random_affine(rng: &mut ChaCha8Rng, np: usize, n: usize, m: usize, p: usize) -> AffineSs {
        let names = (0..np).map(|k| format!("theta{k}")).collect();
        let bx = ParameterBox::new(names, vec![-1.0; np], vec![2.0; np]).unwrap();
        let term = |rng: &mut ChaCha8Rng| {
            StateSpace::new(
                random(rng, n, n),
                random(rng, n, m),
                random(rng, p, n),
                random(rng, p, m),
            )
            .unwrap()
        };
        let nominal = term(rng);
        let terms = (0..np).map(|_| term(rng)).collect();
        AffineSs::new(nominal, terms, bx).unwrap()
    }

    /// Compare two systems through their frequency responses at random points; realizations
    /// of F_l keep A unchanged here (D_zz = 0) so the matrices themselves can be compared too.
    fn assert_same(a: &StateSpace, b: &StateSpace, tol: f64) {
        for (x, y) in [(&a.a, &b.a), (&a.b, &b.b), (&a.c, &b.c), (&a.d, &b.d)] {
            assert_eq!(x.shape(), y.shape());
            let scale = x.norm().max(1.0);
            assert!((x - y).norm() <= tol * scale, "{} vs {}", x, y);
        }
    }

    #[test]
    fn lft_equals_affine_one_and_three_parameters() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for np in [1, 3] {
            let sys = random_affine(&mut rng, np, 4, 2, 3);
            let lft = LftForm::from_affine(&sys, 1e-13).unwrap();
            for _ in 0..20 {
                let th: Vec<f64> = (0..np).map(|_| rng.random_range(-1.0..2.0)).collect();
                assert_same(&lft.close(&th).unwrap(), &sys.eval_unchecked(&th), 1e-12);
            }
        }
    }

    #[test]
    fn low_rank_terms_give_small_blocks() {
        // the elastic mode's A_T = [a b; -b a] has rank 2; a rank-one term gives q = 1
        let bx = ParameterBox::single("T", 0.0, 1.0).unwrap();
        let nominal = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, -2.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let mut t = AffineSs::constant(nominal.clone(), bx.clone()).terms[0].clone();
        t.a[(1, 0)] = 0.5;
        let sys = AffineSs::new(nominal, vec![t], bx).unwrap();
        let lft = LftForm::from_affine(&sys, 1e-12).unwrap();
        assert_eq!(lft.block_sizes, vec![1]);
        assert_same(
            &lft.close(&[0.3]).unwrap(),
            &sys.eval_unchecked(&[0.3]),
            1e-12,
        );
    }
}
