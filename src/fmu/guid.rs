//! The GUID of an FMU: a hash of the canonical text of its variable table and of the
//! controller bytes, so that the table, the modelDescription.xml and the controller in
//! `resources/` can never disagree (`fmi2Instantiate` recomputes it).

use sha2::{Digest, Sha256};

use super::model::ModelInfo;
use super::variables::INTERFACE_VERSION;

/// Shortest round-trip representation of a double, as xs:double wants it.
pub fn fmt_f(v: f64) -> String {
    let s = format!("{v:?}");
    s.replace("inf", "INF")
}

/// Canonical text of a model's variable table (what the GUID hashes).
pub fn canonical_table(model: &ModelInfo) -> String {
    let mut s = format!(
        "hyperlpv FMU interface {INTERFACE_VERSION} {}\n",
        model.model_identifier
    );
    let o = |v: Option<f64>| v.map_or("-".to_string(), fmt_f);
    for v in model.variables {
        s.push_str(&format!(
            "{}|{}|{:?}|{:?}|{:?}|{}|{}|{}|{}|{}|{}\n",
            v.name,
            v.vr,
            v.ty,
            v.causality,
            v.variability,
            v.declared_type.unwrap_or("-"),
            v.unit.unwrap_or("-"),
            o(v.start),
            o(v.min),
            o(v.max),
            v.depends_on.join(",")
        ));
    }
    s
}

/// SHA-256 of bytes, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The GUID: SHA-256 of the canonical variable table and the controller bytes' SHA-256,
/// formatted as `{8-4-4-4-12}` from its first 16 bytes.
pub fn guid(model: &ModelInfo, controller_bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(canonical_table(model).as_bytes());
    h.update(b"controller sha256 ");
    h.update(sha256_hex(controller_bytes).as_bytes());
    let d = h.finalize();
    let x: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::models::{closed_loop, controller};

    #[test]
    fn guid_depends_on_controller_and_model() {
        let g1 = guid(&closed_loop::INFO, b"{}");
        assert_eq!(g1.len(), 38);
        assert_ne!(g1, guid(&closed_loop::INFO, b"{ }"));
        assert_ne!(g1, guid(&controller::INFO, b"{}"));
        assert_eq!(g1, guid(&closed_loop::INFO, b"{}"));
    }

    #[test]
    fn guid_definition_unchanged() {
        // pinned values of the definition (interface version 2: the Enumeration Scheduling and the
        // unit of mode_damping changed the table, issue 14)
        assert_eq!(
            guid(&closed_loop::INFO, b"{}"),
            "{ff717469-c565-8b4c-8930-3a8b6233e2ef}"
        );
        assert_eq!(
            guid(&controller::INFO, b"{}"),
            "{e9c756fb-87ef-ed1e-a000-0de501a43fa1}"
        );
    }
}
