//! Shared by the misuse, fuzz and serialized-state tests: the fixture FMU on disk, a capturing
//! logger, instance helpers, and the FMI 2.0 co-simulation state table written out
//! independently of `hyperlpv_fmi::fsm` (from the standard, section 4.2.4, "state table of
//! the co-simulation calls"), so that the FMU is tested against the standard, not against
//! its own table.

#![allow(dead_code)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::models::{closed_loop, controller};
use hyperlpv::fmu::ModelInfo;
use hyperlpv::sim::fixture::fixture_controller;
use hyperlpv_fmi::fmi2Status::*;
use hyperlpv_fmi::*;

/// The two FMUs of the library, as the tests name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// `HypersonicLPV`: the closed loop.
    ClosedLoop,
    /// `HypersonicLPVController`: the scheduled controller alone.
    Controller,
}

impl Variant {
    /// The library's model.
    pub fn info(self) -> &'static ModelInfo {
        match self {
            Variant::ClosedLoop => &closed_loop::INFO,
            Variant::Controller => &controller::INFO,
        }
    }
}

/// The fixture controller unpacked like an FMU (resources/controller.json), removed on drop.
pub struct Fmu {
    pub dir: std::path::PathBuf,
    pub guid_cl: CString,
    pub guid_k: CString,
    pub uri: CString,
}

/// `tag` must be unique per test; `extra` is appended to the controller JSON (a different
/// controller file, hence different GUIDs, with the same content).
pub fn setup(tag: &str, extra: &str) -> Fmu {
    let dir = std::env::temp_dir().join(format!("hyperlpv-fmi-{tag}-{}", std::process::id()));
    let res = dir.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    // a non-empty `extra` makes another controller file: the GUID hashes the parsed content
    // (src/fmu/guid.rs), so one controller entry changes too, not only the bytes
    let mut file = fixture_controller();
    if !extra.is_empty() {
        let a = &mut file.vertices[0].controller.A[0][0];
        *a = f64::from_bits(a.to_bits() + 1);
    }
    let bytes = (file.to_json() + extra).into_bytes();
    std::fs::write(res.join("controller.json"), &bytes).unwrap();
    Fmu {
        dir,
        guid_cl: CString::new(guid(Variant::ClosedLoop.info(), &bytes)).unwrap(),
        guid_k: CString::new(guid(Variant::Controller.info(), &bytes)).unwrap(),
        uri: CString::new(format!("file://{}", res.display())).unwrap(),
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Fmu {
    pub fn guid(&self, v: Variant) -> &CString {
        match v {
            Variant::ClosedLoop => &self.guid_cl,
            Variant::Controller => &self.guid_k,
        }
    }
}

/// One message received by the logger callback.
#[derive(Debug, Clone)]
pub struct Msg {
    pub status: fmi2Status,
    pub category: String,
    pub text: String,
}

pub type Log = Mutex<Vec<Msg>>;

fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger. Stable Rust cannot define a C-variadic function, so this one takes the fixed
/// arguments plus ONE vararg as a sixth parameter; it is transmuted to the variadic type
/// below. That is sound on x86-64 SysV (the only platform of this FMU): a variadic call
/// passes its arguments exactly like a non-variadic one (plus %al, which we ignore), and the
/// FMU always calls `logger(env, name, status, category, "%s", text)`. The test checks the
/// format is "%s", so a change in how the FMU calls the logger fails here.
unsafe extern "C" fn capture(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: fmi2String,
) {
    let log = &*(env as *const Log);
    let format = lossy(format);
    let text = if format == "%s" {
        lossy(arg)
    } else {
        format!("<unexpected format {format:?}>")
    };
    log.lock().unwrap().push(Msg {
        status,
        category: lossy(category),
        text,
    });
}

type Fixed6 = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    fmi2String,
);

pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    // SAFETY: see `capture`.
    let logger: fmi2CallbackLogger = Some(unsafe {
        std::mem::transmute::<
            Fixed6,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(capture)
    });
    fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

/// An instance with its own captured log. Freed on drop unless already freed.
pub struct Inst {
    pub c: fmi2Component,
    pub log: Box<Log>,
    pub variant: Variant,
}

impl Inst {
    pub fn new(f: &Fmu, v: Variant) -> Inst {
        Self::try_new(f, v, f.guid(v), &f.uri).expect("instantiate")
    }

    pub fn try_new(f: &Fmu, v: Variant, guid: &CString, uri: &CString) -> Result<Inst, Vec<Msg>> {
        let _ = f;
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let cb = callbacks(&log);
        let name = CString::new("misuse").unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                fmi2False,
                fmi2False,
            )
        };
        if c.is_null() {
            Err(std::mem::take(&mut *log.lock().unwrap()))
        } else {
            Ok(Inst { c, log, variant: v })
        }
    }

    /// Messages logged since the last call (and clear them).
    pub fn take_log(&self) -> Vec<Msg> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    pub fn free(mut self) {
        unsafe { fmi2FreeInstance(self.c) };
        self.c = null_mut();
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { fmi2FreeInstance(self.c) };
        }
    }
}

