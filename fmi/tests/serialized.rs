//! Serialized FMU states (issue 6, item 6), through the C ABI: truncated (every length),
//! bit-flipped (every bit), wrong-version, wrong-variant, forged (valid checksum, bad
//! content) and foreign blobs are refused by fmi2DeSerializeFMUstate with fmi2Error and a
//! logged reason, no state is created, and the instance is unchanged and goes on. The blob
//! carries a SHA-256 of its content, so every single bit flip is detected. Reads are bounds-
//! checked (safe Rust slices); `valgrind` on this binary confirms nothing is read out of
//! bounds: `target/release/deps/serialized-<hash>`.

mod common;

use std::ffi::c_char;
use std::ptr::null_mut;

use common::*;
use hyperlpv_fmi::fmi2Status::*;
use hyperlpv_fmi::*;
use rand::{Rng, SeedableRng};
use sha2::{Digest, Sha256};

/// An instance in StepComplete after a few steps with a stop time (so every field of the
/// blob is non-trivial), and its serialized current state.
fn stepped(fmu: &Fmu, v: Variant) -> (Inst, Vec<u8>) {
    let i = Inst::new(fmu, v);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(i.c, 0, 0.0, 0.0, fmi2True, 10.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(i.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(i.c), fmi2OK);
        for k in 0..50 {
            let u = [100.0 * k as f64, 0.01];
            assert_eq!(fmi2SetReal(i.c, [0, 1].as_ptr(), 2, u.as_ptr()), fmi2OK);
            assert_eq!(fmi2DoStep(i.c, k as f64 * 1e-3, 1e-3, fmi2True), fmi2OK);
        }
    }
    let blob = serialize_current(i.c).unwrap();
    i.take_log();
    (i, blob)
}

/// Deserialize `bytes` into `inst`: the status, and the state if one was created.
fn deser(inst: &Inst, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
    let mut p: fmi2FMUstate = null_mut();
    // copy into an exactly sized heap buffer, so that valgrind sees any read past its end
    let buf: Box<[u8]> = bytes.to_vec().into_boxed_slice();
    let r = unsafe {
        fmi2DeSerializeFMUstate(inst.c, buf.as_ptr() as *const c_char, buf.len(), &mut p)
    };
    (r, p)
}

/// Refused with fmi2Error, one logged message containing `why`, no state created.
fn assert_refused(inst: &Inst, bytes: &[u8], why: &str, ctx: &str) {
    let (r, p) = deser(inst, bytes);
    assert_eq!(r, fmi2Error, "{ctx}");
    assert!(p.is_null(), "{ctx}: a state was created");
    let log = inst.take_log();
    assert_eq!(log.len(), 1, "{ctx}: {log:?}");
    assert_eq!(log[0].status, fmi2Error);
    assert!(
        log[0].text.starts_with("fmi2DeSerializeFMUstate: ") && log[0].text.contains(why),
        "{ctx}: want '{why}' in {:?}",
        log[0].text
    );
}

/// Re-seal a modified blob: length field and SHA-256 recomputed (a forged blob).
fn reseal(mut body: Vec<u8>) -> Vec<u8> {
    let total = (body.len() + 32) as u64;
    body[12..20].copy_from_slice(&total.to_le_bytes());
    let d = Sha256::digest(&body);
    body.extend_from_slice(&d);
    body
}

fn body(blob: &[u8]) -> Vec<u8> {
    blob[..blob.len() - 32].to_vec()
}

/// Offset of the state code (after magic 8, version 4, length 8, GUID length 4 + GUID).
fn state_at(blob: &[u8]) -> usize {
    24 + u32::from_le_bytes(blob[20..24].try_into().unwrap()) as usize
}

fn still_usable(inst: &Inst, blob: &[u8]) {
    assert_eq!(
        serialize_current(inst.c).unwrap(),
        blob,
        "the instance changed"
    );
    unsafe { assert_eq!(fmi2DoStep(inst.c, 0.05, 1e-3, fmi2True), fmi2OK) };
    // and a good blob still deserializes and restores
    let (r, mut p) = deser(inst, blob);
    assert_eq!(r, fmi2OK);
    unsafe {
        assert_eq!(fmi2SetFMUstate(inst.c, p), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(inst.c, &mut p), fmi2OK);
    }
    assert_eq!(serialize_current(inst.c).unwrap(), blob);
    inst.take_log();
}

#[test]
fn truncated_at_every_length() {
    let fmu = setup("ser-trunc", "");
    for v in [Variant::ClosedLoop, Variant::Controller] {
        let (inst, blob) = stepped(&fmu, v);
        for n in 0..blob.len() {
            let why = if n < 52 { "too short" } else { "length field" };
            assert_refused(&inst, &blob[..n], why, &format!("{v:?} first {n} bytes"));
        }
        // one byte too many as well
        let mut long = blob.clone();
        long.push(0);
        assert_refused(&inst, &long, "length field", "one extra byte");
        still_usable(&inst, &blob);
        eprintln!("{v:?}: {} truncations refused", blob.len() + 1);
    }
}

