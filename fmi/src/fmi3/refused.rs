//! The `fmi3*` functions of capabilities these FMUs do not declare (model exchange,
//! scheduled execution, event mode, clocks, configuration mode, derivatives, dependency
//! queries): exported because the standard's header declares them and hosts look them up,
//! each returns fmi3Error with a logged reason ("not supported: ...") and changes nothing.

use super::refuse;
use super::types::*;

/// fmi3EnterEventMode: not supported: no event mode (hasEventMode = false).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    refuse(
        instance,
        "fmi3EnterEventMode",
        "no event mode (hasEventMode = false)",
    )
}

/// fmi3GetNumberOfVariableDependencies: not supported: dependency queries (the dependencies are in modelDescription.xml, ModelStructure).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    instance: fmi3Instance,
    valueReference: fmi3ValueReference,
    nDependencies: *mut usize,
) -> fmi3Status {
    let _ = (valueReference, nDependencies);
    refuse(
        instance,
        "fmi3GetNumberOfVariableDependencies",
        "dependency queries (the dependencies are in modelDescription.xml, ModelStructure)",
    )
}

/// fmi3GetVariableDependencies: not supported: dependency queries (the dependencies are in modelDescription.xml, ModelStructure).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: fmi3Instance,
    dependent: fmi3ValueReference,
    elementIndicesOfDependent: *mut usize,
    independents: *mut fmi3ValueReference,
    elementIndicesOfIndependents: *mut usize,
    dependencyKinds: *mut fmi3DependencyKind,
    nDependencies: usize,
) -> fmi3Status {
    let _ = (
        dependent,
        elementIndicesOfDependent,
        independents,
        elementIndicesOfIndependents,
        dependencyKinds,
        nDependencies,
    );
    refuse(
        instance,
        "fmi3GetVariableDependencies",
        "dependency queries (the dependencies are in modelDescription.xml, ModelStructure)",
    )
}

/// fmi3GetDirectionalDerivative: not supported: directional derivatives (providesDirectionalDerivatives = false).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    let _ = (
        unknowns,
        nUnknowns,
        knowns,
        nKnowns,
        seed,
        nSeed,
        sensitivity,
        nSensitivity,
    );
    refuse(
        instance,
        "fmi3GetDirectionalDerivative",
        "directional derivatives (providesDirectionalDerivatives = false)",
    )
}

/// fmi3GetAdjointDerivative: not supported: adjoint derivatives (providesAdjointDerivatives = false).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    let _ = (
        unknowns,
        nUnknowns,
        knowns,
        nKnowns,
        seed,
        nSeed,
        sensitivity,
        nSensitivity,
    );
    refuse(
        instance,
        "fmi3GetAdjointDerivative",
        "adjoint derivatives (providesAdjointDerivatives = false)",
    )
}

/// fmi3EnterConfigurationMode: not supported: configuration mode (no structural parameters).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    refuse(
        instance,
        "fmi3EnterConfigurationMode",
        "configuration mode (no structural parameters)",
    )
}

/// fmi3ExitConfigurationMode: not supported: configuration mode (no structural parameters).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    refuse(
        instance,
        "fmi3ExitConfigurationMode",
        "configuration mode (no structural parameters)",
    )
}

/// fmi3GetClock: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, values);
    refuse(instance, "fmi3GetClock", "clocks (none declared)")
}

/// fmi3SetClock: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, values);
    refuse(instance, "fmi3SetClock", "clocks (none declared)")
}

/// fmi3GetIntervalDecimal: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, intervals, qualifiers);
    refuse(instance, "fmi3GetIntervalDecimal", "clocks (none declared)")
}

/// fmi3GetIntervalFraction: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    counters: *mut fmi3UInt64,
    resolutions: *mut fmi3UInt64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    let _ = (
        valueReferences,
        nValueReferences,
        counters,
        resolutions,
        qualifiers,
    );
    refuse(
        instance,
        "fmi3GetIntervalFraction",
        "clocks (none declared)",
    )
}

/// fmi3GetShiftDecimal: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    shifts: *mut fmi3Float64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, shifts);
    refuse(instance, "fmi3GetShiftDecimal", "clocks (none declared)")
}

/// fmi3GetShiftFraction: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    counters: *mut fmi3UInt64,
    resolutions: *mut fmi3UInt64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, counters, resolutions);
    refuse(instance, "fmi3GetShiftFraction", "clocks (none declared)")
}

