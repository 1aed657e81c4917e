//! FMI 3.0

pub mod types;
