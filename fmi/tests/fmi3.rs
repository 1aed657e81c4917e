//! The FMI 3.0 boundary through the C ABI (issue 14, item 2): the misuse matrix extended to
//! the FMI 3 states, with the expected outcome from the FMI 3.0 co-simulation state machine
//! written out here independently of `hyperlpv_fmi::fsm` (standard section 4.2, without event
//! mode, clocks or configuration mode; after fmi3Error "fmi3GetFMUState must not be called",
//! section 2.2.3), NULL pointers, nValues, NaN and out-of-range inputs, the Int64 access of
//! the Enumeration, corrupted serialized states, the refused interface types and
//! capabilities, and the independent variable `time`.
//!
//! Reachable states: Instantiated; InitializationMode (+ fmi3EnterInitializationMode);
//! StepMode (+ fmi3ExitInitializationMode + one fmi3DoStep(0, 1e-3)); Terminated (+
//! fmi3Terminate); Error (StepMode + fmi3DoStep(1e-3, 1e300): the step map overflows, a failure
//! of the computation). A refused request changes nothing (docs/fmu.md §4): the test reads the
//! state back through fmi3GetFMUState + fmi3SerializeFMUState (not in Error, where that is
//! refused; there, the state is checked by what is still refused and what is accepted).

mod common;

use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use common::{setup, Fmu, Variant};
use hyperlpv::fmu::variables::TIME_VR;
use hyperlpv_fmi::fmi3::cosim::*;
use hyperlpv_fmi::fmi3::lifecycle::*;
use hyperlpv_fmi::fmi3::refused::*;
use hyperlpv_fmi::fmi3::state::*;
use hyperlpv_fmi::fmi3::types::fmi3Status::{self, *};
use hyperlpv_fmi::fmi3::types::*;
use hyperlpv_fmi::fmi3::variables::*;

type Log = Mutex<Vec<(fmi3Status, String, String)>>;

unsafe extern "C" fn capture(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let log = &*(env as *const Log);
    let s = |p: *const c_char| CStr::from_ptr(p).to_string_lossy().into_owned();
    log.lock().unwrap().push((status, s(category), s(message)));
}

struct Inst {
    c: fmi3Instance,
    log: Box<Log>,
}

impl Inst {
    fn try_new(f: &Fmu, v: Variant, token: &CString, logging: bool) -> Result<Inst, Box<Log>> {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let name = CString::new("fmi3").unwrap();
        let path = CString::new(format!("{}/", f.dir.join("resources").display())).unwrap();
        let _ = v;
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                logging,
                false,
                false,
                null(),
                0,
                &*log as *const Log as *mut c_void,
                Some(capture),
                None,
            )
        };
        if c.is_null() {
            Err(log)
        } else {
            Ok(Inst { c, log })
        }
    }
    fn new(f: &Fmu, v: Variant) -> Inst {
        Self::try_new(f, v, f.guid(v), false)
            .map_err(|_| ())
            .unwrap()
    }
    fn take_log(&self) -> Vec<(fmi3Status, String, String)> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
}

const STATES: [St; 5] = [
    St::Instantiated,
    St::InitializationMode,
    St::StepMode,
    St::Terminated,
    St::Error,
];

/// The calls of the matrix (those whose admissibility depends on the state).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum F {
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    DoStep,
    GetFloat64,
    SetFloat64,
    GetInt64,
    SetInt64,
    GetBoolean,
    SetBoolean,
    GetFMUState,
    SetFMUState,
    SerializedFMUStateSize,
    SetDebugLogging,
    Reset,
}

const ALL_F: [F; 15] = [
    F::EnterInitializationMode,
    F::ExitInitializationMode,
    F::Terminate,
    F::DoStep,
    F::GetFloat64,
    F::SetFloat64,
    F::GetInt64,
    F::SetInt64,
    F::GetBoolean,
    F::SetBoolean,
    F::GetFMUState,
    F::SetFMUState,
    F::SerializedFMUStateSize,
    F::SetDebugLogging,
    F::Reset,
];

