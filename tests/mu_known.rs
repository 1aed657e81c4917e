//! Mixed mu bounds on cases with known answers (issue 5 acceptance). Tolerances are stated
//! at each check. `upper` is the verified D-G bound, `lower` the checked power-iteration
//! bound; every case also checks `lower <= mu <= upper`.

use hyperlpv::analysis::{
    mu_lower, mu_sweep_ss, mu_upper, mu_upper_warm, verify_upper, Block, BlockStructure,
    MuLowerOptions, MuSweepOptions, MuUpperOptions,
};
use hyperlpv::lti::{CMatrix, StateSpace};
use nalgebra::{Complex, DMatrix};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type C = Complex<f64>;

fn setup() {
    // SAFETY: every test sets the same value before any solver call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
}

fn cr(rng: &mut ChaCha8Rng) -> C {
    C::new(
        2.0 * rng.random::<f64>() - 1.0,
        2.0 * rng.random::<f64>() - 1.0,
    )
}

fn rand_c(rng: &mut ChaCha8Rng, r: usize, c: usize) -> CMatrix {
    CMatrix::from_fn(r, c, |_, _| cr(rng))
}

fn sigma_max(m: &CMatrix) -> f64 {
    m.clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

/// Both bounds, with the certificate of the upper bound re-checked through the public API and
/// the lower bound's perturbation re-checked here.
fn bounds(s: &BlockStructure, m: &CMatrix) -> (f64, f64) {
    let u = mu_upper(s, m, &MuUpperOptions::default()).unwrap();
    let e = verify_upper(s, m, u.beta, &u.d, &u.g).unwrap();
    assert!(e.passes(), "certificate fails: {e:?}");
    assert!(u.slack() > 0.0 && (u.slack() - e.slack()).abs() <= e.allowance);
    let l = mu_lower(s, m, None, &MuLowerOptions::default()).unwrap();
    if l.value > 0.0 {
        let nd = s.structured_norm(&l.delta, 1e-12).unwrap();
        assert!(
            (nd * l.value - 1.0).abs() < 1e-9,
            "||Delta|| = {nd}, value {}",
            l.value
        );
        let nw = s.cols();
        let smin = (CMatrix::identity(nw, nw) - &l.delta * m)
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert!(smin <= 1e-8 * (1.0 + nd * sigma_max(m)), "sigma_min {smin}");
    }
    assert!(
        l.value <= u.beta * (1.0 + 1e-9),
        "lower {} > upper {}",
        l.value,
        u.beta
    );
    (u.beta, l.value)
}

#[test]
fn full_complex_block_is_sigma_max() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (p, q) in [(3, 3), (2, 4), (4, 1)] {
        let m = rand_c(&mut rng, p, q);
        let s = BlockStructure::new(vec![Block::full(p, q)]).unwrap();
        let (u, l) = bounds(&s, &m);
        let sm = sigma_max(&m);
        // tolerance: 1e-6 relative on both (a single full block needs no iteration)
        assert!((u - sm).abs() <= 1e-6 * sm, "{p}x{q}: upper {u} vs {sm}");
        assert!((l - sm).abs() <= 1e-6 * sm, "{p}x{q}: lower {l} vs {sm}");
    }
}

#[test]
fn repeated_complex_scalar_on_normal_matrix_is_spectral_radius() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let n = 4;
    let q = rand_c(&mut rng, n, n).qr().q();
    let lam: Vec<C> = (0..n).map(|_| cr(&mut rng)).collect();
    let m = &q * CMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam.clone())) * q.adjoint();
    let rho = lam.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let s = BlockStructure::new(vec![Block::complex(n)]).unwrap();
    let (u, l) = bounds(&s, &m);
    // tolerance: 1e-4 relative (upper, iterative), 1e-6 (lower, an eigenvalue)
    assert!((u - rho).abs() <= 1e-4 * rho, "upper {u} vs rho {rho}");
    assert!((l - rho).abs() <= 1e-6 * rho, "lower {l} vs rho {rho}");
}