/// The states of a co-simulation slave (FMI 2.0, 4.2.4), as the TEST sees them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum St {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

/// The 34 exported functions (25 common + 9 co-simulation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum F {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    Instantiate,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

pub const ALL_F: [F; 34] = [
    F::GetTypesPlatform,
    F::GetVersion,
    F::SetDebugLogging,
    F::Instantiate,
    F::FreeInstance,
    F::SetupExperiment,
    F::EnterInitializationMode,
    F::ExitInitializationMode,
    F::Terminate,
    F::Reset,
    F::GetReal,
    F::GetInteger,
    F::GetBoolean,
    F::GetString,
    F::SetReal,
    F::SetInteger,
    F::SetBoolean,
    F::SetString,
    F::GetFMUstate,
    F::SetFMUstate,
    F::FreeFMUstate,
    F::SerializedFMUstateSize,
    F::SerializeFMUstate,
    F::DeSerializeFMUstate,
    F::GetDirectionalDerivative,
    F::SetRealInputDerivatives,
    F::GetRealOutputDerivatives,
    F::DoStep,
    F::CancelStep,
    F::GetStatus,
    F::GetRealStatus,
    F::GetIntegerStatus,
    F::GetBooleanStatus,
    F::GetStringStatus,
];

/// The standard's table (FMI 2.0.x, 4.2.4, co-simulation): the states in which the master may
/// call `f` on an instance. "start/end" (before instantiation) is only fmi2Instantiate's
/// (and the version functions'). Footnotes of the table kept here: fmi2Set* in StepComplete
/// only for inputs and tunable parameters (this FMU has no tunable parameters); fixed
/// parameters only in Instantiated and InitializationMode.
pub fn standard_allows(f: F, s: St) -> bool {
    use St::*;
    let all_but_fatal_and_progress = [
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ];
    let states: &[St] = match f {
        F::GetTypesPlatform | F::GetVersion => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
        ],
        F::SetDebugLogging => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        // only in start/end (creating ANOTHER instance is always possible)
        F::Instantiate => &[],
        F::FreeInstance
        | F::Reset
        | F::GetFMUstate
        | F::SetFMUstate
        | F::FreeFMUstate
        | F::SerializedFMUstateSize
        | F::SerializeFMUstate
        | F::DeSerializeFMUstate => &all_but_fatal_and_progress,
        F::SetupExperiment | F::EnterInitializationMode => &[Instantiated],
        F::ExitInitializationMode => &[InitializationMode],
        F::Terminate => &[StepComplete, StepFailed],
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString | F::GetDirectionalDerivative => {
            &[
                InitializationMode,
                StepComplete,
                StepFailed,
                StepCanceled,
                Terminated,
                Error,
            ]
        }
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString | F::SetRealInputDerivatives => {
            &[Instantiated, InitializationMode, StepComplete]
        }
        F::GetRealOutputDerivatives => &[StepComplete, StepFailed, StepCanceled, Terminated, Error],
        F::DoStep => &[StepComplete],
        F::CancelStep => &[StepInProgress],
        F::GetStatus
        | F::GetRealStatus
        | F::GetIntegerStatus
        | F::GetBooleanStatus
        | F::GetStringStatus => &[StepComplete, StepInProgress, StepFailed, Terminated],
    };
    states.contains(&s)
}

/// The state recorded in a serialized FMU state (layout documented in snapshot.rs: magic 8,
/// version 4, length 8, GUID length 4 + GUID, then the state code). Read through the C ABI
/// (GetFMUstate + Serialize), so it works in every state where those are allowed.
pub fn state_of(c: fmi2Component) -> St {
    let blob = serialize_current(c).expect("serialize the current state");
    let glen = u32::from_le_bytes(blob[20..24].try_into().unwrap()) as usize;
    match blob[24 + glen] {
        0 => St::Instantiated,
        1 => St::InitializationMode,
        2 => St::StepComplete,
        3 => St::StepFailed,
        4 => St::Terminated,
        5 => St::Error,
        6 => St::Fatal,
        k => panic!("unknown state code {k}"),
    }
}

/// The current state serialized, through the C ABI.
pub fn serialize_current(c: fmi2Component) -> Option<Vec<u8>> {
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        if fmi2GetFMUstate(c, &mut s) != fmi2OK {
            return None;
        }
        let b = serialize(c, s);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
        b
    }
}

/// Serialize a saved state, through the C ABI.
pub fn serialize(c: fmi2Component, s: fmi2FMUstate) -> Option<Vec<u8>> {
    unsafe {
        let mut size = 0usize;
        if fmi2SerializedFMUstateSize(c, s, &mut size) != fmi2OK {
            return None;
        }
        let mut buf = vec![0 as c_char; size];
        if fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size) != fmi2OK {
            return None;
        }
        Some(buf.into_iter().map(|b| b as u8).collect())
    }
}

pub fn setup_enter(c: fmi2Component) {
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
    }
}

pub fn null_c() -> fmi2Component {
    null_mut()
}

pub fn null_vr() -> *const fmi2ValueReference {
    null()
}