/// FMI 3.0 co-simulation (no event mode): the states in which the importer may call `f`.
/// Set in StepMode: inputs only (the test sets the input `temperature` there, the fixed
/// parameter `scheduling` in the other states).
fn standard_allows(f: F, s: St) -> bool {
    use St::*;
    let states: &[St] = match f {
        F::EnterInitializationMode => &[Instantiated],
        F::ExitInitializationMode => &[InitializationMode],
        F::Terminate | F::DoStep => &[StepMode],
        F::GetFloat64 | F::GetInt64 | F::GetBoolean => &[InitializationMode, StepMode, Terminated],
        F::SetFloat64 | F::SetInt64 | F::SetBoolean => {
            &[Instantiated, InitializationMode, StepMode]
        }
        F::GetFMUState => &[Instantiated, InitializationMode, StepMode, Terminated],
        F::SetFMUState | F::SerializedFMUStateSize | F::SetDebugLogging | F::Reset => &[
            Instantiated,
            InitializationMode,
            StepMode,
            Terminated,
            Error,
        ],
    };
    states.contains(&s)
}

const T_IN: u32 = 0; // temperature (both FMUs)
const OUT: u32 = 10; // an output (both FMUs)
const SCHED: u32 = 100; // the Enumeration parameter
const ENABLED: u32 = 200; // the Boolean parameter (closed loop only)

fn drive(i: &Inst, s: St) {
    unsafe {
        if s == St::Instantiated {
            return;
        }
        assert_eq!(
            fmi3EnterInitializationMode(i.c, false, 0.0, 0.0, false, 0.0),
            fmi3OK
        );
        if s == St::InitializationMode {
            return;
        }
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
        let mut out = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(i.c, 0.0, 1e-3, false, &mut out.0, &mut out.1, &mut out.2, &mut out.3),
            fmi3OK
        );
        assert_eq!(out, (false, false, false, 1e-3));
        match s {
            St::Terminated => assert_eq!(fmi3Terminate(i.c), fmi3OK),
            St::Error => {
                assert_eq!(
                    fmi3DoStep(
                        i.c, 1e-3, 1e300, false, &mut out.0, &mut out.1, &mut out.2, &mut out.3
                    ),
                    fmi3Error
                );
                assert_eq!(out.3, 1e-3, "lastSuccessfulTime after a failed step");
            }
            _ => {}
        }
    }
}

/// The state code in a serialized state (layout in fmi/src/snapshot.rs), or None when the
/// FMU refuses to save (the Error state).
fn state_code(c: fmi3Instance) -> Option<u8> {
    let b = serialize_current(c)?;
    let glen = u32::from_le_bytes(b[20..24].try_into().unwrap()) as usize;
    Some(b[24 + glen])
}

fn serialize_current(c: fmi3Instance) -> Option<Vec<u8>> {
    unsafe {
        let mut s: fmi3FMUState = null_mut();
        if fmi3GetFMUState(c, &mut s) != fmi3OK {
            return None;
        }
        let mut size = 0usize;
        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut size), fmi3OK);
        let mut buf = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(c, s, buf.as_mut_ptr(), size), fmi3OK);
        assert_eq!(fmi3FreeFMUState(c, &mut s), fmi3OK);
        assert!(s.is_null());
        Some(buf)
    }
}

fn code_of(s: St) -> u8 {
    match s {
        St::Instantiated => 0,
        St::InitializationMode => 1,
        St::StepMode => 2,
        St::Terminated => 4,
        St::Error => 5,
    }
}

