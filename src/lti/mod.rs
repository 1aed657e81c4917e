//! Linear time-invariant toolkit over nalgebra.

pub mod ss;

pub use ss::{CMatrix, StateSpace};
