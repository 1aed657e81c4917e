//! The polytopic (vertex) form of an LPV system: one frozen system per corner of the
//! parameter box, interpolated multilinearly (`S(theta) = sum_j w_j(theta) S_j`, the weights
//! of [`ParameterBox::vertex_weights`]). The one parameter-varying system type of the
//! synthesis (generalized plant, controller), of the robustness study (the scheduled loop)
//! and of the simulation core (which derives its affine-in-T form from it).
//!
//! A generalized plant is a vertex system with a [`Channels`] partition: inputs `[w; u]`,
//! outputs `[z; y]`, with names.

use nalgebra::DMatrix;

use super::{AffineSs, ParameterBox};
use crate::error::{Error, Result};
use crate::lti::StateSpace;

/// The channel partition of a generalized plant: inputs `[w; u]`, outputs `[z; y]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Channels {
    /// Names of the exogenous inputs w.
    pub w: Vec<String>,
    /// Names of the control inputs u.
    pub u: Vec<String>,
    /// Names of the regulated outputs z.
    pub z: Vec<String>,
    /// Names of the measurements y.
    pub y: Vec<String>,
}

impl Channels {
    /// From name lists.
    pub fn new(w: &[&str], u: &[&str], z: &[&str], y: &[&str]) -> Self {
        let own = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        Channels {
            w: own(w),
            u: own(u),
            z: own(z),
            y: own(y),
        }
    }
    /// Number of exogenous inputs.
    pub fn nw(&self) -> usize {
        self.w.len()
    }
    /// Number of control inputs.
    pub fn nu(&self) -> usize {
        self.u.len()
    }
    /// Number of regulated outputs.
    pub fn nz(&self) -> usize {
        self.z.len()
    }
    /// Number of measurements.
    pub fn ny(&self) -> usize {
        self.y.len()
    }
}

/// A polytopic LPV system over a parameter box (module docs). Vertex `j` sits at
/// `parameters.vertices()[j]` (bit `k` of `j` selects the upper bound of parameter `k`).
#[derive(Debug, Clone, PartialEq)]
pub struct VertexSystem {
    /// The parameter box.
    pub parameters: ParameterBox,
    /// The frozen systems, one per corner, all of equal dimensions.
    pub vertices: Vec<StateSpace>,
    /// The `[w; u] -> [z; y]` partition of a generalized plant (`None` for a controller or
    /// any other system).
    pub channels: Option<Channels>,
}

impl VertexSystem {
    /// Build and check: `2^n` vertices of equal dimensions.
    pub fn new(parameters: ParameterBox, vertices: Vec<StateSpace>) -> Result<Self> {
        let nv = 1usize << parameters.len();
        if vertices.len() != nv {
            return Err(Error::dimension("vertex systems", nv, vertices.len()));
        }
        let dims = |s: &StateSpace| (s.nx(), s.nu(), s.ny());
        for (i, s) in vertices.iter().enumerate() {
            s.validate()?;
            if dims(s) != dims(&vertices[0]) {
                return Err(Error::dimension(
                    format!("vertex system {i}"),
                    format!("{:?} (states, inputs, outputs)", dims(&vertices[0])),
                    format!("{:?}", dims(s)),
                ));
            }
        }
        Ok(VertexSystem {
            parameters,
            vertices,
            channels: None,
        })
    }

    /// Attach a channel partition; its sizes must add up to the inputs and outputs.
    pub fn with_channels(mut self, channels: Channels) -> Result<Self> {
        if channels.nw() + channels.nu() != self.nu() {
            return Err(Error::dimension(
                "channels w + u",
                self.nu(),
                channels.nw() + channels.nu(),
            ));
        }
        if channels.nz() + channels.ny() != self.ny() {
            return Err(Error::dimension(
                "channels z + y",
                self.ny(),
                channels.nz() + channels.ny(),
            ));
        }
        self.channels = Some(channels);
        Ok(self)
    }

    /// The vertex form of an affine system (its frozen systems at the box corners; exact,
    /// since an affine map is multilinear).
    pub fn from_affine(sys: &AffineSs) -> Result<Self> {
        let vertices = sys.vertices().into_iter().map(|(_, s)| s).collect();
        Self::new(sys.parameters.clone(), vertices)
    }

    /// Number of states (the controller order for a controller).
    pub fn nx(&self) -> usize {
        self.vertices[0].nx()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.vertices[0].nu()
    }
    /// Number of outputs.
    pub fn ny(&self) -> usize {
        self.vertices[0].ny()
    }
    /// Controller order (= [`VertexSystem::nx`]).
    pub fn order(&self) -> usize {
        self.nx()
    }