/// Call `f` validly (right arguments) on `i`.
fn call(i: &Inst, f: F, v: Variant, saved: fmi3FMUState) -> fmi3Status {
    unsafe {
        let c = i.c;
        let mut x = [0.0f64];
        let mut n = [0i64];
        let mut b = [false];
        match f {
            F::EnterInitializationMode => {
                fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0)
            }
            F::ExitInitializationMode => fmi3ExitInitializationMode(c),
            F::Terminate => fmi3Terminate(c),
            F::DoStep => {
                let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
                fmi3DoStep(c, 1e-3, 1e-3, false, &mut e, &mut t, &mut r, &mut l)
            }
            F::GetFloat64 => fmi3GetFloat64(c, &OUT, 1, x.as_mut_ptr(), 1),
            F::SetFloat64 => fmi3SetFloat64(c, &T_IN, 1, [100.0].as_ptr(), 1),
            F::GetInt64 => fmi3GetInt64(c, &SCHED, 1, n.as_mut_ptr(), 1),
            F::SetInt64 => fmi3SetInt64(c, &SCHED, 1, [0i64].as_ptr(), 1),
            F::GetBoolean => {
                if v == Variant::ClosedLoop {
                    fmi3GetBoolean(c, &ENABLED, 1, b.as_mut_ptr(), 1)
                } else {
                    fmi3GetBoolean(c, null(), 0, b.as_mut_ptr(), 0)
                }
            }
            F::SetBoolean => {
                if v == Variant::ClosedLoop {
                    fmi3SetBoolean(c, &ENABLED, 1, [true].as_ptr(), 1)
                } else {
                    fmi3SetBoolean(c, null(), 0, [true].as_ptr(), 0)
                }
            }
            F::GetFMUState => {
                let mut s: fmi3FMUState = null_mut();
                let st = fmi3GetFMUState(c, &mut s);
                if !s.is_null() {
                    assert_eq!(fmi3FreeFMUState(c, &mut s), fmi3OK);
                }
                st
            }
            F::SetFMUState => fmi3SetFMUState(c, saved),
            F::SerializedFMUStateSize => {
                let mut size = 0usize;
                fmi3SerializedFMUStateSize(c, saved, &mut size)
            }
            F::SetDebugLogging => fmi3SetDebugLogging(c, false, 0, null()),
            F::Reset => fmi3Reset(c),
        }
    }
}

