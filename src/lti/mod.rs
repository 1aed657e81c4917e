//! Linear time-invariant toolkit over nalgebra.

pub mod balance;
pub mod bounded_real;
pub mod expm;
pub mod hinf;
pub mod linalg;
pub mod lyap;
pub mod modes;
pub mod ops;
pub mod rounding;
pub mod ss;
pub mod tf;

pub use balance::{
    balanced_realization, common_state_scaling, congruence_diag, scale_states, state_scaling,
};
pub use expm::{expm, zoh};
pub use hinf::{hinf_norm, sigma_max_at, sigma_sweep, HinfNorm, HinfStatus, HINF_RTOL};
pub use lyap::{controllability_gramian, lyap, observability_gramian};
pub use modes::{modes, modes_of, Mode};
pub use ops::{
    append, feedback, hstack, lft_lower, lft_upper, parallel, select, series, star,
    static_interconnect, transform, vstack,
};
pub use ss::{CMatrix, StateSpace};
pub use tf::TransferFunction;
