//! Hypersonic model.
