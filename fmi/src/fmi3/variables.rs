//! Getting and setting variable values (FMI 3.0 section 2.3.6), as `fmi3*` wrappers over the
//! shared bodies of [`crate::boundary::values`]: Float64 (the models' Reals), Boolean, Int64
//! (the models' Integer and Enumeration variables, i.e. `scheduling`). The models have no
//! variables of the other types: any value reference of those is unknown (fmi3Error), an
//! empty call is OK. `nValues` must equal `nValueReferences` (every variable is a scalar).

use hyperlpv::fmu::variables::TIME_VR;

use super::types::*;
use super::with;
use crate::boundary::values::{
    get_strings, get_values, set_int64, set_strings, set_values, vr_slice,
};
use crate::fsm::Call;
use crate::instance::Instance;
use crate::status::Status::{self, *};

/// Refuse `nValues != nValueReferences`.
fn scalar_count(inst: &Instance, call: &str, nvr: usize, n_values: usize) -> Result<(), Status> {
    if n_values != nvr {
        return Err(inst.refuse(
            Error,
            call,
            &format!(
                "nValues = {n_values} but nValueReferences = {nvr} (every variable of this FMU is a scalar)"
            ),
        ));
    }
    Ok(())
}

/// A get or set of a type the models have no variable of: the state is checked, then any
/// value reference is unknown.
///
/// # Safety
/// `vr` holds `nvr` elements when not NULL.
unsafe fn no_variables(
    inst: &mut Instance,
    call: &str,
    access: Call,
    type_name: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values_null: bool,
) -> Status {
    if let Err(s) = inst.check(access, call) {
        return s;
    }
    let vrs = match vr_slice(inst, call, vr, nvr, values_null) {
        Ok(v) => v,
        Err(s) => return s,
    };
    match vrs.first() {
        None => OK,
        Some(r) => inst.refuse(
            Error,
            call,
            &format!(
                "unknown {type_name} value reference {r} (this FMU has no {type_name} variables)"
            ),
        ),
    }
}

/// fmi3GetFloat64 (value reference [`TIME_VR`]: the independent variable `time`, the FMU's
/// time).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetFloat64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        let time = inst.time();
        get_values(
            inst,
            call,
            valueReferences,
            nValueReferences,
            values,
            |m, v, o| {
                if !v.contains(&TIME_VR) {
                    return m.get_real(v, o);
                }
                let model_vrs: Vec<u32> = v.iter().copied().filter(|r| *r != TIME_VR).collect();
                let mut got = vec![0.0; model_vrs.len()];
                m.get_real(&model_vrs, &mut got)?;
                let mut it = got.into_iter();
                for (r, out) in v.iter().zip(o.iter_mut()) {
                    *out = if *r == TIME_VR {
                        time
                    } else {
                        it.next().expect("one value per model reference")
                    };
                }
                Ok(())
            },
            |v: &f64| *v,
        )
    })
}

/// fmi3GetInt64 (Integer and Enumeration variables).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetInt64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        get_values(
            inst,
            call,
            valueReferences,
            nValueReferences,
            values,
            |m, v, o| m.get_integer(v, o),
            |v: &i32| i64::from(*v),
        )
    })
}

/// fmi3GetBoolean.
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetBoolean";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        get_values(
            inst,
            call,
            valueReferences,
            nValueReferences,
            values,
            |m, v, o| m.get_boolean(v, o),
            |v: &bool| *v,
        )
    })
}

/// fmi3SetFloat64.
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetFloat64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        if nValueReferences > 0
            && !valueReferences.is_null()
            && std::slice::from_raw_parts(valueReferences, nValueReferences).contains(&TIME_VR)
        {
            return inst.refuse(
                Error,
                call,
                &format!(
                    "'time' (value reference {TIME_VR}) is the independent variable and cannot be set"
                ),
            );
        }
        set_values(
            inst,
            call,
            valueReferences,
            nValueReferences,
            values,
            |m, v, x, p| m.set_real(v, x, p),
            |v| *v,
        )
    })
}

/// fmi3SetInt64 (Integer and Enumeration variables; a value outside the
/// variable's range, including one beyond 32 bits, is discarded).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetInt64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        set_int64(inst, call, valueReferences, nValueReferences, values)
    })
}

/// fmi3SetBoolean (the host's bytes are read as integers: any nonzero
/// byte is true).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetBoolean";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        set_values(
            inst,
            call,
            valueReferences,
            nValueReferences,
            values as *const u8,
            |m, v, x, p| m.set_boolean(v, x, p),
            |v| *v != 0,
        )
    })
}

/// fmi3SetString (none today: any reference is unknown).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3String,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetString";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        set_strings(inst, call, valueReferences, nValueReferences, values)
    })
}

/// fmi3GetString (none today: any reference is unknown).
///
/// # Safety
/// FMI 3.0 contract: `valueReferences` holds `nValueReferences` elements, `values` `nValues`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3String,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetString";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        get_strings(inst, call, valueReferences, nValueReferences, values)
    })
}

/// fmi3GetFloat32: no Float32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetFloat32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "Float32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetFloat32: no Float32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetFloat32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "Float32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetInt8: no Int8 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int8,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetInt8";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "Int8",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetInt8: no Int8 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int8,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetInt8";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "Int8",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetUInt8: no UInt8 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3UInt8,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetUInt8";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "UInt8",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetUInt8: no UInt8 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt8(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3UInt8,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetUInt8";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "UInt8",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetInt16: no Int16 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int16,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetInt16";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "Int16",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetInt16: no Int16 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int16,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetInt16";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "Int16",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetUInt16: no UInt16 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3UInt16,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetUInt16";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "UInt16",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetUInt16: no UInt16 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt16(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3UInt16,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetUInt16";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "UInt16",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetInt32: no Int32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetInt32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "Int32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetInt32: no Int32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetInt32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "Int32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetUInt32: no UInt32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3UInt32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetUInt32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "UInt32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetUInt32: no UInt32 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3UInt32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetUInt32";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "UInt32",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetUInt64: no UInt64 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3UInt64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetUInt64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "UInt64",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3SetUInt64: no UInt64 variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3UInt64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetUInt64";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "UInt64",
            valueReferences,
            nValueReferences,
            values.is_null(),
        )
    })
}

/// fmi3GetBinary: no Binary variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *mut usize,
    values: *mut fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetBinary";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Get,
            "Binary",
            valueReferences,
            nValueReferences,
            values.is_null() || valueSizes.is_null(),
        )
    })
}

/// fmi3SetBinary: no Binary variables (any value reference is unknown).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *const usize,
    values: *const fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetBinary";
    with(instance, call, |inst| {
        if let Err(s) = scalar_count(inst, call, nValueReferences, nValues) {
            return s;
        }
        no_variables(
            inst,
            call,
            Call::Set,
            "Binary",
            valueReferences,
            nValueReferences,
            values.is_null() || valueSizes.is_null(),
        )
    })
}
