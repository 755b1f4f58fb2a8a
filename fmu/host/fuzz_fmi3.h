/*
 * FMI 3.0 for the fuzz harness (fuzz_fmu.c built with -DFUZZ_FMI3 against an FMI 3.0
 * FMU's sources/all3.c): the harness's fmi2 calls go to the FMU's fmi3 functions through
 * the FMI 2.0 face of fmu3_host.h, linked in rather than loaded; fz3_raw adds the calls
 * only FMI 3.0 has (array sizes, absent types, clocks, configuration and event modes).
 */
#ifndef WORMGEAR_FUZZ_FMI3_H
#define WORMGEAR_FUZZ_FMI3_H

#include "fmu_host.h"
#include "fmu3_host.h"

static FmuVariable fz3_vars[N_VARIABLES];

/* The linked FMU as the registry's only library (once per process). */
static void fz3_init(void)
{
    static int done;
    Fmu3Api *a = &fmu3_loaded[0];
    size_t i;
    if (done) return;
    done = 1;
    for (i = 0; i < N_VARIABLES; i++) {
        fz3_vars[i].vr = (fmi2ValueReference)i;
        fz3_vars[i].type = MODEL_VARIABLES[i].type == VT_ENUMERATION ? 'E' : 'R';
    }
#define FZ3_LINK(name) a->name = fmi3##name;
    FMU3_FUNCTIONS(FZ3_LINK)
#undef FZ3_LINK
    a->library = (void *)a;   /* marks the entry live; never closed */
    snprintf(a->token, sizeof(a->token), "%s", INSTANTIATION_TOKEN);
    a->vars = fz3_vars, a->nvars = N_VARIABLES;
    fmu3_n_loaded = 1;
}

/* the harness's fmi2 names (all3.c made them the inner layer's wg2_...): the FMI 2.0 face */
#undef fmi2Instantiate
#define fmi2Instantiate fmu3_instantiate
#undef fmi2FreeInstance
#define fmi2FreeInstance fmu3_free_instance
#undef fmi2SetDebugLogging
#define fmi2SetDebugLogging fmu3_set_debug_logging
#undef fmi2SetupExperiment
#define fmi2SetupExperiment fmu3_setup_experiment
#undef fmi2EnterInitializationMode
#define fmi2EnterInitializationMode fmu3_enter_initialization_mode
#undef fmi2ExitInitializationMode
#define fmi2ExitInitializationMode fmu3_exit_initialization_mode
#undef fmi2Terminate
#define fmi2Terminate fmu3_terminate
#undef fmi2Reset
#define fmi2Reset fmu3_reset
#undef fmi2GetReal
#define fmi2GetReal fmu3_get_real
#undef fmi2SetReal
#define fmi2SetReal fmu3_set_real
#undef fmi2GetInteger
#define fmi2GetInteger fmu3_get_integer
#undef fmi2SetInteger
#define fmi2SetInteger fmu3_set_integer
#undef fmi2GetBoolean
#define fmi2GetBoolean fmu3_get_boolean
#undef fmi2SetBoolean
#define fmi2SetBoolean fmu3_set_boolean
#undef fmi2GetString
#define fmi2GetString fmu3_get_string
#undef fmi2SetString
#define fmi2SetString fmu3_set_string
#undef fmi2GetFMUstate
#define fmi2GetFMUstate fmu3_get_state
#undef fmi2SetFMUstate
#define fmi2SetFMUstate fmu3_set_state
#undef fmi2FreeFMUstate
#define fmi2FreeFMUstate fmu3_free_state
#undef fmi2SerializedFMUstateSize
#define fmi2SerializedFMUstateSize fmu3_serialized_size
#undef fmi2SerializeFMUstate
#define fmi2SerializeFMUstate fmu3_serialize
#undef fmi2DeSerializeFMUstate
#define fmi2DeSerializeFMUstate fmu3_deserialize
#undef fmi2GetDirectionalDerivative
#define fmi2GetDirectionalDerivative fmu3_directional
#undef fmi2EnterEventMode
#define fmi2EnterEventMode fmu3_enter_event_mode
#undef fmi2NewDiscreteStates
#define fmi2NewDiscreteStates fmu3_new_discrete_states
#undef fmi2EnterContinuousTimeMode
#define fmi2EnterContinuousTimeMode fmu3_enter_continuous_time_mode
#undef fmi2CompletedIntegratorStep
#define fmi2CompletedIntegratorStep fmu3_completed_integrator_step
#undef fmi2SetTime
#define fmi2SetTime fmu3_set_time
#undef fmi2SetContinuousStates
#define fmi2SetContinuousStates fmu3_set_states
#undef fmi2GetDerivatives
#define fmi2GetDerivatives fmu3_get_derivatives
#undef fmi2GetEventIndicators
#define fmi2GetEventIndicators fmu3_get_event_indicators
#undef fmi2GetContinuousStates
#define fmi2GetContinuousStates fmu3_get_states
#undef fmi2GetNominalsOfContinuousStates
#define fmi2GetNominalsOfContinuousStates fmu3_get_nominals
#undef fmi2SetRealInputDerivatives
#define fmi2SetRealInputDerivatives fmu3_set_input_derivatives
#undef fmi2GetRealOutputDerivatives
#define fmi2GetRealOutputDerivatives fmu3_get_output_derivatives
#undef fmi2DoStep
#define fmi2DoStep fmu3_do_step
#undef fmi2CancelStep
#define fmi2CancelStep fmu3_cancel_step
#undef fmi2GetStatus
#define fmi2GetStatus fmu3_get_status
#undef fmi2GetRealStatus
#define fmi2GetRealStatus fmu3_get_real_status
#undef fmi2GetIntegerStatus
#define fmi2GetIntegerStatus fmu3_get_integer_status
#undef fmi2GetBooleanStatus
#define fmi2GetBooleanStatus fmu3_get_boolean_status
#undef fmi2GetStringStatus
#define fmi2GetStringStatus fmu3_get_string_status

#endif
