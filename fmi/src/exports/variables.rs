//! Getting and setting variable values: pointer checks, then the model through
//! [`crate::instance::Instance::get`] / [`crate::instance::Instance::set`]. A getter writes
//! into the caller's array only when the call succeeded.

use super::with;
use crate::fsm::Call;
use crate::instance::Instance;
use crate::types::fmi2Status::*;
use crate::types::*;

/// Common pointer checks of the get/set functions: returns the value references.
///
/// # Safety
/// `vr` holds `nvr` elements when not NULL.
unsafe fn vr_slice<'a>(
    inst: &Instance,
    call: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    values_null: bool,
) -> Result<&'a [u32], fmi2Status> {
    if nvr == 0 {
        return Ok(&[]);
    }
    if vr.is_null() {
        return Err(inst.refuse(fmi2Error, call, "vr is NULL"));
    }
    if values_null {
        return Err(inst.refuse(fmi2Error, call, "value array is NULL"));
    }
    Ok(std::slice::from_raw_parts(vr, nvr))
}

/// Get `nvr` values of type `T` read by the model as `U` into `tmp`, converted by `convert`.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[allow(clippy::too_many_arguments)]
unsafe fn get_values<T, U: Clone + Default>(
    c: fmi2Component,
    call: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    read: impl Fn(
        &mut dyn hyperlpv::fmu::FmuModel,
        &[u32],
        &mut [U],
    ) -> Result<(), hyperlpv::fmu::ModelError>,
    convert: impl Fn(&U) -> T,
) -> fmi2Status {
    with(c, call, |inst| {
        let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut tmp = vec![U::default(); nvr];
        let s = inst.get(call, |m| read(m, vrs, &mut tmp));
        if s == fmi2OK && nvr > 0 {
            let out = std::slice::from_raw_parts_mut(value, nvr);
            for (o, v) in out.iter_mut().zip(&tmp) {
                *o = convert(v);
            }
        }
        s
    })
}

/// Set `nvr` values of type `T`, converted to `U` by `convert`, through `write`.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
unsafe fn set_values<T, U>(
    c: fmi2Component,
    call: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    write: impl Fn(
        &mut dyn hyperlpv::fmu::FmuModel,
        &[u32],
        &[U],
        hyperlpv::fmu::Phase,
    ) -> Result<hyperlpv::fmu::model::SetReport, hyperlpv::fmu::ModelError>,
    convert: impl Fn(&T) -> U,
) -> fmi2Status {
    with(c, call, |inst| {
        let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let vals: Vec<U> = if nvr == 0 {
            Vec::new()
        } else {
            std::slice::from_raw_parts(value, nvr)
                .iter()
                .map(convert)
                .collect()
        };
        inst.set(call, |m, phase| write(m, vrs, &vals, phase))
    })
}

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
    get_values(
        c,
        "fmi2GetReal",
        vr,
        nvr,
        value,
        |m, v, o| m.get_real(v, o),
        |v: &f64| *v,
    )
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
    get_values(
        c,
        "fmi2GetInteger",
        vr,
        nvr,
        value,
        |m, v, o| m.get_integer(v, o),
        |v: &i32| *v as fmi2Integer,
    )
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
    get_values(
        c,
        "fmi2GetBoolean",
        vr,
        nvr,
        value,
        |m, v, o| m.get_boolean(v, o),
        |v: &bool| if *v { fmi2True } else { fmi2False },
    )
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
    with(c, "fmi2GetString", |inst| {
        if let Err(s) = inst.check(Call::Get, "fmi2GetString") {
            return s;
        }
        let vrs = match vr_slice(inst, "fmi2GetString", vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut got = Vec::new();
        let s = inst.read("fmi2GetString", |m| {
            got = m.get_string(vrs)?;
            Ok(())
        });
        if s == fmi2OK && nvr > 0 {
            // the strings stay valid until the next fmi2GetString of this instance
            let ptrs = inst.hold_strings(got);
            let out = std::slice::from_raw_parts_mut(value, nvr);
            for (o, p) in out.iter_mut().zip(ptrs) {
                *o = p;
            }
        }
        s
    })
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
    set_values(
        c,
        "fmi2SetReal",
        vr,
        nvr,
        value,
        |m, v, x, p| m.set_real(v, x, p),
        |v| *v,
    )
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
    set_values(
        c,
        "fmi2SetInteger",
        vr,
        nvr,
        value,
        |m, v, x, p| m.set_integer(v, x, p),
        |v| *v,
    )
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
    set_values(
        c,
        "fmi2SetBoolean",
        vr,
        nvr,
        value,
        |m, v, x, p| m.set_boolean(v, x, p),
        |v| *v != fmi2False,
    )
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
    with(c, "fmi2SetString", |inst| {
        if let Err(s) = inst.check(Call::Set, "fmi2SetString") {
            return s;
        }
        let vrs = match vr_slice(inst, "fmi2SetString", vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        // unknown references first (as for the other types), before any string is read
        let known = inst.read("fmi2SetString", |m| m.get_string(vrs).map(|_| ()));
        if known != fmi2OK {
            return known;
        }
        let mut owned = Vec::with_capacity(nvr);
        for k in 0..vrs.len() {
            match super::string(*value.add(k)) {
                Some(s) => owned.push(s),
                None => {
                    return inst.refuse(fmi2Error, "fmi2SetString", &format!("value[{k}] is NULL"))
                }
            }
        }
        let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
        inst.write("fmi2SetString", |m, phase| m.set_string(vrs, &refs, phase))
    })
}