#[test]
fn misuse_matrix_over_the_fmi3_states() {
    let f = setup("fmi3-matrix", "");
    let mut cells = 0;
    for v in [Variant::ClosedLoop, Variant::Controller] {
        for s in STATES {
            for func in ALL_F {
                // setting the fixed parameter in StepMode is refused by causality, not by the
                // state machine: use the input there
                let i = Inst::new(&f, v);
                drive(&i, s);
                // a state saved in the same state as the instance (through another instance,
                // when this one is in Error and refuses to save)
                let other = Inst::new(&f, v);
                drive(&other, if s == St::Error { St::StepMode } else { s });
                let mut saved: fmi3FMUState = null_mut();
                unsafe {
                    assert_eq!(fmi3GetFMUState(other.c, &mut saved), fmi3OK);
                }
                let blob_saved = {
                    let mut size = 0usize;
                    unsafe { fmi3SerializedFMUStateSize(other.c, saved, &mut size) };
                    let mut buf = vec![0u8; size];
                    unsafe { fmi3SerializeFMUState(other.c, saved, buf.as_mut_ptr(), size) };
                    buf
                };
                let mut saved_here: fmi3FMUState = null_mut();
                unsafe {
                    fmi3FreeFMUState(other.c, &mut saved);
                    // a state must be this instance's: deserialize it here
                    assert_eq!(
                        fmi3DeserializeFMUState(
                            i.c,
                            blob_saved.as_ptr(),
                            blob_saved.len(),
                            &mut saved_here
                        ),
                        fmi3OK,
                        "deserialize in {s:?}"
                    );
                }
                i.take_log();
                // in StepMode the fixed parameters are refused by causality, not by the state
                // machine: the set calls there use the input (Int64) or none (Boolean)
                let st = match (func, s) {
                    (F::SetInt64, St::StepMode) => unsafe {
                        fmi3SetFloat64(i.c, &T_IN, 1, [100.0].as_ptr(), 1)
                    },
                    (F::SetBoolean, St::StepMode) => unsafe {
                        fmi3SetBoolean(i.c, null(), 0, [true].as_ptr(), 0)
                    },
                    // in Error, restoring a saved StepMode state recovers
                    _ => call(&i, func, v, saved_here),
                };
                let allowed = standard_allows(func, s);
                if allowed {
                    assert!(
                        st == fmi3OK,
                        "{v:?} {s:?} {func:?}: allowed, got {st:?}: {:?}",
                        i.take_log()
                    );
                } else {
                    assert_eq!(st, fmi3Error, "{v:?} {s:?} {func:?}: not allowed");
                    let log = i.take_log();
                    assert!(
                        log.iter().any(|(st, cat, m)| *st == fmi3Error
                            && cat == "logStatusError"
                            && m.contains(&format!("fmi3{func:?}"))
                            && m.contains("not allowed")),
                        "{v:?} {s:?} {func:?}: {log:?}"
                    );
                    // nothing changed
                    match state_code(i.c) {
                        Some(code) => assert_eq!(code, code_of(s), "{v:?} {s:?} {func:?}"),
                        None => {
                            assert_eq!(s, St::Error);
                            // still Error: a get is refused, reset is accepted
                            let mut x = 0.0;
                            assert_eq!(
                                unsafe { fmi3GetFloat64(i.c, &OUT, 1, &mut x, 1) },
                                fmi3Error
                            );
                        }
                    }
                }
                unsafe { fmi3FreeFMUState(i.c, &mut saved_here) };
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 2 * STATES.len() * ALL_F.len());
}

#[test]
fn error_state_recovers_by_reset_or_a_saved_state() {
    let f = setup("fmi3-error", "");
    let i = Inst::new(&f, Variant::ClosedLoop);
    drive(&i, St::StepMode);
    let mut before: fmi3FMUState = null_mut();
    unsafe {
        assert_eq!(fmi3GetFMUState(i.c, &mut before), fmi3OK);
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 1e300, false, &mut e, &mut t, &mut r, &mut l),
            fmi3Error
        );
        let log = i.take_log();
        assert!(
            log.iter().any(|(_, _, m)| m.contains("Error state")
                && m.contains("fmi3Reset")
                && m.contains("fmi3SetFMUState")),
            "{log:?}"
        );
        // Error: GetFMUState refused (FMI 3.0 section 2.2.3), SetFMUState recovers
        let mut s: fmi3FMUState = null_mut();
        assert_eq!(fmi3GetFMUState(i.c, &mut s), fmi3Error);
        assert_eq!(fmi3SetFMUState(i.c, before), fmi3OK);
        assert_eq!(state_code(i.c), Some(2));
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 1e-3, false, &mut e, &mut t, &mut r, &mut l),
            fmi3OK
        );
        assert_eq!(l, 2e-3);
        // and Reset recovers too
        assert_eq!(
            fmi3DoStep(i.c, 2e-3, 1e300, false, &mut e, &mut t, &mut r, &mut l),
            fmi3Error
        );
        assert_eq!(fmi3Reset(i.c), fmi3OK);
        assert_eq!(state_code(i.c), Some(0));
        assert_eq!(fmi3FreeFMUState(i.c, &mut before), fmi3OK);
    }
}