    /// The frozen system `S(theta)`; theta outside the box is refused.
    pub fn at(&self, theta: &[f64]) -> Result<StateSpace> {
        let w = self.parameters.vertex_weights(theta)?;
        let s0 = &self.vertices[0];
        let mut a = DMatrix::zeros(s0.nx(), s0.nx());
        let mut b = DMatrix::zeros(s0.nx(), s0.nu());
        let mut c = DMatrix::zeros(s0.ny(), s0.nx());
        let mut d = DMatrix::zeros(s0.ny(), s0.nu());
        for (wi, s) in w.iter().zip(&self.vertices) {
            a += &s.a * *wi;
            b += &s.b * *wi;
            c += &s.c * *wi;
            d += &s.d * *wi;
        }
        StateSpace::new(a, b, c, d)
    }

    /// For one parameter: `S(theta) = S_0 + theta S_1` exactly, as `(S_0, S_1)` (the affine
    /// form the simulation core steps). Refused for any other number of parameters.
    pub fn affine_parts(&self) -> Result<(StateSpace, StateSpace)> {
        if self.parameters.len() != 1 {
            return Err(Error::invalid(
                "vertex system",
                format!(
                    "the affine form needs one parameter, the box has {}",
                    self.parameters.len()
                ),
            ));
        }
        let (lo, hi) = (self.parameters.lower()[0], self.parameters.upper()[0]);
        let span = hi - lo;
        if span.is_nan() || span <= 0.0 {
            return Err(Error::invalid(
                "vertex system",
                format!("degenerate parameter range [{lo}, {hi}]"),
            ));
        }
        let (s_lo, s_hi) = (&self.vertices[0], &self.vertices[1]);
        let slope = |l: &DMatrix<f64>, h: &DMatrix<f64>| (h - l) / span;
        let s1 = StateSpace {
            a: slope(&s_lo.a, &s_hi.a),
            b: slope(&s_lo.b, &s_hi.b),
            c: slope(&s_lo.c, &s_hi.c),
            d: slope(&s_lo.d, &s_hi.d),
        };
        let s0 = StateSpace {
            a: &s_lo.a - &s1.a * lo,
            b: &s_lo.b - &s1.b * lo,
            c: &s_lo.c - &s1.c * lo,
            d: &s_lo.d - &s1.d * lo,
        };
        Ok((s0, s1))
    }

    /// Fastest pole magnitude (rad/s) over the vertices.
    pub fn fastest_pole(&self) -> f64 {
        self.vertices
            .iter()
            .flat_map(|k| k.poles())
            .map(|p| p.norm())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_order(a: f64, b: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_element(1, 1, a),
            DMatrix::from_element(1, 1, b),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn interpolation_affine_parts_and_refusals() {
        let b = ParameterBox::single("T", 0.0, 10.0).unwrap();
        let v = VertexSystem::new(
            b.clone(),
            vec![first_order(-1.0, 2.0), first_order(-3.0, 4.0)],
        )
        .unwrap();
        let s = v.at(&[2.5]).unwrap();
        assert!((s.a[(0, 0)] + 1.5).abs() < 1e-15 && (s.b[(0, 0)] - 2.5).abs() < 1e-15);
        let (s0, s1) = v.affine_parts().unwrap();
        assert!((&s0.a + &s1.a * 2.5 - &s.a).amax() < 1e-15);
        assert!(v.at(&[11.0]).is_err());
        assert!(VertexSystem::new(b.clone(), vec![first_order(-1.0, 1.0)]).is_err());
        let e = v
            .clone()
            .with_channels(Channels::new(&["w"], &["u"], &["z"], &[]))
            .unwrap_err();
        assert!(e.to_string().contains("w + u"), "{e}");
        assert!((v.fastest_pole() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn from_affine_reproduces_the_affine_system() {
        let b = ParameterBox::single("T", 0.0, 10.0).unwrap();
        let aff = AffineSs::new(first_order(-1.0, 1.0), vec![first_order(-0.1, 0.0)], b).unwrap();
        let v = VertexSystem::from_affine(&aff).unwrap();
        for t in [0.0, 3.0, 10.0] {
            let e = (v.at(&[t]).unwrap().a - aff.eval(&[t]).unwrap().a).amax();
            assert!(e < 1e-14, "{e}");
        }
    }
}
