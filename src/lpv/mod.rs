//! LPV layer.
