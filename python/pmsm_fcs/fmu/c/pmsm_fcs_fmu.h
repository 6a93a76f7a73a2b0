/*
 * The pmsm-fcs FMU (FMI 2.0 co-simulation): the current controller of the C API
 * (pmsm_fcs.h) behind the fmi2* functions. One doStep of `controller.ts` is one control
 * period (docs/spec.md, "FMU"). Built into binaries/<platform>/pmsm_fcs_fmu.<so|dll|dylib>
 * with libpmsm_fcs_capi linked in statically; see build.sh beside this file.
 *
 * The variable table below is the one description of the FMU's variables: the exporter
 * (python/pmsm_fcs/fmu) reads it from the built library through
 * pmsm_fcs_fmu_variable()/pmsm_fcs_fmu_type() to write modelDescription.xml, so the XML
 * and the binary cannot disagree.
 */
#ifndef PMSM_FCS_FMU_H
#define PMSM_FCS_FMU_H

#include <stddef.h>
#include <stdint.h>

#include "pmsm_fcs.h"

#if defined(_WIN32)
#define PMSM_FCS_FMU_EXPORT __declspec(dllexport)
#else
#define PMSM_FCS_FMU_EXPORT __attribute__((visibility("default")))
#endif

/* Base types of the variables (the element of <ScalarVariable>). */
enum { FMU_REAL = 0, FMU_INTEGER = 1, FMU_BOOLEAN = 2, FMU_ENUMERATION = 3 };

/* The value references: each is the variable's index in the table (variables.c). */
enum {
    VR_I_D, VR_I_Q, VR_THETA_E, VR_W_E, VR_I_D_REF, VR_I_Q_REF,
    VR_STATE, VR_S_A, VR_S_B, VR_S_C, VR_COST, VR_LIMITED, VR_FAULT, VR_BUDGET_HIT,
    VR_RS, VR_LD, VR_LQ, VR_PSI_F, VR_P, VR_J, VR_B, VR_VDC, VR_I_MAX,
    VR_STRATEGY, VR_HORIZON, VR_COST_KIND, VR_IM_COST, VR_LAMBDA_SW, VR_NODE_BUDGET,
    VR_TS, VR_ANGLE_OFFSET, VR_STATE0,
    VR_BEAM_WIDTH, VR_RELAXED_BOUND, /* added last: the earlier value references keep
                                        their numbers */
    FMU_N_VARIABLES
};

/* One scalar variable, as modelDescription.xml states it. */
typedef struct PmsmFcsFmuVariable {
    const char *name;
    uint32_t type;            /* FMU_REAL, ... */
    const char *causality;    /* "input", "output" or "parameter" */
    const char *variability;  /* "continuous", "discrete" or "fixed" */
    const char *declared_type; /* the enumeration's type name, else NULL */
    const char *unit;         /* NULL: none */
    const char *description;
} PmsmFcsFmuVariable;

/* An enumeration type: items[i] is the name of value i (the C API's numbering). */
typedef struct PmsmFcsFmuType {
    const char *name;
    const char *description;
    uint32_t n_items;
    const char *const *items;
} PmsmFcsFmuType;

/* The table, for the exporter: NULL past the end. */
PMSM_FCS_FMU_EXPORT const PmsmFcsFmuVariable *pmsm_fcs_fmu_variable(uint32_t vr);
PMSM_FCS_FMU_EXPORT const PmsmFcsFmuType *pmsm_fcs_fmu_type(uint32_t index);
/* The version of the C API linked in (pmsm_fcs_version()). */
PMSM_FCS_FMU_EXPORT const char *pmsm_fcs_fmu_capi_version(void);

/* Internal: the enumeration type of a variable (NULL if not an enumeration). */
const PmsmFcsFmuType *fmu_type_of(uint32_t vr);

/* Reads `<resources>/parameters.txt` (lines `name = value`, `guid = ...`): the parameter
 * values the exporter chose. `values` gets one entry per parameter named; `guid` the
 * GUID. Returns 0, or writes why not into `why` (capacity `n_why`) and returns -1. */
int fmu_read_parameters(const char *resource_uri, double values[FMU_N_VARIABLES],
                        char *guid, size_t n_guid, char *why, size_t n_why);

#endif /* PMSM_FCS_FMU_H */
