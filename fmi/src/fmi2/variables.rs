//! Getting and setting variable values, as `fmi2*` wrappers over the shared bodies of
//! [`crate::boundary::values`].

use super::with;
use crate::boundary::values::{get_strings, get_values, set_strings, set_values};
use crate::types::*;

/// fmi2GetReal.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let call = "fmi2GetReal";
    with(c, call, |inst| {
        get_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, o| m.get_real(v, o),
            |v: &f64| *v,
        )
    })
}

/// fmi2GetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let call = "fmi2GetInteger";
    with(c, call, |inst| {
        get_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, o| m.get_integer(v, o),
            |v: &i32| *v as fmi2Integer,
        )
    })
}

/// fmi2GetBoolean.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let call = "fmi2GetBoolean";
    with(c, call, |inst| {
        get_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, o| m.get_boolean(v, o),
            |v: &bool| if *v { fmi2True } else { fmi2False },
        )
    })
}

/// fmi2GetString: the models' String variables (none today: any reference is unknown).
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let call = "fmi2GetString";
    with(c, call, |inst| get_strings(inst, call, vr, nvr, value))
}

/// fmi2SetReal.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let call = "fmi2SetReal";
    with(c, call, |inst| {
        set_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, x, p| m.set_real(v, x, p),
            |v| *v,
        )
    })
}

/// fmi2SetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let call = "fmi2SetInteger";
    with(c, call, |inst| {
        set_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, x, p| m.set_integer(v, x, p),
            |v| *v,
        )
    })
}

/// fmi2SetBoolean (any nonzero value is true).
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let call = "fmi2SetBoolean";
    with(c, call, |inst| {
        set_values(
            inst,
            call,
            vr,
            nvr,
            value,
            |m, v, x, p| m.set_boolean(v, x, p),
            |v| *v != fmi2False,
        )
    })
}

/// fmi2SetString: the models' String variables (none today: any reference is unknown).
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements; each a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let call = "fmi2SetString";
    with(c, call, |inst| set_strings(inst, call, vr, nvr, value))
}