/// fmi3SetIntervalDecimal: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    intervals: *const fmi3Float64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, intervals);
    refuse(instance, "fmi3SetIntervalDecimal", "clocks (none declared)")
}

/// fmi3SetIntervalFraction: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    counters: *const fmi3UInt64,
    resolutions: *const fmi3UInt64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, counters, resolutions);
    refuse(
        instance,
        "fmi3SetIntervalFraction",
        "clocks (none declared)",
    )
}

/// fmi3SetShiftDecimal: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftDecimal(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    shifts: *const fmi3Float64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, shifts);
    refuse(instance, "fmi3SetShiftDecimal", "clocks (none declared)")
}

/// fmi3SetShiftFraction: not supported: clocks (none declared).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftFraction(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    counters: *const fmi3UInt64,
    resolutions: *const fmi3UInt64,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, counters, resolutions);
    refuse(instance, "fmi3SetShiftFraction", "clocks (none declared)")
}

/// fmi3EvaluateDiscreteStates: not supported: event mode (hasEventMode = false).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    refuse(
        instance,
        "fmi3EvaluateDiscreteStates",
        "event mode (hasEventMode = false)",
    )
}

/// fmi3UpdateDiscreteStates: not supported: event mode (hasEventMode = false).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    let _ = (
        discreteStatesNeedUpdate,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime,
    );
    refuse(
        instance,
        "fmi3UpdateDiscreteStates",
        "event mode (hasEventMode = false)",
    )
}

/// fmi3EnterContinuousTimeMode: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    refuse(
        instance,
        "fmi3EnterContinuousTimeMode",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3CompletedIntegratorStep: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    let _ = (
        noSetFMUStatePriorToCurrentPoint,
        enterEventMode,
        terminateSimulation,
    );
    refuse(
        instance,
        "fmi3CompletedIntegratorStep",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3SetTime: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    let _ = (time,);
    refuse(
        instance,
        "fmi3SetTime",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3SetContinuousStates: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    let _ = (continuousStates, nContinuousStates);
    refuse(
        instance,
        "fmi3SetContinuousStates",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetContinuousStateDerivatives: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    let _ = (derivatives, nContinuousStates);
    refuse(
        instance,
        "fmi3GetContinuousStateDerivatives",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetEventIndicators: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: usize,
) -> fmi3Status {
    let _ = (eventIndicators, nEventIndicators);
    refuse(
        instance,
        "fmi3GetEventIndicators",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetContinuousStates: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    let _ = (continuousStates, nContinuousStates);
    refuse(
        instance,
        "fmi3GetContinuousStates",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetNominalsOfContinuousStates: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    let _ = (nominals, nContinuousStates);
    refuse(
        instance,
        "fmi3GetNominalsOfContinuousStates",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetNumberOfEventIndicators: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut usize,
) -> fmi3Status {
    let _ = (nEventIndicators,);
    refuse(
        instance,
        "fmi3GetNumberOfEventIndicators",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3GetNumberOfContinuousStates: not supported: model exchange (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    nContinuousStates: *mut usize,
) -> fmi3Status {
    let _ = (nContinuousStates,);
    refuse(
        instance,
        "fmi3GetNumberOfContinuousStates",
        "model exchange (this FMU is co-simulation only)",
    )
}

/// fmi3EnterStepMode: not supported: event mode (eventModeUsed is refused at instantiation: the instance enters Step Mode at fmi3ExitInitializationMode).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    refuse(instance, "fmi3EnterStepMode", "event mode (eventModeUsed is refused at instantiation: the instance enters Step Mode at fmi3ExitInitializationMode)")
}

/// fmi3GetOutputDerivatives: not supported: output derivatives (maxOutputDerivativeOrder = 0).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let _ = (valueReferences, nValueReferences, orders, values, nValues);
    refuse(
        instance,
        "fmi3GetOutputDerivatives",
        "output derivatives (maxOutputDerivativeOrder = 0)",
    )
}

/// fmi3ActivateModelPartition: not supported: scheduled execution (this FMU is co-simulation only).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3ActivateModelPartition(
    instance: fmi3Instance,
    clockReference: fmi3ValueReference,
    activationTime: fmi3Float64,
) -> fmi3Status {
    let _ = (clockReference, activationTime);
    refuse(
        instance,
        "fmi3ActivateModelPartition",
        "scheduled execution (this FMU is co-simulation only)",
    )
}