#[test]
fn null_pointers_counts_and_values() {
    let f = setup("fmi3-null", "");
    let i = Inst::new(&f, Variant::ClosedLoop);
    drive(&i, St::StepMode);
    unsafe {
        // NULL or foreign instance
        assert_eq!(fmi3Terminate(null_mut()), fmi3Error);
        let mut junk = [0u64; 8];
        assert_eq!(fmi3Reset(junk.as_mut_ptr() as fmi3Instance), fmi3Error);
        fmi3FreeInstance(null_mut());
        let mut x = [0.0f64; 2];
        // NULL arrays with n > 0
        assert_eq!(fmi3GetFloat64(i.c, null(), 1, x.as_mut_ptr(), 1), fmi3Error);
        assert_eq!(fmi3GetFloat64(i.c, &OUT, 1, null_mut(), 1), fmi3Error);
        assert_eq!(fmi3SetFloat64(i.c, &T_IN, 1, null(), 1), fmi3Error);
        // nValues must equal nValueReferences
        assert_eq!(fmi3GetFloat64(i.c, &OUT, 1, x.as_mut_ptr(), 2), fmi3Error);
        assert!(i
            .take_log()
            .iter()
            .any(|(_, _, m)| m.contains("nValues = 2")));
        // empty calls are fine
        assert_eq!(fmi3GetFloat64(i.c, null(), 0, null_mut(), 0), fmi3OK);
        // NULL outputs of DoStep
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 1e-3, false, null_mut(), &mut t, &mut r, &mut l),
            fmi3Error
        );
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 1e-3, false, &mut e, &mut t, &mut r, null_mut()),
            fmi3Error
        );
        // wrong communication point, non-positive step: refused, nothing changes
        assert_eq!(
            fmi3DoStep(i.c, 0.5, 1e-3, false, &mut e, &mut t, &mut r, &mut l),
            fmi3Error
        );
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 0.0, false, &mut e, &mut t, &mut r, &mut l),
            fmi3Error
        );
        assert_eq!(l, 1e-3);
        // NaN and out-of-range inputs: Discard, the old value kept
        assert_eq!(fmi3SetFloat64(i.c, &T_IN, 1, [1000.0].as_ptr(), 1), fmi3OK);
        assert_eq!(
            fmi3SetFloat64(i.c, &T_IN, 1, [f64::NAN].as_ptr(), 1),
            fmi3Discard
        );
        assert_eq!(
            fmi3SetFloat64(i.c, &T_IN, 1, [9000.0].as_ptr(), 1),
            fmi3Discard
        );
        let log = i.take_log();
        assert!(
            log.iter()
                .any(|(s, c, m)| *s == fmi3Discard && c == "logStatusDiscard" && m.contains("NaN")),
            "{log:?}"
        );
        assert_eq!(fmi3GetFloat64(i.c, &T_IN, 1, x.as_mut_ptr(), 1), fmi3OK);
        assert_eq!(x[0], 1000.0);
        // unknown value references, of a type without variables too
        assert_eq!(
            fmi3GetFloat64(i.c, &[77u32][0], 1, x.as_mut_ptr(), 1),
            fmi3Error
        );
        let mut k = [0i32];
        assert_eq!(fmi3GetInt32(i.c, &SCHED, 1, k.as_mut_ptr(), 1), fmi3Error);
        assert!(i
            .take_log()
            .iter()
            .any(|(_, _, m)| m.contains("no Int32 variables")));
        // time: the independent variable, read as the FMU's time, never set
        assert_eq!(
            fmi3GetFloat64(i.c, [OUT, TIME_VR].as_ptr(), 2, x.as_mut_ptr(), 2),
            fmi3OK
        );
        assert_eq!(x[1], 1e-3);
        assert_eq!(
            fmi3SetFloat64(i.c, &TIME_VR, 1, [5.0].as_ptr(), 1),
            fmi3Error
        );
    }
}

#[test]
fn the_enumeration_through_int64() {
    let f = setup("fmi3-enum", "");
    for v in [Variant::ClosedLoop, Variant::Controller] {
        let i = Inst::new(&f, v);
        unsafe {
            let mut n = [9i64];
            assert_eq!(fmi3SetInt64(i.c, &SCHED, 1, [2i64].as_ptr(), 1), fmi3OK);
            // outside the items, and beyond 32 bits: Discard, the value kept
            assert_eq!(
                fmi3SetInt64(i.c, &SCHED, 1, [3i64].as_ptr(), 1),
                fmi3Discard
            );
            assert_eq!(
                fmi3SetInt64(i.c, &SCHED, 1, [1i64 << 40].as_ptr(), 1),
                fmi3Discard
            );
            assert!(i
                .take_log()
                .iter()
                .any(|(s, _, m)| *s == fmi3Discard && m.contains("1099511627776")));
            assert_eq!(
                fmi3EnterInitializationMode(i.c, false, 0.0, 0.0, false, 0.0),
                fmi3OK
            );
            assert_eq!(fmi3GetInt64(i.c, &SCHED, 1, n.as_mut_ptr(), 1), fmi3OK);
            assert_eq!(n[0], 2);
            assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
            // a fixed parameter after initialization: refused (Error), beyond 32 bits too
            assert_eq!(fmi3SetInt64(i.c, &SCHED, 1, [0i64].as_ptr(), 1), fmi3Error);
            assert_eq!(
                fmi3SetInt64(i.c, &SCHED, 1, [1i64 << 40].as_ptr(), 1),
                fmi3Error
            );
            // an unknown reference among them: refused as a whole
            assert_eq!(
                fmi3SetInt64(i.c, [SCHED, 101].as_ptr(), 2, [0i64, 0].as_ptr(), 2),
                fmi3Error
            );
        }
    }
}

