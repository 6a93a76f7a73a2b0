/* Internal to the FMU: one instance, and the helpers both fmi2*.c files use. */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include "fmi2Functions.h"
#include "pmsm_fcs_fmu.h"

typedef enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_TERMINATED, MODE_ERROR } Mode;

typedef struct {
    PmsmFcsController ctrl;
    double v[FMU_N_VARIABLES];        /* every variable's value, by value reference */
    double exported[FMU_N_VARIABLES]; /* the parameters of resources/parameters.txt */
    uint8_t sequence[PMSM_FCS_MAX_HORIZON];
    size_t sequence_len;               /* of the last decision: sphere's warm start */
    Mode mode;
    int logging_on;
    char name[128];
    fmi2CallbackFunctions cb;
} Instance;

/* A step is one period: the step size must be ts up to this relative difference. */
#define STEP_TOLERANCE 1e-9

extern const char *const MODE_NAMES[];

/* Logs an error (always) naming what was wrong, enters error mode, returns fmi2Error. */
fmi2Status fmu_fail(Instance *in, const char *fmt, ...);
/* Logs a debug message when logging is on. */
void fmu_debug(const Instance *in, const char *fmt, ...);
/* The outputs before the first step: state0, its legs, no decision yet. */
void fmu_outputs_from_state0(Instance *in);
/* Builds the controller from the parameters; fmi2Error with the C API's message if not. */
fmi2Status fmu_build_controller(Instance *in);

#endif /* FMU_INSTANCE_H */
