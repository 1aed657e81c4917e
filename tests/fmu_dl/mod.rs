//! Shared by the root-level FMU host tests (`fmu_threads.rs`, `fmu_long_run.rs`): the FMU's
//! shared library laid out as in the unzipped FMU (`binaries/linux64/HypersonicLPV.so`,
//! `resources/controller.json`) and driven through its C ABI exactly as a host does: `dlopen`
//! and `dlsym` (glibc >= 2.34 has both in libc), the fmi2 function pointers, no Rust-level
//! access to the FMU's internals.
//!
//! The controller is `$HYPERLPV_CONTROLLER` (the synthesized one, as CI sets it) or else the
//! TEST FIXTURE controller (not synthesized).

#![allow(dead_code)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::null;

use hyperlpv::controller::ControllerFile;
use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::models::closed_loop::{self, variables::vr};
use hyperlpv::fmu::package::{build_library, workspace_root};
use hyperlpv::sim::fixture::fixture_controller;

pub const FMI2_OK: c_int = 0;
pub const FMI2_CO_SIMULATION: c_int = 1;
pub const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;

/// Every real output of the closed-loop FMU, in the order of [`OUTPUT_NAMES`].
pub const OUTPUTS: [u32; 11] = [
    vr::ALPHA,
    vr::ALPHA_DESIRED,
    vr::ALPHA_MEASURED,
    vr::ELEVON,
    vr::CONTROLLER_CMD,
    vr::MODE_FREQUENCY,
    vr::MODE_DAMPING,
    vr::PITCH_RATE,
    vr::PITCH_ANGLE,
    vr::VELOCITY,
    vr::ALTITUDE,
];
pub const OUTPUT_NAMES: [&str; 11] = [
    "alpha",
    "alpha_desired",
    "alpha_measured",
    "elevon",
    "controller_cmd",
    "mode_frequency",
    "mode_damping",
    "pitch_rate",
    "pitch_angle",
    "velocity",
    "altitude",
];

/// The FMU's files on disk and what a host needs to instantiate it.
pub struct Unzipped {
    pub so: PathBuf,
    pub resource_uri: CString,
    pub guid: CString,
    pub controller: ControllerFile,
    pub fixture: bool,
}

/// Build the FMU library (the packager's own build) and lay it out under
/// `target/fmu-test-dl/<tag>/` (replaced on each run) with the controller (copies, so that a
/// rebuild of the library cannot replace the file this process has mapped).
pub fn unzipped(tag: &str) -> Unzipped {
    let root = workspace_root();
    let library = build_library(&root).expect("build the FMU library").path;
    let (bytes, fixture) = match std::env::var("HYPERLPV_CONTROLLER") {
        Ok(p) if !p.is_empty() => (std::fs::read(&p).expect("read $HYPERLPV_CONTROLLER"), false),
        _ => {
            eprintln!("note: HYPERLPV_CONTROLLER not set: using the TEST FIXTURE controller");
            (fixture_controller().to_json().into_bytes(), true)
        }
    };
    let controller =
        ControllerFile::from_json(std::str::from_utf8(&bytes).unwrap()).expect("controller");
    let dir = root.join("target").join("fmu-test-dl").join(tag);
    let _ = std::fs::remove_dir_all(&dir);
    let bin = dir.join("binaries/linux64");
    let res = dir.join("resources");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&res).unwrap();
    let so = bin.join("HypersonicLPV.so");
    std::fs::copy(&library, &so).unwrap();
    std::fs::write(res.join("controller.json"), &bytes).unwrap();
    Unzipped {
        so,
        resource_uri: CString::new(format!("file://{}", res.display())).unwrap(),
        guid: CString::new(guid(&closed_loop::INFO, &bytes)).unwrap(),
        controller,
        fixture,
    }
}

extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *const c_char;
}
const RTLD_NOW: c_int = 2;