#[test]
fn corrupted_and_foreign_states_are_refused() {
    let f = setup("fmi3-corrupt", "");
    let g = setup("fmi3-corrupt-other", " "); // another controller file: another token
    let i = Inst::new(&f, Variant::ClosedLoop);
    drive(&i, St::StepMode);
    let blob = serialize_current(i.c).unwrap();
    let deser = |b: &[u8]| unsafe {
        let mut s: fmi3FMUState = null_mut();
        let st = fmi3DeserializeFMUState(i.c, b.as_ptr(), b.len(), &mut s);
        if !s.is_null() {
            fmi3FreeFMUState(i.c, &mut s);
        }
        st
    };
    assert_eq!(deser(&blob), fmi3OK);
    for k in [0, 10, 30, blob.len() / 2, blob.len() - 1] {
        let mut b = blob.clone();
        b[k] ^= 0x40;
        assert_eq!(deser(&b), fmi3Error, "byte {k} flipped");
    }
    assert_eq!(deser(&blob[..blob.len() - 3]), fmi3Error);
    assert_eq!(deser(&[]), fmi3Error);
    unsafe {
        let mut s: fmi3FMUState = null_mut();
        assert_eq!(fmi3DeserializeFMUState(i.c, null(), 10, &mut s), fmi3Error);
        assert_eq!(
            fmi3DeserializeFMUState(i.c, blob.as_ptr(), blob.len(), null_mut()),
            fmi3Error
        );
        // a pointer that is not a saved state, and a freed one
        let mut junk = [0u64; 8];
        assert_eq!(
            fmi3SetFMUState(i.c, junk.as_mut_ptr() as fmi3FMUState),
            fmi3Error
        );
        assert_eq!(fmi3SetFMUState(i.c, null_mut()), fmi3Error);
    }
    // a state of another FMU (another instantiation token)
    let j = Inst::new(&g, Variant::ClosedLoop);
    let other = serialize_current(j.c).unwrap();
    assert_eq!(deser(&other), fmi3Error);
    assert!(i.take_log().iter().any(|(_, _, m)| m.contains("GUID")));
    // a state saved in StepFailed, which FMI 3 does not have (forged, with a valid checksum)
    let glen = u32::from_le_bytes(blob[20..24].try_into().unwrap()) as usize;
    let mut forged = blob[..blob.len() - 32].to_vec();
    forged[24 + glen] = 3; // StepFailed
    use sha2::Digest;
    let digest = sha2::Sha256::digest(&forged);
    forged.extend_from_slice(&digest);
    assert_eq!(deser(&forged), fmi3Error);
    assert!(i
        .take_log()
        .iter()
        .any(|(_, _, m)| m.contains("StepFailed") && m.contains("FMI 3.0")));
}

