//! The exported fmi2 functions called from Rust (through the rlib): state machine, NULL
//! pointers, unknown value references, discards, communication-point tolerance, saved states,
//! reset, GUID refusal. Uses the TEST FIXTURE controller (not synthesized).

use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};

use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::models::closed_loop::{self, variables::vr};
use hyperlpv::sim::fixture::fixture_controller;
use hyperlpv_fmi::fmi2Status::*;
use hyperlpv_fmi::*;

struct Fmu {
    dir: std::path::PathBuf,
    guid: CString,
    uri: CString,
}

fn setup(tag: &str) -> Fmu {
    let dir = std::env::temp_dir().join(format!(
        "hyperlpv-fmi-boundary-{tag}-{}",
        std::process::id()
    ));
    let res = dir.join("resources dir"); // a space: percent-encoded in the URI
    std::fs::create_dir_all(&res).unwrap();
    let bytes = fixture_controller().to_json().into_bytes();
    std::fs::write(res.join("controller.json"), &bytes).unwrap();
    let uri = format!("file://{}", res.display()).replace(' ', "%20");
    Fmu {
        dir,
        guid: CString::new(guid(&closed_loop::INFO, &bytes)).unwrap(),
        uri: CString::new(uri).unwrap(),
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn instantiate(f: &Fmu) -> fmi2Component {
    let name = CString::new("t").unwrap();
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            f.guid.as_ptr(),
            f.uri.as_ptr(),
            null(),
            fmi2False,
            fmi2False,
        )
    }
}

fn init(c: fmi2Component) {
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
    }
}

fn get(c: fmi2Component, r: u32) -> f64 {
    let mut v = 0.0;
    assert_eq!(unsafe { fmi2GetReal(c, &r, 1, &mut v) }, fmi2OK);
    v
}

fn step_scenario(c: fmi2Component, k0: usize, n: usize) -> Vec<f64> {
    let h = 1e-3;
    let vrs = [vr::TEMPERATURE, vr::ELEVON_CMD];
    (k0..k0 + n)
        .map(|k| unsafe {
            let t = k as f64 * h;
            let v = [500.0 * t, 0.1];
            assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 2, v.as_ptr()), fmi2OK);
            assert_eq!(fmi2DoStep(c, t, h, fmi2True), fmi2OK);
            get(c, vr::ALPHA)
        })
        .collect()
}

#[test]
fn version_platform_and_null_component() {
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1e-3, 0), fmi2Error);
        assert_eq!(fmi2Reset(null_mut()), fmi2Error);
        fmi2FreeInstance(null_mut());
    }
}

#[test]
fn instantiate_refusals() {
    let f = setup("refuse");
    let name = CString::new("t").unwrap();
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let rel = CString::new("resources").unwrap();
    unsafe {
        let me = fmi2Instantiate(
            name.as_ptr(),
            fmi2ModelExchange,
            f.guid.as_ptr(),
            f.uri.as_ptr(),
            null(),
            0,
            0,
        );
        assert!(me.is_null());
        assert!(fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            bad.as_ptr(),
            f.uri.as_ptr(),
            null(),
            0,
            0
        )
        .is_null());
        assert!(fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            f.guid.as_ptr(),
            rel.as_ptr(),
            null(),
            0,
            0
        )
        .is_null());
        assert!(fmi2Instantiate(
            null(),
            fmi2CoSimulation,
            f.guid.as_ptr(),
            f.uri.as_ptr(),
            null(),
            0,
            0
        )
        .is_null());
        assert!(fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            null(),
            f.uri.as_ptr(),
            null(),
            0,
            0
        )
        .is_null());
        // callbacks struct with every member NULL
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            f.guid.as_ptr(),
            f.uri.as_ptr(),
            &cb,
            0,
            1,
        );
        assert!(!c.is_null());
        fmi2FreeInstance(c);
    }
}

