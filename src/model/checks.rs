//! The value rules of a design, shared by the design TOML (`design::config`) and the
//! controller file's `design` block (`controller::Design::validate`), so that a value refused
//! in one is refused in the other with the same words (docs/controller-file.md §4).

use crate::error::{Error, Result};
use crate::lti::tf::TransferFunction;

/// An uncertainty level or back-off: finite and >= 0 (docs/model.md §6).
pub fn nonneg(key: &str, v: f64) -> Result<f64> {
    if !v.is_finite() || v < 0.0 {
        return Err(Error::invalid(
            key,
            format!("must be finite and >= 0, got {v}"),
        ));
    }
    Ok(v)
}

/// A weight, radius or bound: finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<f64> {
    if !v.is_finite() || v <= 0.0 {
        return Err(Error::invalid(
            key,
            format!("must be finite and > 0, got {v}"),
        ));
    }
    Ok(v)
}

/// A weighting function: a proper transfer function with every pole in the open left half
/// plane ("weights must be stable", docs/model.md §8), naming `key`.
pub fn stable_weight(key: &str, tf: &TransferFunction) -> Result<()> {
    let ss = tf.to_ss().map_err(|e| Error::invalid(key, e.to_string()))?;
    if let Some(p) = ss.poles().iter().find(|p| p.re >= 0.0) {
        return Err(Error::invalid(
            key,
            format!("weights must be stable, got a pole at {p}"),
        ));
    }
    Ok(())
}

/// A weight stored as (numerator, denominator) coefficients, highest power first (the
/// controller file's form): finite, proper and stable.
pub fn stable_weight_polynomials(key: &str, num: &[f64], den: &[f64]) -> Result<()> {
    let tf = TransferFunction::new(num.to_vec(), den.to_vec())
        .map_err(|e| Error::invalid(key, e.to_string()))?;
    stable_weight(key, &tf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_weights_and_their_refusals() {
        assert_eq!(nonneg("a", 0.0).unwrap(), 0.0);
        assert!(nonneg("a", -0.2).unwrap_err().to_string().contains(">= 0"));
        assert!(nonneg("a", f64::NAN).is_err());
        assert!(positive("b", 0.0).unwrap_err().to_string().contains("> 0"));
        assert!(positive("b", f64::INFINITY).is_err());
        // (s + 100)(s + 0.01) / (s + 1)^2: stable
        stable_weight_polynomials("w", &[1.0, 100.01, 1.0], &[1.0, 2.0, 1.0]).unwrap();
        // a pole at s = +1
        let e = stable_weight_polynomials("w", &[1.0], &[1.0, -1.0]).unwrap_err();
        assert!(e.to_string().contains("weights must be stable"), "{e}");
        // improper, non-finite
        assert!(stable_weight_polynomials("w", &[1.0, 0.0], &[1.0]).is_err());
        assert!(stable_weight_polynomials("w", &[f64::NAN], &[1.0, 1.0]).is_err());
    }
}
