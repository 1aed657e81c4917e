//! Getting and setting variable values, for both versions: pointer checks, then the model
//! through [`Instance::get`] / [`Instance::set`]. A getter writes into the caller's array
//! only when the call succeeded. FMI 3's `nValues` is checked by its wrappers.

use hyperlpv::fmu::model::SetReport;
use hyperlpv::fmu::{FmuModel, ModelError, Phase};

use crate::fsm::Call;
use crate::instance::Instance;
use crate::status::Status::{self, *};

/// Common pointer checks of the get/set functions: returns the value references.
///
/// # Safety
/// `vr` holds `nvr` elements when not NULL.
pub unsafe fn vr_slice<'a>(
    inst: &Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    values_null: bool,
) -> Result<&'a [u32], Status> {
    if nvr == 0 {
        return Ok(&[]);
    }
    if vr.is_null() {
        return Err(inst.refuse(Error, call, "vr is NULL"));
    }
    if values_null {
        return Err(inst.refuse(Error, call, "value array is NULL"));
    }
    Ok(std::slice::from_raw_parts(vr, nvr))
}

/// Get `nvr` values of type `T` read by the model as `U`, converted by `convert`.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements.
pub unsafe fn get_values<T, U: Copy + Default>(
    inst: &mut Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    value: *mut T,
    read: impl FnOnce(&mut dyn FmuModel, &[u32], &mut [U]) -> Result<(), ModelError>,
    convert: impl Fn(&U) -> T,
) -> Status {
    let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
        Ok(v) => v,
        Err(s) => return s,
    };
    with_scratch(nvr, |tmp: &mut [U]| {
        let s = inst.get(call, |m| read(m, vrs, tmp));
        if s == OK && nvr > 0 {
            let out = std::slice::from_raw_parts_mut(value, nvr);
            for (o, v) in out.iter_mut().zip(tmp.iter()) {
                *o = convert(v);
            }
        }
        s
    })
}

/// Run `f` on a scratch slice of `n` default values: on the stack for the usual handful of
/// references (a host sets and gets a few values every step, and nothing on that path
/// allocates), on the heap above that.
fn with_scratch<U: Copy + Default, R>(n: usize, f: impl FnOnce(&mut [U]) -> R) -> R {
    const ON_STACK: usize = 16;
    if n <= ON_STACK {
        let mut buf = [U::default(); ON_STACK];
        f(&mut buf[..n])
    } else {
        f(&mut vec![U::default(); n])
    }
}

/// Set `nvr` values of type `T`, converted to `U` by `convert`, through `write`.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements.
pub unsafe fn set_values<T, U: Copy + Default>(
    inst: &mut Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    value: *const T,
    write: impl FnOnce(&mut dyn FmuModel, &[u32], &[U], Phase) -> Result<SetReport, ModelError>,
    convert: impl Fn(&T) -> U,
) -> Status {
    let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
        Ok(v) => v,
        Err(s) => return s,
    };
    with_scratch(nvr, |vals: &mut [U]| {
        if nvr > 0 {
            for (u, v) in vals.iter_mut().zip(std::slice::from_raw_parts(value, nvr)) {
                *u = convert(v);
            }
        }
        inst.set(call, |m, phase| write(m, vrs, vals, phase))
    })
}

/// Set Integer-valued variables from 64-bit values (FMI 3's Int64 access to the models'
/// Integer and Enumeration variables): the whole call goes to the model (unknown references,
/// causality and phase are checked for every value), a value that does not fit the model's
/// 32-bit integers is passed as the variable's current value (a no-op) and reported as
/// discarded, like any value outside [min, max].
///
/// # Safety
/// `vr` and `value` hold `nvr` elements.
pub unsafe fn set_int64(
    inst: &mut Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    value: *const i64,
) -> Status {
    let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
        Ok(v) => v,
        Err(s) => return s,
    };
    if let Err(s) = inst.check(Call::Set, call) {
        return s;
    }
    let wide: &[i64] = if nvr == 0 {
        &[]
    } else {
        std::slice::from_raw_parts(value, nvr)
    };
    let mut current = vec![0i32; nvr];
    let known = inst.read(call, |m| m.get_integer(vrs, &mut current));
    if known != OK {
        return known;
    }
    let mut too_wide = Vec::new();
    let narrow: Vec<i32> = wide
        .iter()
        .zip(&current)
        .zip(vrs)
        .map(|((w, c), r)| {
            i32::try_from(*w).unwrap_or_else(|_| {
                too_wide.push(format!(
                    "value {w} for value reference {r} refused (outside the variable's range); keeping {c}"
                ));
                *c
            })
        })
        .collect();
    let s = inst.write(call, |m, phase| m.set_integer(vrs, &narrow, phase));
    if s == Error || s == Fatal || too_wide.is_empty() {
        return s;
    }
    for m in &too_wide {
        inst.log(Discard, &format!("{call}: {m}"));
    }
    Discard
}

/// Get String values (the models have none today: any reference is unknown). The strings
/// stay valid until the next string get of this instance.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements.
pub unsafe fn get_strings(
    inst: &mut Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    value: *mut *const std::ffi::c_char,
) -> Status {
    if let Err(s) = inst.check(Call::Get, call) {
        return s;
    }
    let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
        Ok(v) => v,
        Err(s) => return s,
    };
    let mut got = Vec::new();
    let s = inst.read(call, |m| {
        got = m.get_string(vrs)?;
        Ok(())
    });
    if s == OK && nvr > 0 {
        let ptrs = inst.hold_strings(got);
        let out = std::slice::from_raw_parts_mut(value, nvr);
        for (o, p) in out.iter_mut().zip(ptrs) {
            *o = p;
        }
    }
    s
}

/// Set String values (none today: any reference is unknown).
///
/// # Safety
/// `vr` and `value` hold `nvr` elements; each a NUL-terminated string.
pub unsafe fn set_strings(
    inst: &mut Instance,
    call: &str,
    vr: *const u32,
    nvr: usize,
    value: *const *const std::ffi::c_char,
) -> Status {
    if let Err(s) = inst.check(Call::Set, call) {
        return s;
    }
    let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
        Ok(v) => v,
        Err(s) => return s,
    };
    // unknown references first (as for the other types), before any string is read
    let known = inst.read(call, |m| m.get_string(vrs).map(|_| ()));
    if known != OK {
        return known;
    }
    let mut owned = Vec::with_capacity(nvr);
    for k in 0..vrs.len() {
        match super::string(*value.add(k)) {
            Some(s) => owned.push(s),
            None => return inst.refuse(Error, call, &format!("value[{k}] is NULL")),
        }
    }
    let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
    inst.write(call, |m, phase| m.set_string(vrs, &refs, phase))
}