/// Rank-one mixed mu (Young, "The rank one mixed mu problem and 'Kharitonov-type' analysis",
/// Automatica 30(12), 1994; Chen, Fan & Nett, IEEE TAC 39(5), 1994). For `M = a b*` and scalar
/// blocks, `det(I - Delta M) = 1 - sum_i delta_i c_i` with `c_i = a_i conj(b_i)`. The values
/// `sum delta_i c_i` reachable with `|delta_i| <= alpha` form `alpha K`,
/// `K = sum_R [-1, 1] c_i + disk(r_C)`, `r_C = sum_C |c_i|`; `mu = max{s >= 0 : s in K}`.
/// With the support function of `K` in direction `e^(j theta)`, `x = tan(theta)`:
/// `mu = inf_x sum_R |Re c_i + x Im c_i| + sqrt(1 + x^2) r_C` (convex in `x`).
fn rank_one_mixed_mu(c: &[C], real: &[bool]) -> f64 {
    let rc: f64 = c
        .iter()
        .zip(real)
        .filter(|(_, &r)| !r)
        .map(|(z, _)| z.norm())
        .sum();
    let f = |x: f64| -> f64 {
        c.iter()
            .zip(real)
            .filter(|(_, &r)| r)
            .map(|(z, _)| (z.re + x * z.im).abs())
            .sum::<f64>()
            + (1.0 + x * x).sqrt() * rc
    };
    // f is convex: golden section on a wide bracket, then the breakpoints as candidates.
    let (mut a, mut b) = (-1e4, 1e4);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..400 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        if f(x1) <= f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let mut best = f(0.5 * (a + b));
    for (z, &r) in c.iter().zip(real) {
        if r && z.im != 0.0 {
            best = best.min(f(-z.re / z.im));
        }
    }
    best
}

#[test]
fn rank_one_complex_scalars_sum_of_products() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..5 {
        let n = 4;
        let a = rand_c(&mut rng, n, 1);
        let b = rand_c(&mut rng, n, 1);
        let m = &a * b.adjoint();
        let mu: f64 = (0..n).map(|i| (a[i] * b[i]).norm()).sum();
        let s = BlockStructure::new(vec![Block::complex(1); n]).unwrap();
        let (u, l) = bounds(&s, &m);
        // tolerances: upper 1e-3 relative, lower 1e-6; lower within 5 % of upper
        assert!(
            u >= mu * (1.0 - 1e-6) && u <= mu * (1.0 + 1e-3),
            "upper {u} vs {mu}"
        );
        assert!(
            l <= mu * (1.0 + 1e-9) && l >= mu * (1.0 - 1e-6),
            "lower {l} vs {mu}"
        );
        assert!(u <= 1.05 * l);
    }
}

#[test]
fn rank_one_mixed_real_complex_closed_form() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for case in 0..6 {
        let n = 4;
        let a = rand_c(&mut rng, n, 1);
        let b = rand_c(&mut rng, n, 1);
        let m = &a * b.adjoint();
        let real: Vec<bool> = match case % 3 {
            0 => vec![true, true, false, false],
            1 => vec![true, false, true, false],
            _ => vec![true, true, true, false],
        };
        let blocks: Vec<Block> = real
            .iter()
            .map(|&r| if r { Block::real(1) } else { Block::complex(1) })
            .collect();
        let s = BlockStructure::new(blocks).unwrap();
        let c: Vec<C> = (0..n).map(|i| a[i] * b[i].conj()).collect();
        let mu = rank_one_mixed_mu(&c, &real);
        let (u, l) = bounds(&s, &m);
        // tolerances: the bounds bracket mu (1e-6 slack), and both are within 5 % of mu
        assert!(u >= mu * (1.0 - 1e-6), "case {case}: upper {u} < mu {mu}");
        assert!(l <= mu * (1.0 + 1e-6), "case {case}: lower {l} > mu {mu}");
        assert!(u <= 1.05 * mu, "case {case}: upper {u} vs mu {mu}");
        assert!(l >= mu / 1.05, "case {case}: lower {l} vs mu {mu}");
    }
}

