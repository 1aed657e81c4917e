//! Matrix exponential and zero-order-hold discretization.
//!
//! `expm` is the scaling-and-squaring algorithm with diagonal Pade approximants of degree
//! 3, 5, 7, 9 or 13 chosen from the 1-norm (Higham, "The scaling and squaring method for
//! the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005, Alg. 2.3):
//! `r_m(A) = (V - U)^-1 (V + U)`, `exp(A) = r_13(A / 2^s)^(2^s)`.

use nalgebra::DMatrix;

use super::ss::{shape, StateSpace};
use crate::error::{check_finite, Error, Result};

/// Pade degrees and their backward-error thresholds theta_m (Higham 2005, Table 2.3).
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

fn pade_coeffs(m: usize) -> &'static [f64] {
    match m {
        3 => &[120.0, 60.0, 12.0, 1.0],
        5 => &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
        7 => &[
            17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
        ],
        9 => &[
            17643225600.0,
            8821612800.0,
            2075673600.0,
            302702400.0,
            30270240.0,
            2162160.0,
            110880.0,
            3960.0,
            90.0,
            1.0,
        ],
        _ => &[
            64764752532480000.0,
            32382376266240000.0,
            7771770303897600.0,
            1187353796428800.0,
            129060195264000.0,
            10559470521600.0,
            670442572800.0,
            33522128640.0,
            1323241920.0,
            40840800.0,
            960960.0,
            16380.0,
            182.0,
            1.0,
        ],
    }
}

fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Matrix exponential `exp(A)` of a square finite matrix (Higham 2005).
/// Fails if the result overflows.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(Error::dimension("A", format!("{n}x{n}"), shape(a)));
    }
    check_finite("A", a)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let nrm = norm1(a);
    let a2 = a * a;
    let (u, v, s) = if let Some(&(m, _)) = THETA[..4].iter().find(|(_, th)| nrm <= *th) {
        let b = pade_coeffs(m);
        // U = A sum_{k odd} b_k A^(k-1), V = sum_{k even} b_k A^k, using powers of A^2.
        let mut pow = eye.clone();
        let mut uo = &eye * b[1];
        let mut ve = &eye * b[0];
        for k in 1..=m / 2 {
            pow = &pow * &a2;
            ve += &pow * b[2 * k];
            uo += &pow * b[2 * k + 1];
        }
        (a * uo, ve, 0)
    } else {
        let theta13 = THETA[4].1;
        let s = ((nrm / theta13).log2().ceil()).max(0.0) as i32;
        let sc = 2f64.powi(-s);
        let a1 = a * sc;
        let a2 = &a2 * (sc * sc);
        let a4 = &a2 * &a2;
        let a6 = &a4 * &a2;
        let b = pade_coeffs(13);
        let u_in = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9])
            + &a6 * b[7]
            + &a4 * b[5]
            + &a2 * b[3]
            + &eye * b[1];
        let u = &a1 * u_in;
        let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8])
            + &a6 * b[6]
            + &a4 * b[4]
            + &a2 * b[2]
            + &eye * b[0];
        (u, v, s)
    };
    let mut r = (&v - &u)
        .lu()
        .solve(&(&v + &u))
        .ok_or_else(|| Error::numerical("expm", "Pade denominator V - U singular"))?;
    for _ in 0..s {
        r = &r * &r;
    }
    if r.iter().any(|x| !x.is_finite()) {
        return Err(Error::numerical(
            "expm",
            "overflow: exp(A) is not representable",
        ));
    }
    Ok(r)
}

