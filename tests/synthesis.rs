//! Integration tests of the LPV synthesis and its certificate on small plants.
#![cfg(feature = "sdp")]

use hyperlpv::lpv::ParameterBox;
use hyperlpv::lti::{hinf_norm, StateSpace};
use hyperlpv::synthesis::{
    certify, closed_loop, synthesize, synthesize_and_certify, CertifyOptions, FrozenPlant,
    GeneralizedPlant, SynthesisMethod, SynthesisOptions,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn single_thread() {
    // SAFETY: every test sets the same value before the first BLAS call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
}

fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(r, c, v)
}

/// The DGKF plant with one state: x' = a x + b1 w1 + b2 u, z = [c1 x; u], y = c2 x + w2.
fn dgkf_plant(a: f64, b1: f64, b2: f64, c1: f64, c2: f64) -> FrozenPlant {
    FrozenPlant {
        a: m(1, 1, &[a]),
        b1: m(1, 2, &[b1, 0.0]),
        b2: m(1, 1, &[b2]),
        c1: m(2, 1, &[c1, 0.0]),
        c2: m(1, 1, &[c2]),
        d11: DMatrix::zeros(2, 2),
        d12: m(2, 1, &[0.0, 1.0]),
        d21: m(1, 2, &[0.0, 1.0]),
        d22: DMatrix::zeros(1, 1),
    }
}

/// Stabilizing nonnegative solution of the scalar Riccati equation q X^2 + 2 a X + c^2 = 0.
fn scalar_are(q: f64, a: f64, c2: f64) -> Option<f64> {
    if q.abs() < 1e-300 {
        return if a < 0.0 { Some(-c2 / (2.0 * a)) } else { None };
    }
    let disc = a * a - q * c2;
    if disc <= 0.0 {
        return None;
    }
    let x = (-a - disc.sqrt()) / q;
    (x >= 0.0).then_some(x)
}