#[test]
fn instantiation_refusals_and_unsupported_interfaces() {
    let f = setup("fmi3-inst", "");
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let log = Inst::try_new(&f, Variant::ClosedLoop, &bad, false)
        .map(|_| ())
        .unwrap_err();
    assert!(log
        .lock()
        .unwrap()
        .iter()
        .any(|(s, _, m)| *s == fmi3Error && m.contains("GUID mismatch")));
    unsafe {
        let name = CString::new("x").unwrap();
        let path = CString::new(format!("{}/", f.dir.join("resources").display())).unwrap();
        let tok = f.guid(Variant::ClosedLoop);
        let l: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let env = &*l as *const Log as *mut c_void;
        // event mode requested: refused
        let c = fmi3InstantiateCoSimulation(
            name.as_ptr(),
            tok.as_ptr(),
            path.as_ptr(),
            false,
            false,
            true,
            false,
            null(),
            0,
            env,
            Some(capture),
            None,
        );
        assert!(c.is_null());
        // a relative resource path, a NULL one
        let rel = CString::new("resources/").unwrap();
        for p in [rel.as_ptr(), null()] {
            let c = fmi3InstantiateCoSimulation(
                name.as_ptr(),
                tok.as_ptr(),
                p,
                false,
                false,
                false,
                false,
                null(),
                0,
                env,
                Some(capture),
                None,
            );
            assert!(c.is_null());
        }
        // model exchange and scheduled execution
        let c = fmi3InstantiateModelExchange(
            name.as_ptr(),
            tok.as_ptr(),
            path.as_ptr(),
            false,
            false,
            env,
            Some(capture),
        );
        assert!(c.is_null());
        let c = fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            tok.as_ptr(),
            path.as_ptr(),
            false,
            false,
            env,
            Some(capture),
            None,
            None,
            None,
        );
        assert!(c.is_null());
        let msgs: Vec<String> = l.lock().unwrap().iter().map(|m| m.2.clone()).collect();
        assert!(msgs[0].contains("eventModeUsed"), "{msgs:?}");
        assert!(msgs[1].contains("absolute"), "{msgs:?}");
        assert!(msgs[2].contains("resourcePath is NULL"), "{msgs:?}");
        assert!(msgs[3].contains("model exchange"), "{msgs:?}");
        assert!(msgs[4].contains("scheduled execution"), "{msgs:?}");
        assert_eq!(CStr::from_ptr(fmi3GetVersion()).to_str().unwrap(), "3.0");
    }
    // the functions of undeclared capabilities: fmi3Error with a reason, nothing changes
    let i = Inst::new(&f, Variant::ClosedLoop);
    drive(&i, St::StepMode);
    unsafe {
        let mut n = 0usize;
        let mut b = false;
        let mut x = 0.0;
        let pb: *mut bool = &mut b;
        let results = [
            fmi3EnterEventMode(i.c),
            fmi3EnterStepMode(i.c),
            fmi3EnterConfigurationMode(i.c),
            fmi3GetNumberOfContinuousStates(i.c, &mut n),
            fmi3SetTime(i.c, 1.0),
            fmi3GetClock(i.c, &OUT, 1, pb),
            fmi3GetOutputDerivatives(i.c, &OUT, 1, [1].as_ptr(), &mut x, 1),
            fmi3GetDirectionalDerivative(i.c, &OUT, 1, &T_IN, 1, [1.0].as_ptr(), 1, &mut x, 1),
            fmi3UpdateDiscreteStates(i.c, pb, pb, pb, pb, pb, &mut x),
            fmi3ActivateModelPartition(i.c, 0, 0.0),
        ];
        assert!(results.iter().all(|s| *s == fmi3Error), "{results:?}");
        let log = i.take_log();
        assert_eq!(
            log.iter()
                .filter(|(_, _, m)| m.contains("not supported"))
                .count(),
            results.len()
        );
        assert_eq!(state_code(i.c), Some(2));
    }
}

#[test]
fn log_calls_trace_only_calls_that_succeeded() {
    let f = setup("fmi3-log", "");
    let i = Inst::try_new(&f, Variant::ClosedLoop, f.guid(Variant::ClosedLoop), true)
        .map_err(|_| ())
        .unwrap();
    drive(&i, St::Terminated);
    i.take_log();
    unsafe {
        // refused in Terminated: exactly one message, the error
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(i.c, 1e-3, 1e-3, false, &mut e, &mut t, &mut r, &mut l),
            fmi3Error
        );
        let log = i.take_log();
        assert_eq!(log.len(), 1, "{log:?}");
        assert_eq!(log[0].0, fmi3Error);
        assert!(log[0].2.contains("fmi3DoStep") && log[0].2.contains("state Terminated"));
        // a call that passes the state check but is refused for a NULL pointer
        assert_eq!(fmi3GetFMUState(i.c, null_mut()), fmi3Error);
        let log = i.take_log();
        assert!(log.iter().all(|m| m.0 == fmi3Error), "{log:?}");
        // an accepted call: one trace, after the call, with the transition
        assert_eq!(fmi3Reset(i.c), fmi3OK);
        let log = i.take_log();
        assert_eq!(log.len(), 1, "{log:?}");
        assert_eq!(log[0].0, fmi3OK);
        assert_eq!(log[0].1, "logCalls");
        assert_eq!(log[0].2, "fmi3Reset (state Terminated -> Instantiated)");
    }
}
