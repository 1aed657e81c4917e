//! `hyperlpv` command-line interface.
fn main() {}