/// Optimal gamma by the two-Riccati (Doyle-Glover-Khargonekar-Francis) conditions, bisection.
fn dgkf_gamma(a: f64, b1: f64, b2: f64, c1: f64, c2: f64) -> f64 {
    let feasible = |g: f64| {
        let x = scalar_are(b1 * b1 / (g * g) - b2 * b2, a, c1 * c1);
        let y = scalar_are(c1 * c1 / (g * g) - c2 * c2, a, b1 * b1);
        matches!((x, y), (Some(x), Some(y)) if x * y < g * g)
    };
    let (mut lo, mut hi) = (1e-6, 1e6);
    assert!(feasible(hi));
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if feasible(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[test]
fn single_vertex_lmi_gamma_matches_two_riccati_formula() {
    single_thread();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..4 {
        let a: f64 = rng.random_range(-2.0..2.0);
        let b1: f64 = rng.random_range(0.5..2.0);
        let b2: f64 = rng.random_range(0.5..2.0);
        let c1: f64 = rng.random_range(0.5..2.0);
        let c2: f64 = rng.random_range(0.5..2.0);
        let exact = dgkf_gamma(a, b1, b2, c1, c2);
        // Two identical vertices (an LPV plant that happens to be constant).
        let p = dgkf_plant(a, b1, b2, c1, c2);
        let gp = GeneralizedPlant::new(
            ParameterBox::unnamed(&[[0.0, 1.0]]).unwrap(),
            vec![p.clone(), p],
        )
        .unwrap();
        let opts = SynthesisOptions {
            disk_radius: None,
            ..SynthesisOptions::default()
        };
        let d = synthesize_and_certify(&gp, &opts, &mut |_| {}).unwrap();
        let g = d.synthesis.gamma_opt;
        // The LMI optimum equals the Riccati optimum (both exact characterizations of the
        // optimal gamma); the computed one is above it by the strictness margin of the LMIs
        // (1e-8) and Clarabel's gap and feasibility tolerances (1e-8). Measured when written:
        // +1.5e-8 .. +4.4e-8 relative on these four plants. Below the optimum only by the
        // feasibility tolerance. (The old 5e-3 had no reason: the synthesis route adds no error
        // beyond the solver's on a 1-state plant.)
        let rel = (g - exact) / exact;
        assert!(
            (-1e-7..=1e-6).contains(&rel),
            "a={a} b1={b1} b2={b2} c1={c1} c2={c2}: LMI {g} vs Riccati {exact} (relative {rel:e})"
        );
        let gc = d.certificate.gamma;
        assert!(
            gc >= exact * (1.0 - 1e-6),
            "certified {gc} below the optimum {exact}"
        );
        assert!(
            gc <= (1.0 + opts.backoff) * g * (1.0 + 1e-3),
            "certified {gc} vs opt {g}"
        );
    }
}

fn random_stable(rng: &mut ChaCha8Rng, n: usize, nu: usize, ny: usize) -> StateSpace {
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let shift = a
        .complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    for i in 0..n {
        a[(i, i)] -= shift + 0.3;
    }
    let b = DMatrix::from_fn(n, nu, |_, _| rng.random_range(-1.0..1.0));
    let c = DMatrix::from_fn(ny, n, |_, _| rng.random_range(-1.0..1.0));
    let d = DMatrix::from_fn(ny, nu, |_, _| rng.random_range(-0.3..0.3));
    StateSpace::new(a, b, c, d).unwrap()
}

fn sweep_lower_bound(sys: &StateSpace) -> f64 {
    (0..4000)
        .map(|k| 10f64.powf(-3.0 + 6.0 * k as f64 / 3999.0))
        .chain(std::iter::once(0.0))
        .map(|w| {
            let g = sys.freq_response(w).unwrap();
            g.singular_values().iter().copied().fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn single_vertex_certificate_equals_hinf_norm() {
    single_thread();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..3 {
        let sys = random_stable(&mut rng, 4, 2, 2);
        let cert = certify(std::slice::from_ref(&sys), &CertifyOptions::default()).unwrap();
        let sweep = sweep_lower_bound(&sys);
        let h = hinf_norm(&sys, 1e-8).unwrap().value;
        assert!(
            cert.gamma >= sweep,
            "certificate {} below sweep {sweep}",
            cert.gamma
        );
        assert!(h >= sweep * (1.0 - 1e-9), "hinf {h} below sweep {sweep}");
        assert!(
            (cert.gamma - h).abs() <= 1e-4 * h,
            "certificate {} vs hinf {h}",
            cert.gamma
        );
        assert!(cert.p_check.passes() && cert.vertex_checks.iter().all(|c| c.passes()));
    }
}

#[test]
fn two_vertex_design_with_disk_is_certified_and_inside_the_disk() {
    single_thread();
    // A lightly damped mode whose frequency moves with the parameter; B2, C2 constant.
    let plant_at = |th: f64| {
        let w = 2.0 + th;
        let mut p = FrozenPlant {
            a: m(2, 2, &[-0.1, w, -w, -0.1]),
            b1: m(2, 2, &[0.0, 0.0, 1.0, 0.0]),
            b2: m(2, 1, &[0.0, 1.0]),
            c1: m(2, 2, &[1.0, 0.0, 0.0, 0.0]),
            c2: m(1, 2, &[1.0, 0.0]),
            d11: DMatrix::zeros(2, 2),
            d12: m(2, 1, &[0.0, 0.3]),
            d21: m(1, 2, &[0.0, 0.1]),
            d22: DMatrix::zeros(1, 1),
        };
        p.c1[(1, 1)] = 0.0;
        p
    };
    let gp = GeneralizedPlant::new(
        ParameterBox::unnamed(&[[0.0, 1.0]]).unwrap(),
        vec![plant_at(0.0), plant_at(1.0)],
    )
    .unwrap();
    let opts = SynthesisOptions {
        disk_radius: Some(50.0),
        ..SynthesisOptions::default()
    };
    let mut lines = Vec::new();
    let d = synthesize_and_certify(&gp, &opts, &mut |l| lines.push(l.to_string())).unwrap();
    let g = d.synthesis.gamma_opt;
    let gc = d.certificate.gamma;
    assert!(
        gc >= g * (1.0 - 1e-6) && gc <= (1.0 + opts.backoff) * g * (1.0 + 1e-3),
        "{g} {gc}"
    );
    // Both vertex controllers came from the explicit formula (docs/synthesis.md §5.1), and
    // the route with the vertex SDPs certifies the same problem to within the 1e-3 the
    // formula may sit above the back-off gamma.
    let explicit = lines
        .iter()
        .filter(|l| l.contains("explicit formula at gamma"))
        .count();
    assert_eq!(explicit, 2, "{lines:#?}");
    let sdp_route = synthesize_and_certify(
        &gp,
        &SynthesisOptions {
            explicit_vertices: false,
            ..opts.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    let gs = sdp_route.certificate.gamma;
    assert!(
        (gc - gs).abs() <= 2e-3 * gs,
        "explicit route {gc} vs vertex-SDP route {gs}"
    );
    // Frozen closed loops at interior points stay below the certificate and inside the disk.
    for k in 0..=10 {
        let th = k as f64 / 10.0;
        let cl = closed_loop(&plant_at(th), &d.synthesis.controller.at(&[th]).unwrap()).unwrap();
        let h = hinf_norm(&cl, 1e-6).unwrap().value;
        assert!(h <= gc * (1.0 + 1e-6), "theta {th}: {h} > {gc}");
        for pz in cl.poles() {
            assert!(
                pz.norm() <= 50.0 * (1.0 + 1e-6),
                "closed-loop pole {pz} outside the disk"
            );
        }
    }
    // gamma minimization alone is also available.
    let s = synthesize(&gp, &opts, &mut |_| {}).unwrap();
    assert!((s.gamma_opt - g).abs() < 1e-9 * g);
}

#[test]
fn projection_and_change_of_variables_agree_without_disk() {
    single_thread();
    let plant_at = |th: f64| FrozenPlant {
        a: m(2, 2, &[-0.2, 2.0 + th, -(2.0 + th), -0.2]),
        b1: m(2, 2, &[0.0, 0.0, 1.0, 0.0]),
        b2: m(2, 1, &[0.0, 1.0]),
        c1: m(2, 2, &[1.0 + 0.5 * th, 0.0, 0.0, 0.0]),
        c2: m(1, 2, &[1.0, 0.0]),
        d11: DMatrix::zeros(2, 2),
        d12: m(2, 1, &[0.0, 0.5]),
        d21: m(1, 2, &[0.0, 0.2]),
        d22: DMatrix::zeros(1, 1),
    };
    let gp = GeneralizedPlant::new(
        ParameterBox::unnamed(&[[0.0, 1.0]]).unwrap(),
        vec![plant_at(0.0), plant_at(1.0)],
    )
    .unwrap();
    let base = SynthesisOptions {
        disk_radius: None,
        ..SynthesisOptions::default()
    };
    let joint = synthesize_and_certify(
        &gp,
        &SynthesisOptions {
            method: SynthesisMethod::Joint,
            ..base.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    let dec = synthesize_and_certify(&gp, &base, &mut |_| {}).unwrap();
    let (gj, gd) = (joint.synthesis.gamma_opt, dec.synthesis.gamma_opt);
    assert!(
        (gj - gd).abs() <= 1e-3 * gj,
        "joint {gj} vs projection {gd}"
    );
    for d in [&joint, &dec] {
        let gc = d.certificate.gamma;
        assert!(
            gc <= (1.0 + base.backoff) * gj * (1.0 + 1e-3),
            "{gc} vs {gj}"
        );
    }
}
