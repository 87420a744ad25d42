//! Functions this FMU does not provide (directional derivatives, input and output
//! derivatives); each fails with a message saying why.

use super::*;

/// # Safety
/// See [`call`].
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            mask::DIRECTIONAL_DERIVATIVE,
            |inst| {
                fail(inst, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=\"false\")")
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            mask::SET_REAL_INPUT_DERIVATIVES,
            |inst| {
                fail(
                    inst,
                    "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=\"false\")",
                )
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            mask::GET_REAL_OUTPUT_DERIVATIVES,
            |inst| {
                fail(
                    inst,
                    "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=\"0\")",
                )
            },
        )
    }
}