#[test]
fn purely_real_scalar_cases() {
    setup();
    let s = BlockStructure::new(vec![Block::real(1)]).unwrap();
    // 1 x 1 real block: mu = |M| for real M ...
    let (u, l) = bounds(&s, &CMatrix::from_element(1, 1, C::new(-2.5, 0.0)));
    assert!((u - 2.5).abs() < 1e-6 && (l - 2.5).abs() < 1e-9, "{u} {l}");
    // ... and 0 for a non-real M (no real delta solves 1 - delta M = 0).
    let (u, l) = bounds(&s, &CMatrix::from_element(1, 1, C::new(1.0, 1.0)));
    assert_eq!(l, 0.0);
    // tolerance: the upper bound goes to 0 only in the limit G -> infinity; we ask 1 %.
    assert!(u <= 0.01 * 2f64.sqrt(), "upper {u}");

    // 2 x 2 real M with two real scalars: brute force over det(I - diag(d1, d2) M) = 0,
    // 1 - d1 m11 - d2 m22 + d1 d2 det M = 0, i.e. d2 = (1 - d1 m11) / (m22 - d1 det M).
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let s = BlockStructure::new(vec![Block::real(1), Block::real(1)]).unwrap();
    for _ in 0..5 {
        let mr = DMatrix::from_fn(2, 2, |_, _| 2.0 * rng.random::<f64>() - 1.0);
        let m = mr.map(|v| C::new(v, 0.0));
        let det = mr[(0, 0)] * mr[(1, 1)] - mr[(0, 1)] * mr[(1, 0)];
        let mut amin = f64::INFINITY;
        let npts = 400_001;
        for k in 0..npts {
            let d1 = -50.0 + 100.0 * k as f64 / (npts - 1) as f64;
            let den = mr[(1, 1)] - d1 * det;
            if den.abs() < 1e-14 {
                continue;
            }
            let d2 = (1.0 - d1 * mr[(0, 0)]) / den;
            amin = amin.min(d1.abs().max(d2.abs()));
        }
        let mu = if amin.is_finite() { 1.0 / amin } else { 0.0 };
        let (u, l) = bounds(&s, &m);
        // tolerance: grid step 2.5e-4 in delta1 -> 1e-3 relative on the brute-force mu
        assert!(u >= mu * (1.0 - 1e-3), "upper {u} < brute force {mu}");
        assert!(l <= mu * (1.0 + 1e-3), "lower {l} > brute force {mu}");
    }
}

#[test]
fn diagonal_cases_bounds_within_five_percent() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for case in 0..6 {
        let kinds = [case % 2 == 0, true, false, case % 3 == 0];
        let mut diag = Vec::new();
        let mut blocks = Vec::new();
        let mut mu: f64 = 0.0;
        for &real in &kinds {
            let mut z = cr(&mut rng);
            if real && rng.random::<f64>() < 0.5 {
                z.im = 0.0;
            }
            diag.push(z);
            if real {
                blocks.push(Block::real(1));
                if z.im == 0.0 {
                    mu = mu.max(z.re.abs());
                }
            } else {
                blocks.push(Block::complex(1));
                mu = mu.max(z.norm());
            }
        }
        let m = CMatrix::from_diagonal(&nalgebra::DVector::from_vec(diag));
        let s = BlockStructure::new(blocks).unwrap();
        let (u, l) = bounds(&s, &m);
        assert!(u >= mu * (1.0 - 1e-6) && l <= mu * (1.0 + 1e-9));
        // tolerance: 5 % between the bounds (acceptance), and 1e-3 of the exact mu
        assert!(u <= 1.05 * l, "case {case}: upper {u} lower {l}");
        assert!(
            u <= mu * (1.0 + 1e-3) && l >= mu * (1.0 - 1e-6),
            "case {case}: {u} {l} {mu}"
        );
    }
}

