//! The FMI 3.0 C types, with the layouts of `fmi3PlatformTypes.h` and
//! `fmi3FunctionTypes.h` (fmi3Boolean is C `bool`, one byte; fmi3Byte is `uint8_t`; the
//! host's callbacks may be NULL, hence `Option`). fmi3Status, which the FMU only produces, is
//! a C enum; the enums the host passes in (dependency kinds, interval qualifiers) are read as
//! plain ints.

#![allow(non_camel_case_types, non_upper_case_globals)]

use std::os::raw::{c_char, c_int, c_void};

/// Pointer to an FMU instance.
pub type fmi3Instance = *mut c_void;
/// Pointer to the host's environment, passed back to the callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// Pointer to a saved FMU state.
pub type fmi3FMUState = *mut c_void;
/// Value reference.
pub type fmi3ValueReference = u32;
/// Float32.
pub type fmi3Float32 = f32;
/// Float64.
pub type fmi3Float64 = f64;
/// Int8.
pub type fmi3Int8 = i8;
/// UInt8.
pub type fmi3UInt8 = u8;
/// Int16.
pub type fmi3Int16 = i16;
/// UInt16.
pub type fmi3UInt16 = u16;
/// Int32.
pub type fmi3Int32 = i32;
/// UInt32.
pub type fmi3UInt32 = u32;
/// Int64.
pub type fmi3Int64 = i64;
/// UInt64.
pub type fmi3UInt64 = u64;
/// Boolean: C `bool`.
pub type fmi3Boolean = bool;
/// Character.
pub type fmi3Char = c_char;
/// NUL-terminated string.
pub type fmi3String = *const fmi3Char;
/// Byte of serialized states and binaries.
pub type fmi3Byte = u8;
/// Binary value.
pub type fmi3Binary = *const fmi3Byte;
/// Clock value: C `bool`.
pub type fmi3Clock = bool;
/// fmi3DependencyKind (an enum, as an int).
pub type fmi3DependencyKind = c_int;
/// fmi3IntervalQualifier (an enum, as an int).
pub type fmi3IntervalQualifier = c_int;

/// Return status of every function.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum fmi3Status {
    fmi3OK = 0,
    fmi3Warning = 1,
    fmi3Discard = 2,
    fmi3Error = 3,
    fmi3Fatal = 4,
}

/// `logMessage(instanceEnvironment, status, category, message)`.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
/// `intermediateUpdate(...)` (never called: no intermediate update mode).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
/// `clockUpdate(instanceEnvironment)` (scheduled execution: refused).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// `lockPreemption()` (scheduled execution: refused).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `unlockPreemption()` (scheduled execution: refused).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