type Component = *mut c_void;
type FnInstantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_void,
    c_int,
    c_int,
) -> Component;
type FnFree = unsafe extern "C" fn(Component);
type FnSetup = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int;
type FnUnary = unsafe extern "C" fn(Component) -> c_int;
type FnSetReal = unsafe extern "C" fn(Component, *const u32, usize, *const f64) -> c_int;
type FnGetReal = unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> c_int;
type FnDoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int;
type FnRealStatus = unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int;

/// The fmi2 functions of one dlopened library (never dlclosed: the process ends first).
#[derive(Clone, Copy)]
pub struct Lib {
    instantiate: FnInstantiate,
    free: FnFree,
    setup: FnSetup,
    enter_init: FnUnary,
    exit_init: FnUnary,
    terminate: FnUnary,
    set_real: FnSetReal,
    get_real: FnGetReal,
    do_step: FnDoStep,
    real_status: FnRealStatus,
}

unsafe fn sym<T: Copy>(h: *mut c_void, name: &str) -> T {
    let c = CString::new(name).unwrap();
    let p = dlsym(h, c.as_ptr());
    assert!(!p.is_null(), "missing symbol {name}");
    assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
    std::mem::transmute_copy(&p)
}

impl Lib {
    pub fn open(so: &Path) -> Lib {
        let path = CString::new(so.to_str().unwrap()).unwrap();
        unsafe {
            let h = dlopen(path.as_ptr(), RTLD_NOW);
            assert!(
                !h.is_null(),
                "dlopen {}: {}",
                so.display(),
                CStr::from_ptr(dlerror()).to_string_lossy()
            );
            Lib {
                instantiate: sym(h, "fmi2Instantiate"),
                free: sym(h, "fmi2FreeInstance"),
                setup: sym(h, "fmi2SetupExperiment"),
                enter_init: sym(h, "fmi2EnterInitializationMode"),
                exit_init: sym(h, "fmi2ExitInitializationMode"),
                terminate: sym(h, "fmi2Terminate"),
                set_real: sym(h, "fmi2SetReal"),
                get_real: sym(h, "fmi2GetReal"),
                do_step: sym(h, "fmi2DoStep"),
                real_status: sym(h, "fmi2GetRealStatus"),
            }
        }
    }
}

/// fmi2CallbackFunctions with every member NULL (allowed by this FMU; no logger, since a
/// variadic callback cannot be defined in stable Rust).
#[repr(C)]
struct Callbacks([*const c_void; 5]);
unsafe impl Sync for Callbacks {}
static NO_CALLBACKS: Callbacks = Callbacks([null(); 5]);

/// One co-simulation instance (owned by one thread at a time).
pub struct Instance {
    lib: Lib,
    c: Component,
}

// The FMU allows an instance to move between threads as long as calls are not concurrent.
unsafe impl Send for Instance {}

impl Instance {
    /// fmi2Instantiate + fmi2SetupExperiment(t0, no stop time) + initialization mode.
    pub fn new(lib: Lib, fmu: &Unzipped, name: &str, t0: f64) -> Instance {
        let n = CString::new(name).unwrap();
        unsafe {
            let c = (lib.instantiate)(
                n.as_ptr(),
                FMI2_CO_SIMULATION,
                fmu.guid.as_ptr(),
                fmu.resource_uri.as_ptr(),
                &NO_CALLBACKS as *const Callbacks as *const c_void,
                0,
                0,
            );
            assert!(!c.is_null(), "fmi2Instantiate failed");
            assert_eq!((lib.setup)(c, 0, 0.0, t0, 0, 0.0), FMI2_OK);
            assert_eq!((lib.enter_init)(c), FMI2_OK);
            assert_eq!((lib.exit_init)(c), FMI2_OK);
            Instance { lib, c }
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        unsafe { (self.lib.set_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    pub fn get_real(&mut self, vrs: &[u32], v: &mut [f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> c_int {
        unsafe { (self.lib.do_step)(self.c, t, h, 1) }
    }

    pub fn last_successful_time(&mut self) -> f64 {
        let mut t = f64::NAN;
        assert_eq!(
            unsafe { (self.lib.real_status)(self.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) },
            FMI2_OK
        );
        t
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe {
            (self.lib.terminate)(self.c);
            (self.lib.free)(self.c);
        }
    }
}