fn random_structure(rng: &mut ChaCha8Rng) -> BlockStructure {
    let nb = 1 + (rng.random::<f64>() * 3.0) as usize;
    let blocks: Vec<Block> = (0..nb)
        .map(|_| {
            let k = 1 + (rng.random::<f64>() * 2.0) as usize;
            match (rng.random::<f64>() * 3.0) as usize {
                0 => Block::real(k),
                1 => Block::complex(k),
                _ => Block::full(k, 1 + (rng.random::<f64>() * 2.0) as usize),
            }
        })
        .collect();
    BlockStructure::new(blocks).unwrap()
}

fn random_batch(seed: u64, count: usize) {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let opts = MuUpperOptions {
        rel_tol: 1e-3,
        ..MuUpperOptions::default()
    };
    for i in 0..count {
        let s = random_structure(&mut rng);
        let mut m = rand_c(&mut rng, s.rows(), s.cols());
        if i % 5 == 0 {
            m = m.map(|z| C::new(z.re, 0.0));
        }
        let u = mu_upper(&s, &m, &opts).unwrap();
        assert!(u.lmi_max_eig < -u.lmi_allowance && u.d_min_eig > u.d_allowance);
        let l = mu_lower(&s, &m, None, &MuLowerOptions::default()).unwrap();
        assert!(
            l.value <= u.beta * (1.0 + 1e-9),
            "seed {seed} case {i}: lower {} > upper {} for {:?}",
            l.value,
            u.beta,
            s.blocks()
        );
    }
}

// 1000 random matrices and structures, in four batches so the test harness runs them in
// parallel.
#[test]
fn upper_above_lower_random_batch_1() {
    random_batch(101, 250);
}
#[test]
fn upper_above_lower_random_batch_2() {
    random_batch(102, 250);
}
#[test]
fn upper_above_lower_random_batch_3() {
    random_batch(103, 250);
}
#[test]
fn upper_above_lower_random_batch_4() {
    random_batch(104, 250);
}