#[test]
fn state_machine_and_semantics() {
    let f = setup("fsm");
    let c = instantiate(&f);
    assert!(!c.is_null());
    unsafe {
        // wrong state: nothing changes
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Error);
        assert_eq!(fmi2Terminate(c), fmi2Error);
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(c, &vr::ALPHA, 1, &mut v), fmi2Error); // not in Instantiated
                                                                      // parameters settable before initialization; out of range is a discard
        let d = [2.0];
        assert_eq!(
            fmi2SetReal(c, &vr::DELTA_DAMPING, 1, d.as_ptr()),
            fmi2Discard
        );
        let sched = [3];
        assert_eq!(
            fmi2SetInteger(c, &vr::SCHEDULING, 1, sched.as_ptr()),
            fmi2Discard
        );
        init(c);
        let mut s = 0;
        assert_eq!(fmi2GetInteger(c, &vr::SCHEDULING, 1, &mut s), fmi2OK);
        assert_eq!(s, 0);
        assert_eq!(get(c, vr::DELTA_DAMPING), 0.0);
        // NULL arrays and unknown references
        assert_eq!(fmi2GetReal(c, null(), 1, &mut v), fmi2Error);
        assert_eq!(fmi2GetReal(c, &vr::ALPHA, 1, null_mut()), fmi2Error);
        assert_eq!(fmi2GetReal(c, null(), 0, null_mut()), fmi2OK);
        let unknown = 77u32;
        assert_eq!(fmi2GetReal(c, &unknown, 1, &mut v), fmi2Error);
        assert_eq!(fmi2GetInteger(c, &vr::ALPHA, 1, &mut s), fmi2Error); // a Real vr as Integer
                                                                         // an unknown vr in a set changes nothing, not even the valid ones before it
        let vrs = [vr::TEMPERATURE, 999];
        let vals = [100.0, 1.0];
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 2, vals.as_ptr()), fmi2Error);
        assert_eq!(get(c, vr::TEMPERATURE), 0.0);
        // outputs are not settable; fixed parameters not after initialization
        assert_eq!(fmi2SetReal(c, &vr::ALPHA, 1, vals.as_ptr()), fmi2Error);
        assert_eq!(
            fmi2SetReal(c, &vr::DELTA_FREQUENCY, 1, vals.as_ptr()),
            fmi2Error
        );
        let on = [0];
        assert_eq!(
            fmi2SetBoolean(c, &vr::CONTROLLER_ENABLED, 1, on.as_ptr()),
            fmi2Error
        );
        // NaN input: discard, previous value kept
        let nan = [f64::NAN, 0.1];
        let io = [vr::TEMPERATURE, vr::ELEVON_CMD];
        assert_eq!(fmi2SetReal(c, io.as_ptr(), 2, nan.as_ptr()), fmi2Discard);
        assert_eq!(get(c, vr::TEMPERATURE), 0.0);
        // the valid value of the same call is applied
        assert_eq!(get(c, vr::ELEVON_CMD), 0.1);
        // communication point tolerance: 1e-9 max(1, |t|)
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2OK);
        assert_eq!(fmi2DoStep(c, 1e-3 + 2e-9, 1e-3, 1), fmi2Error);
        assert_eq!(fmi2DoStep(c, 1e-3 + 5e-13, 1e-3, 1), fmi2OK);
        let mut last = 0.0;
        assert_eq!(
            fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        assert!(
            (last - (2e-3 + 5e-13)).abs() < 1e-15,
            "adopted the host's time: {last}"
        );
        assert_eq!(fmi2DoStep(c, last, 0.0, 1), fmi2Error);
        assert_eq!(fmi2DoStep(c, last, -1e-3, 1), fmi2Error);
        // unsupported capabilities
        assert_eq!(
            fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()),
            fmi2Error
        );
        assert_eq!(
            fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
            fmi2Error
        );
        assert_eq!(
            fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
            fmi2Error
        );
        assert_eq!(fmi2CancelStep(c), fmi2Error);
        let mut term = 1;
        assert_eq!(fmi2GetBooleanStatus(c, fmi2Terminated, &mut term), fmi2OK);
        assert_eq!(term, fmi2False);
        let mut st = fmi2OK;
        assert_eq!(fmi2GetStatus(c, fmi2DoStepStatus, &mut st), fmi2Discard);
        // strings: none exist
        let mut sv: fmi2String = null();
        assert_eq!(fmi2GetString(c, &unknown, 1, &mut sv), fmi2Error);
        let cat = CString::new("logCalls").unwrap();
        let cats = [cat.as_ptr()];
        assert_eq!(fmi2SetDebugLogging(c, fmi2True, 1, cats.as_ptr()), fmi2OK);
        let badcat = CString::new("nope").unwrap();
        let cats = [badcat.as_ptr()];
        assert_eq!(
            fmi2SetDebugLogging(c, fmi2True, 1, cats.as_ptr()),
            fmi2Error
        );
        assert_eq!(fmi2Terminate(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, last, 1e-3, 1), fmi2Error);
        assert_eq!(fmi2Reset(c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(get(c, vr::ELEVON_CMD), 0.0);
        fmi2FreeInstance(c);
    }
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit() {
    let f = setup("state");
    let c = instantiate(&f);
    init(c);
    step_scenario(c, 0, 500);
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
        assert!(!s.is_null());
        let a = step_scenario(c, 500, 300);
        assert_eq!(fmi2SetFMUstate(c, s), fmi2OK);
        let b = step_scenario(c, 500, 300);
        assert_eq!(a, b);
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), fmi2OK);
        let mut buf = vec![0 as c_char; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size - 1),
            fmi2Error
        );
        assert_eq!(fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size), fmi2OK);
        // into a second instance
        let c2 = instantiate(&f);
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c2, buf.as_ptr(), size, &mut s2),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(c2, s2), fmi2OK);
        assert_eq!(step_scenario(c2, 500, 300), a);
        // corruption and truncation are refused
        let mut bad = buf.clone();
        bad[size / 2] ^= 0x55;
        let mut s3: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c2, bad.as_ptr(), size, &mut s3),
            fmi2Error
        );
        assert_eq!(
            fmi2DeSerializeFMUstate(c2, buf.as_ptr(), size - 8, &mut s3),
            fmi2Error
        );
        assert!(s3.is_null());
        assert_eq!(fmi2SetFMUstate(c2, null_mut()), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
        assert!(s.is_null());
        assert_eq!(fmi2FreeFMUstate(c2, &mut s2), fmi2OK);
        fmi2FreeInstance(c);
        fmi2FreeInstance(c2);
    }
}

#[test]
fn instances_in_threads_are_independent() {
    let f = setup("threads");
    let solo = {
        let c = instantiate(&f);
        init(c);
        let r = step_scenario(c, 0, 400);
        unsafe { fmi2FreeInstance(c) };
        r
    };
    let handles: Vec<_> = (0..3)
        .map(|_| {
            let c = instantiate(&f) as usize;
            std::thread::spawn(move || {
                let c = c as fmi2Component;
                init(c);
                let r = step_scenario(c, 0, 400);
                unsafe { fmi2FreeInstance(c) };
                r
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), solo);
    }
}