/// Zero-order-hold discretization with step `dt`: `x[k+1] = Ad x[k] + Bd u[k]`,
/// `Ad = exp(A dt)`, `Bd = int_0^dt exp(A t) dt B`, both read off
/// `exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]` (Van Loan 1978).
pub fn zoh(sys: &StateSpace, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            format!("{dt} (need a finite step > 0)"),
        ));
    }
    sys.validate()?;
    let (n, m) = (sys.nx(), sys.nu());
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * dt));
    big.view_mut((0, n), (n, m)).copy_from(&(&sys.b * dt));
    let e = expm(&big)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn diagonalizable_against_eigendecomposition() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for &(n, spread) in &[(3usize, 0.005), (5, 0.1), (6, 0.5), (8, 1.5), (10, 6.0)] {
            let v = DMatrix::identity(n, n)
                + DMatrix::from_fn(n, n, |_, _| rng.random_range(-0.2..0.2));
            let vi = v.clone().try_inverse().unwrap();
            let lam: Vec<f64> = (0..n)
                .map(|_| rng.random_range(-spread..spread * 0.3))
                .collect();
            let a = &v * DMatrix::from_fn(n, n, |i, j| if i == j { lam[i] } else { 0.0 }) * &vi;
            let e =
                &v * DMatrix::from_fn(n, n, |i, j| if i == j { lam[i].exp() } else { 0.0 }) * &vi;
            let r = rel(&expm(&a).unwrap(), &e);
            eprintln!("expm eig route n={n}: {r:.2e}");
            assert!(r < 1e-12, "n={n} spread={spread}: {r:.2e}");
        }
    }

    #[test]
    fn closed_forms() {
        // [[a, b], [0, c]] -> [[e^a, b (e^a - e^c)/(a - c)], [0, e^c]].
        for &(a, b, c) in &[(-1.0, 3.0, 0.5), (-20.0, 100.0, -0.03), (1e-3, 1e-3, -2e-3)] {
            let m = DMatrix::from_row_slice(2, 2, &[a, b, 0.0, c]);
            let ex = DMatrix::from_row_slice(
                2,
                2,
                &[
                    f64::exp(a),
                    b * (f64::exp(a) - f64::exp(c)) / (a - c),
                    0.0,
                    f64::exp(c),
                ],
            );
            let r = rel(&expm(&m).unwrap(), &ex);
            eprintln!("expm triangular: {r:.2e}");
            assert!(r < 1e-12, "({a},{b},{c}): {r:.2e}");
        }
        // Rotation-dilation [[s, -w], [w, s]] -> e^s [[cos w, -sin w], [sin w, cos w]].
        for &(s, w) in &[(-0.4726f64, 17.6449f64), (0.1, 0.2), (-3.0, 100.0)] {
            let m = DMatrix::from_row_slice(2, 2, &[s, -w, w, s]);
            let (co, si) = (w.cos() * s.exp(), w.sin() * s.exp());
            let ex = DMatrix::from_row_slice(2, 2, &[co, -si, si, co]);
            let r = rel(&expm(&m).unwrap(), &ex);
            eprintln!("expm rotation: {r:.2e}");
            assert!(r < 1e-12, "rotation ({s},{w}): {r:.2e}");
        }
        assert_eq!(
            expm(&DMatrix::zeros(3, 3)).unwrap(),
            DMatrix::identity(3, 3)
        );
        assert!(expm(&DMatrix::zeros(2, 3)).is_err());
        assert!(expm(&DMatrix::from_element(1, 1, 1e6)).is_err());
    }

    #[test]
    fn zoh_against_formulas() {
        // Scalar: Ad = e^(-a dt), Bd = b (1 - e^(-a dt)) / a.
        let (a, b, dt) = (3.0, 2.0, 0.05);
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, -a),
            DMatrix::from_element(1, 1, b),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let (ad, bd) = zoh(&sys, dt).unwrap();
        assert!((ad[(0, 0)] - (-a * dt).exp()).abs() < 1e-15);
        assert!((bd[(0, 0)] - b * (1.0 - (-a * dt).exp()) / a).abs() < 1e-15);
        // Invertible A: Bd = A^-1 (Ad - I) B.
        let a2 = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 0.3, -4.0]);
        let b2 = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.5, 1.0, -1.0, 2.0]);
        let sys = StateSpace::new(
            a2.clone(),
            b2.clone(),
            DMatrix::zeros(1, 3),
            DMatrix::zeros(1, 2),
        )
        .unwrap();
        let (ad, bd) = zoh(&sys, 0.01).unwrap();
        assert!(rel(&ad, &expm(&(&a2 * 0.01)).unwrap()) < 1e-14);
        let bd_ref = a2.clone().try_inverse().unwrap() * (&ad - DMatrix::identity(3, 3)) * &b2;
        assert!(rel(&bd, &bd_ref) < 1e-12, "{:.2e}", rel(&bd, &bd_ref));
        assert!(zoh(&sys, 0.0).is_err() && zoh(&sys, f64::NAN).is_err());
    }
}