#[test]
fn sweep_of_a_state_space_system() {
    setup();
    // Lightly damped mode at 5 rad/s seen by a real and a complex scalar block.
    let a = DMatrix::from_row_slice(2, 2, &[-0.25, 5.0, -5.0, -0.25]);
    let b = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.5, 1.0]);
    let c = DMatrix::from_row_slice(2, 2, &[0.3, 0.1, 0.0, 0.2]);
    let d = DMatrix::zeros(2, 2);
    let sys = StateSpace::new(a, b, c, d).unwrap();
    let s = BlockStructure::new(vec![Block::real(1), Block::complex(1)]).unwrap();
    let grid = hyperlpv::analysis::default_grid();
    assert_eq!(grid.len(), 200);
    let sw = mu_sweep_ss(&s, &sys, &grid, &MuSweepOptions::default()).unwrap();
    assert!(sw.points.len() > 200, "refinement adds points");
    for p in &sw.points {
        assert!(p.lower <= p.upper * (1.0 + 1e-9), "{p:?}");
    }
    // Independent route: mu itself by brute force (mu_real_complex_2x2), at every evaluated
    // point and on a dense grid around the mode.
    let m_at = |w: f64| sys.freq_response(w).unwrap();
    for p in &sw.points {
        let mu = mu_real_complex_2x2(&m_at(p.w));
        assert!(
            p.lower <= mu * (1.0 + 1e-9) && mu <= p.upper * (1.0 + 1e-9),
            "w = {}: lower {} <= mu {mu} <= upper {}",
            p.w,
            p.lower,
            p.upper
        );
    }
    let (wp, up) = sw.upper_peak;
    let dense: Vec<(f64, f64)> = (0..4001)
        .map(|k| {
            let w = 3.0 + 4.0 * k as f64 / 4000.0;
            (w, mu_real_complex_2x2(&m_at(w)))
        })
        .collect();
    let (w_mu, mu_peak) = dense
        .iter()
        .copied()
        .fold((0.0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
    // The sweep's upper peak bounds the true peak of mu: it cannot lie below it by more than
    // the golden-section bracket allows (refine_evals steps; 1e-4 relative is generous for a
    // peak of relative width 0.05) ...
    assert!(
        up >= mu_peak * (1.0 - 1e-4),
        "sweep upper peak {up} at {wp} below the brute-force mu peak {mu_peak} at {w_mu}"
    );
    // ... and it is at the mode: within the dense grid spacing (1e-3 rad/s) plus the
    // half-width of the peak (zeta w = 0.25 rad/s).
    assert!(
        (wp - w_mu).abs() < 0.25,
        "upper peak at {wp}, mu peak at {w_mu}"
    );
    // The lower peak is a valid lower bound of mu at its own frequency (checked above for
    // every point); against the dense grid it may exceed the grid's maximum by the grid error
    // (1e-3 rad/s spacing on a peak of half-width 0.25 rad/s: below 1e-5 relative).
    let (_, lp) = sw.lower_peak;
    assert!(
        lp <= mu_peak * (1.0 + 1e-5),
        "lower peak {lp} > mu peak {mu_peak}"
    );
    eprintln!("mu peak {mu_peak} at {w_mu}; sweep upper {up} at {wp}, lower {lp}");
}

/// mu of a 2 x 2 complex M for Delta = diag(d1 real, d2 complex), by brute force.
/// `det(I - Delta M) = 1 - d1 m11 - d2 m22 + d1 d2 det M = 0` gives, for each real d1,
/// `d2 = (1 - d1 m11) / (m22 - d1 det M)`, so
/// `mu = 1 / min over real d1 of max(|d1|, |d2(d1)|)`. The minimizer has
/// `|d1| <= |d2(0)| = 1 / |m22|`; the search is a dense grid over that interval refined by
/// ternary search on the best bracket (accurate to about 1e-12 relative where max(.) is
/// unimodal on the bracket).
fn mu_real_complex_2x2(m: &CMatrix) -> f64 {
    let (m11, m22) = (m[(0, 0)], m[(1, 1)]);
    let det = m11 * m22 - m[(0, 1)] * m[(1, 0)];
    let cost = |d1: f64| -> f64 {
        let den = m22 - det * d1;
        if den.norm() == 0.0 {
            return f64::INFINITY;
        }
        d1.abs().max(((C::new(1.0, 0.0) - m11 * d1) / den).norm())
    };
    let r = if m22.norm() > 0.0 {
        1.0 / m22.norm()
    } else {
        1e6
    };
    let n = 20000;
    let xs: Vec<f64> = (0..=n)
        .map(|k| -r + 2.0 * r * k as f64 / n as f64)
        .collect();
    let k = (0..xs.len()).fold(0, |b, k| if cost(xs[k]) < cost(xs[b]) { k } else { b });
    let (mut a, mut b) = (xs[k.saturating_sub(1)], xs[(k + 1).min(n)]);
    for _ in 0..100 {
        let (x1, x2) = (a + (b - a) / 3.0, b - (b - a) / 3.0);
        if cost(x1) < cost(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let best = cost(0.5 * (a + b)).min(cost(xs[k]));
    if best.is_finite() && best > 0.0 {
        1.0 / best
    } else {
        0.0
    }
}

#[test]
fn brute_force_mu_matches_known_cases() {
    setup();
    // Diagonal M = diag(a, b): mu = max(|a|, |b|) whatever the block types (d2 alone or d1 alone
    // makes I - Delta M singular) -- but a real d1 only reaches a real m11, so use real m11.
    let m = CMatrix::from_row_slice(
        2,
        2,
        &[
            C::new(0.5, 0.0),
            C::new(0.0, 0.0),
            C::new(0.0, 0.0),
            C::new(0.0, 2.0),
        ],
    );
    assert!((mu_real_complex_2x2(&m) - 2.0).abs() < 1e-12);
    // A purely imaginary m11 with m22 = 0 and no coupling: a real d1 never makes 1 - d1 m11
    // vanish, so mu = 0.
    let m = CMatrix::from_row_slice(
        2,
        2,
        &[
            C::new(0.0, 1.0),
            C::new(0.0, 0.0),
            C::new(0.0, 0.0),
            C::new(0.0, 0.0),
        ],
    );
    assert_eq!(mu_real_complex_2x2(&m), 0.0);
    // Against the bounds on random matrices: lower <= mu <= upper.
    let s = BlockStructure::new(vec![Block::real(1), Block::complex(1)]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let m = rand_c(&mut rng, 2, 2);
        let (u, l) = bounds(&s, &m);
        let mu = mu_real_complex_2x2(&m);
        assert!(
            l <= mu * (1.0 + 1e-9) && mu <= u * (1.0 + 1e-9),
            "{l} <= {mu} <= {u}"
        );
    }
}

#[test]
fn bad_input_is_refused_with_named_fields() {
    let e = BlockStructure::new(vec![Block::complex(0)]).unwrap_err();
    assert!(e.to_string().contains("block 0"), "{e}");
    let s = BlockStructure::new(vec![Block::full(2, 3)]).unwrap();
    let e = mu_upper(&s, &CMatrix::zeros(3, 2), &MuUpperOptions::default()).unwrap_err();
    assert!(e.to_string().contains("M"), "{e}");
    let mut m = CMatrix::zeros(2, 3);
    m[(1, 2)] = C::new(f64::NAN, 0.0);
    let e = mu_lower(&s, &m, None, &MuLowerOptions::default()).unwrap_err();
    assert!(e.to_string().contains("non-finite"), "{e}");
    // the zero matrix has mu = 0; a strict certificate (-beta^2 D below minus the rounding
    // allowance) needs beta > 0, and the verifier's smallest step raises beta^2 from 0 by
    // 2e-15 lambda_min(D), so beta = 4.5e-8
    let u = mu_upper(&s, &CMatrix::zeros(2, 3), &MuUpperOptions::default()).unwrap();
    assert!(u.beta <= 1e-7 && u.slack() > 0.0, "{}", u.beta);
}

/// The lower-bound stop of the upper bound: with mixed blocks (where the D-G iteration takes
/// several SDP steps), passing the checked lower bound ends the iteration once beta is within
/// gap_tol of it, with no more steps than without it, and a verified beta that still agrees
/// with the full iteration to gap_tol. A "lower bound" above mu only stops the iteration
/// early: the returned beta is still verified (so still a valid upper bound).
#[test]
fn lower_bound_stop_keeps_the_bound_within_gap_tol() {
    setup();
    let s =
        BlockStructure::new(vec![Block::real(2), Block::complex(1), Block::full(2, 2)]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let opts = MuUpperOptions::default();
    let mut stopped_early = 0;
    for _ in 0..20 {
        let m = rand_c(&mut rng, s.rows(), s.cols());
        let full = mu_upper(&s, &m, &opts).unwrap();
        let l = mu_lower(&s, &m, None, &MuLowerOptions::default()).unwrap();
        let with = mu_upper_warm(&s, &m, None, Some(l.value), &opts).unwrap();
        assert!(verify_upper(&s, &m, with.beta, &with.d, &with.g)
            .unwrap()
            .passes());
        assert!(with.beta >= l.value * (1.0 - 1e-12));
        assert!(with.sdp_solves <= full.sdp_solves);
        if with.sdp_solves < full.sdp_solves {
            stopped_early += 1;
            assert!(with.beta <= l.value * (1.0 + opts.gap_tol) * (1.0 + 1e-12));
        }
        // Both are within gap_tol (plus the full iteration's own rel_tol) of each other.
        assert!(
            (with.beta - full.beta).abs() <= (opts.gap_tol + 10.0 * opts.rel_tol) * full.beta,
            "{} vs {}",
            with.beta,
            full.beta
        );
        // A wrong (too high) lower bound: immediate stop, still a verified upper bound.
        let wrong = mu_upper_warm(&s, &m, None, Some(10.0 * full.beta), &opts).unwrap();
        assert_eq!(wrong.sdp_solves, 0);
        assert!(verify_upper(&s, &m, wrong.beta, &wrong.d, &wrong.g)
            .unwrap()
            .passes());
        assert!(wrong.beta >= full.beta * (1.0 - 1e-9));
    }
    assert!(stopped_early > 0, "the stop never triggered");
}

/// The verifier refuses what cannot be a certificate: a beta below a known mu (whatever the
/// scalings), a D without the block structure, and a G on a complex block.
#[test]
fn verifier_rejects_a_beta_below_mu_and_unstructured_scalings() {
    setup();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // one full complex block: mu = sigma_max exactly
    let s = BlockStructure::new(vec![Block::full(3, 3)]).unwrap();
    let m = rand_c(&mut rng, 3, 3);
    let mu = sigma_max(&m);
    let u = mu_upper(&s, &m, &MuUpperOptions::default()).unwrap();
    assert!(verify_upper(&s, &m, u.beta, &u.d, &u.g).unwrap().passes());
    for beta in [0.999 * mu, 0.9 * mu] {
        for (d, g) in [
            (u.d.clone(), u.g.clone()),
            (CMatrix::identity(3, 3), CMatrix::zeros(3, 3)),
        ] {
            let c = verify_upper(&s, &m, beta, &d, &g).unwrap();
            assert!(!c.passes(), "beta {beta} < mu {mu} accepted: {c:?}");
        }
    }
    // two scalar complex blocks: D must be diagonal; a full block: D must be d I
    let s2 = BlockStructure::new(vec![Block::complex(1), Block::complex(1)]).unwrap();
    let m2 = rand_c(&mut rng, 2, 2);
    let mut d = CMatrix::identity(2, 2);
    d[(0, 1)] = Complex::new(0.1, 0.0);
    d[(1, 0)] = Complex::new(0.1, 0.0);
    let e = verify_upper(&s2, &m2, 10.0, &d, &CMatrix::zeros(2, 2)).unwrap_err();
    assert!(e.to_string().contains("off the block diagonal"), "{e}");
    let mut d = CMatrix::identity(3, 3);
    d[(2, 2)] = Complex::new(2.0, 0.0);
    let e = verify_upper(&s, &m, 10.0 * mu, &d, &CMatrix::zeros(3, 3)).unwrap_err();
    assert!(e.to_string().contains("d I"), "{e}");
    // G on a complex block
    let s3 = BlockStructure::new(vec![Block::real(1), Block::complex(1)]).unwrap();
    let m3 = rand_c(&mut rng, 2, 2);
    let mut g = CMatrix::zeros(2, 2);
    g[(1, 1)] = Complex::new(0.1, 0.0);
    let e = verify_upper(&s3, &m3, 10.0, &CMatrix::identity(2, 2), &g).unwrap_err();
    assert!(e.to_string().contains("G must vanish"), "{e}");
    // the same G on the real block is allowed
    let mut g = CMatrix::zeros(2, 2);
    g[(0, 0)] = Complex::new(0.1, 0.0);
    assert!(verify_upper(&s3, &m3, 10.0, &CMatrix::identity(2, 2), &g).is_ok());
}
