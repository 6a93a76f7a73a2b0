/* The FMU's variables: names, types, causality and units (pmsm_fcs_fmu.h). */
#include <string.h>

#include "pmsm_fcs_fmu.h"

/* Item i has value i: PMSM_FCS_STRATEGY_*, PMSM_FCS_COST_*, PMSM_FCS_IM_COST_*. */
static const char *const STRATEGIES[] = {"single", "full", "im", "bnb", "sphere"};
static const char *const COSTS[] = {"l1", "l2"};
static const char *const IM_COSTS[] = {"terminal", "accumulated"};

static const PmsmFcsFmuType TYPES[] = {
    {"Strategy", "the search (spec §5): single-step, full enumeration, the paper's "
                 "improved multi-step, branch and bound, sphere decoding", 5, STRATEGIES},
    {"Cost", "the stage cost's error measure: l1 |e_d| + |e_q| (the paper's), l2 the "
             "squared error", 2, COSTS},
    {"ImCost", "what IM compares: the last level's stage cost, or the sum along the path",
     2, IM_COSTS},
};

#define IN(name, unit, what) {name, FMU_REAL, "input", "continuous", NULL, unit, what}
#define OUT(name, type, what) {name, type, "output", "discrete", NULL, NULL, what}
#define PAR(name, type, unit, what) {name, type, "parameter", "fixed", NULL, unit, what}
#define ENUM(name, decl, what) {name, FMU_ENUMERATION, "parameter", "fixed", decl, NULL, what}

static const PmsmFcsFmuVariable VARIABLES[FMU_N_VARIABLES] = {
    [VR_I_D] = IN("i_d", "A", "measured d-axis current at the step's start"),
    [VR_I_Q] = IN("i_q", "A", "measured q-axis current at the step's start"),
    [VR_THETA_E] = IN("theta_e", "rad", "electrical rotor angle at the step's start"),
    [VR_W_E] = IN("w_e", "rad/s", "electrical speed at the step's start"),
    [VR_I_D_REF] = IN("i_d_ref", "A", "d-axis current reference"),
    [VR_I_Q_REF] = IN("i_q_ref", "A", "q-axis current reference"),
    [VR_STATE] = OUT("state", FMU_INTEGER,
                     "switching state 0-7 to apply during the next period (spec §2 order); "
                     "state0 before the first step"),
    [VR_S_A] = OUT("s_a", FMU_INTEGER, "leg a of state: 1 upper switch on, 0 lower"),
    [VR_S_B] = OUT("s_b", FMU_INTEGER, "leg b of state"),
    [VR_S_C] = OUT("s_c", FMU_INTEGER, "leg c of state"),
    [VR_COST] = OUT("cost", FMU_REAL,
                    "the objective minimised at state (+inf when limited or fault; 0 before "
                    "the first step)"),
    [VR_LIMITED] = OUT("limited", FMU_BOOLEAN,
                       "every candidate broke the current limit (spec §4)"),
    [VR_FAULT] = OUT("fault", FMU_BOOLEAN, "an input was not finite: nothing evaluated"),
    [VR_BUDGET_HIT] = OUT("budget_hit", FMU_BOOLEAN,
                          "sphere decoding stopped at its node budget"),
    [VR_RS] = PAR("motor.rs", FMU_REAL, "Ohm", "stator resistance"),
    [VR_LD] = PAR("motor.ld", FMU_REAL, "H", "d-axis inductance"),
    [VR_LQ] = PAR("motor.lq", FMU_REAL, "H", "q-axis inductance"),
    [VR_PSI_F] = PAR("motor.psi_f", FMU_REAL, "Wb", "permanent-magnet flux linkage"),
    [VR_P] = PAR("motor.p", FMU_INTEGER, NULL, "pole pairs"),
    [VR_J] = PAR("motor.j", FMU_REAL, "kg.m2", "rotor inertia"),
    [VR_B] = PAR("motor.b", FMU_REAL, "N.m.s", "viscous friction"),
    [VR_VDC] = PAR("motor.vdc", FMU_REAL, "V", "DC-link voltage"),
    [VR_I_MAX] = PAR("motor.i_max", FMU_REAL, "A", "limit on |i_d| and |i_q| (paper eq. 9)"),
    [VR_STRATEGY] = ENUM("controller.strategy", "Strategy", "the search"),
    [VR_HORIZON] = PAR("controller.horizon", FMU_INTEGER, NULL,
                       "prediction horizon (0: the strategy's default)"),
    [VR_COST_KIND] = ENUM("controller.cost", "Cost", "the stage cost's error measure"),
    [VR_IM_COST] = ENUM("controller.im_cost", "ImCost", "what IM compares"),
    [VR_LAMBDA_SW] = PAR("controller.lambda_sw", FMU_REAL, NULL,
                         "weight per leg transition (spec §4)"),
    [VR_NODE_BUDGET] = PAR("controller.node_budget", FMU_INTEGER, NULL,
                           "sphere decoding's stage-cost evaluations per decision (0: default)"),
    [VR_TS] = PAR("controller.ts", FMU_REAL, "s",
                  "control period: the only communication step size accepted"),
    [VR_ANGLE_OFFSET] = PAR("controller.angle_offset", FMU_REAL, NULL,
                            "extra fraction of a period in the rotation angle (spec §3)"),
    [VR_STATE0] = PAR("state0", FMU_INTEGER, NULL, "the state applied before the first step"),
    [VR_BEAM_WIDTH] = PAR("controller.beam_width", FMU_INTEGER, NULL,
                          "sphere decoding's beam: nodes per level of its first radius (0: none)"),
    [VR_RELAXED_BOUND] = PAR("controller.relaxed_bound", FMU_BOOLEAN, NULL,
                             "sphere decoding adds Geyer and Quevedo's relaxed cost-to-go "
                             "(spec §5, off by default)"),
};

const PmsmFcsFmuVariable *pmsm_fcs_fmu_variable(uint32_t vr) {
    return vr < FMU_N_VARIABLES ? &VARIABLES[vr] : NULL;
}

const PmsmFcsFmuType *pmsm_fcs_fmu_type(uint32_t index) {
    return index < sizeof TYPES / sizeof TYPES[0] ? &TYPES[index] : NULL;
}

const PmsmFcsFmuType *fmu_type_of(uint32_t vr) {
    if (vr >= FMU_N_VARIABLES || VARIABLES[vr].declared_type == NULL) return NULL;
    for (size_t i = 0; i < sizeof TYPES / sizeof TYPES[0]; i++) {
        if (strcmp(TYPES[i].name, VARIABLES[vr].declared_type) == 0) return &TYPES[i];
    }
    return NULL;
}

const char *pmsm_fcs_fmu_capi_version(void) { return pmsm_fcs_version(); }