#[test]
fn every_bit_flip_is_refused() {
    let fmu = setup("ser-flip", "");
    for v in [Variant::ClosedLoop, Variant::Controller] {
        let (inst, blob) = stepped(&fmu, v);
        for bit in 0..blob.len() * 8 {
            let mut bad = blob.clone();
            bad[bit / 8] ^= 1 << (bit % 8);
            let byte = bit / 8;
            let why = match byte {
                0..8 => "magic",
                8..12 => "version",
                12..20 => "length field",
                _ => "checksum",
            };
            assert_refused(&inst, &bad, why, &format!("{v:?} bit {bit}"));
        }
        still_usable(&inst, &blob);
        eprintln!("{v:?}: all {} bit flips refused", blob.len() * 8);
    }
}

#[test]
fn wrong_version_and_forged_content() {
    let fmu = setup("ser-forged", "");
    let (inst, blob) = stepped(&fmu, Variant::ClosedLoop);
    let b = body(&blob);
    let s = state_at(&blob);
    // the unchanged body resealed is the same blob (the forging helper is right)
    assert_eq!(reseal(b.clone()), blob);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "version 2",
            {
                let mut x = b.clone();
                x[8..12].copy_from_slice(&2u32.to_le_bytes());
                x
            },
            "version 2",
        ),
        (
            "version 0",
            {
                let mut x = b.clone();
                x[8..12].copy_from_slice(&0u32.to_le_bytes());
                x
            },
            "version 0",
        ),
        (
            "GUID length past the end",
            {
                let mut x = b.clone();
                x[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
                x
            },
            "truncated",
        ),
        (
            "state code 9",
            {
                let mut x = b.clone();
                x[s] = 9;
                x
            },
            "invalid state code",
        ),
        (
            "state Fatal",
            {
                let mut x = b.clone();
                x[s] = 6;
                x
            },
            "Fatal",
        ),
        (
            "NaN time",
            {
                let mut x = b.clone();
                x[s + 1..s + 9].copy_from_slice(&f64::NAN.to_le_bytes());
                x
            },
            "non-finite",
        ),
        (
            "huge value count",
            {
                let mut x = b.clone();
                x[s + 26..s + 30].copy_from_slice(&(1u32 << 30).to_le_bytes());
                x
            },
            "implausible",
        ),
        (
            "value count past the end",
            {
                let mut x = b.clone();
                x[s + 26..s + 30].copy_from_slice(&1000u32.to_le_bytes());
                x
            },
            "truncated",
        ),
        (
            "temperature out of range",
            {
                let mut x = b.clone();
                x[s + 30..s + 38].copy_from_slice(&6000.0f64.to_le_bytes());
                x
            },
            "out of range",
        ),
        (
            "trailing bytes",
            {
                let mut x = b.clone();
                x.extend_from_slice(&[0; 8]);
                x
            },
            "trailing",
        ),
        (
            "one state fewer",
            {
                // drop the last state value and decrement its count
                let mut x = b.clone();
                x.truncate(x.len() - 8);
                let nv = u32::from_le_bytes(x[s + 26..s + 30].try_into().unwrap()) as usize;
                let at = s + 30 + 8 * nv;
                let nx = u32::from_le_bytes(x[at..at + 4].try_into().unwrap());
                x[at..at + 4].copy_from_slice(&(nx - 1).to_le_bytes());
                x
            },
            "dimensions",
        ),
    ];
    for (what, forged, why) in cases {
        assert_refused(&inst, &reseal(forged), why, what);
    }
    still_usable(&inst, &blob);
}

#[test]
fn wrong_variant_and_foreign_blobs() {
    let fmu = setup("ser-foreign", "");
    let other = setup("ser-foreign-other", " "); // another controller file: other GUIDs
    let (cl, cl_blob) = stepped(&fmu, Variant::ClosedLoop);
    let (k, k_blob) = stepped(&fmu, Variant::Controller);
    let (cl2, cl2_blob) = stepped(&other, Variant::ClosedLoop);
    assert_refused(
        &k,
        &cl_blob,
        "GUID",
        "closed-loop blob into the controller FMU",
    );
    assert_refused(
        &cl,
        &k_blob,
        "GUID",
        "controller blob into the closed-loop FMU",
    );
    assert_refused(&cl, &cl2_blob, "GUID", "blob of another controller file");
    assert_refused(&cl2, &cl_blob, "GUID", "and back");
    // random bytes, with and without the right magic and length field
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
    for n in [0usize, 1, 7, 8, 51, 52, 53, 100, cl_blob.len(), 4096] {
        let mut junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        assert_refused(&cl, &junk, "", &format!("{n} random bytes"));
        if n >= 52 {
            junk[..8].copy_from_slice(b"HLPVSTAT");
            junk[8..12].copy_from_slice(&1u32.to_le_bytes());
            junk[12..20].copy_from_slice(&(n as u64).to_le_bytes());
            assert_refused(
                &cl,
                &junk,
                "checksum",
                &format!("{n} random bytes with a header"),
            );
            // sealed random content: parses or not, but never accepted
            let sealed = reseal(junk[..n - 32].to_vec());
            assert_refused(&cl, &sealed, "", &format!("{n} sealed random bytes"));
        }
    }
    still_usable(&cl, &cl_blob);
    still_usable(&k, &k_blob);
    still_usable(&cl2, &cl2_blob);
}
