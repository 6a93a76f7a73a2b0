/* The fmi2* functions of the pmsm-fcs FMU (co-simulation), over the C API.
 *
 * Timing (docs/spec.md, "FMU"): doStep(t_k, ts) reads the inputs measured at t_k, decides
 * with u(k) = the `state` output it holds (state0 before the first step), and leaves in
 * `state` the decision u(k+1), to apply during [t_{k+1}, t_{k+2}), as the controller's
 * delay compensation expects. Sphere decoding is warm-started with the previous decision's
 * sequence, as pmsm_fcs.Controller.decide(..., previous=...) is. Every misuse (a call in
 * the wrong mode, an unknown value reference, a bad parameter, a step size other than ts)
 * logs a message naming it and returns fmi2Error; nothing here can crash on it. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_instance.h"

const char *const MODE_NAMES[] = {"instantiated", "initialization", "step", "terminated",
                                  "error"};

static void log_message(const Instance *in, fmi2Status status, const char *category,
                        const char *fmt, va_list ap) {
    if (in->cb.logger == NULL) return;
    char text[768], escaped[1536];
    vsnprintf(text, sizeof text, fmt, ap);
    /* The logger takes a printf format: a '%' in the text is doubled. */
    size_t k = 0;
    for (const char *s = text; *s && k + 2 < sizeof escaped; s++) {
        if (*s == '%') escaped[k++] = '%';
        escaped[k++] = *s;
    }
    escaped[k] = 0;
    in->cb.logger(in->cb.componentEnvironment, in->name, status, category, escaped);
}

fmi2Status fmu_fail(Instance *in, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    log_message(in, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
    in->mode = MODE_ERROR;
    return fmi2Error;
}

void fmu_debug(const Instance *in, const char *fmt, ...) {
    if (!in->logging_on) return;
    va_list ap;
    va_start(ap, fmt);
    log_message(in, fmi2OK, "logEvents", fmt, ap);
    va_end(ap);
}

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean", "Enumeration"};

/* `state` and its legs s_a, s_b, s_c (bit 0, 1, 2 of pmsm_fcs_state_legs). */
static void set_state(Instance *in, uint32_t state) {
    uint32_t legs = 0;
    pmsm_fcs_state_legs(state, &legs);
    in->v[VR_STATE] = state;
    in->v[VR_S_A] = legs & 1;
    in->v[VR_S_B] = (legs >> 1) & 1;
    in->v[VR_S_C] = (legs >> 2) & 1;
}

void fmu_outputs_from_state0(Instance *in) {
    set_state(in, (uint32_t)in->v[VR_STATE0]);
    in->v[VR_COST] = 0.0;
    in->v[VR_LIMITED] = in->v[VR_FAULT] = in->v[VR_BUDGET_HIT] = 0.0;
    in->sequence_len = 0;
}

/* Checks a get (`set` = 0) or set of value reference `vr` as type `type`; 0 if allowed. */
static int check_access(Instance *in, const char *fn, fmi2ValueReference vr, uint32_t type,
                        int set) {
    if (vr >= FMU_N_VARIABLES) {
        fmu_fail(in, "%s: value reference %u is not allowed: this FMU has value references 0 to %u",
             fn, (unsigned)vr, FMU_N_VARIABLES - 1);
        return -1;
    }
    const PmsmFcsFmuVariable *var = pmsm_fcs_fmu_variable(vr);
    uint32_t base = var->type == FMU_ENUMERATION ? FMU_INTEGER : var->type;
    if (base != type) {
        fmu_fail(in, "%s: value reference %u (%s) is not allowed: it is %s %s", fn, (unsigned)vr,
             var->name, strchr("RB", TYPE_NAMES[var->type][0]) ? "a" : "an",
             TYPE_NAMES[var->type]);
        return -1;
    }
    if (!set) return 0;
    if (strcmp(var->causality, "output") == 0) {
        fmu_fail(in, "%s: %s is an output and cannot be set", fn, var->name);
        return -1;
    }
    int parameter = strcmp(var->causality, "parameter") == 0;
    int settable = parameter ? in->mode == MODE_INSTANTIATED || in->mode == MODE_INIT
                             : in->mode != MODE_TERMINATED && in->mode != MODE_ERROR;
    if (!settable) {
        fmu_fail(in, "%s: %s cannot be set in %s mode%s", fn, var->name, MODE_NAMES[in->mode],
             parameter ? " (a fixed parameter is set before fmi2ExitInitializationMode)" : "");
        return -1;
    }
    return 0;
}

#define CHECK_ARRAYS(fn)                                                                    \
    Instance *in = (Instance *)c;                                                           \
    if (in == NULL) return fmi2Error;                                                       \
    if (nvr > 0 && (vr == NULL || value == NULL))                                           \
        return fmu_fail(in, fn ": vr or value is NULL with nvr = %zu", nvr);

/* The getters of the three types this FMU has; each value is kept as a double. */
#define AS_REAL(x) (x)
#define AS_INTEGER(x) ((fmi2Integer)(x))
#define AS_BOOLEAN(x) ((x) != 0.0 ? fmi2True : fmi2False)
#define GETTER(fn, T, base, convert)                                                        \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, T value[]) {  \
        CHECK_ARRAYS(#fn)                                                                   \
        for (size_t i = 0; i < nvr; i++) {                                                  \
            if (check_access(in, #fn, vr[i], base, 0)) return fmi2Error;                    \
            value[i] = convert(in->v[vr[i]]);                                               \
        }                                                                                   \
        return fmi2OK;                                                                      \
    }
GETTER(fmi2GetReal, fmi2Real, FMU_REAL, AS_REAL)
GETTER(fmi2GetInteger, fmi2Integer, FMU_INTEGER, AS_INTEGER)
GETTER(fmi2GetBoolean, fmi2Boolean, FMU_BOOLEAN, AS_BOOLEAN)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    CHECK_ARRAYS("fmi2GetString")
    if (nvr > 0) return fmu_fail(in, "fmi2GetString: value reference %u is not allowed: this "
                             "FMU has no String variable", (unsigned)vr[0]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK_ARRAYS("fmi2SetReal")
    for (size_t i = 0; i < nvr; i++) {
        if (check_access(in, "fmi2SetReal", vr[i], FMU_REAL, 1)) return fmi2Error;
        in->v[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    CHECK_ARRAYS("fmi2SetInteger")
    for (size_t i = 0; i < nvr; i++) {
        if (check_access(in, "fmi2SetInteger", vr[i], FMU_INTEGER, 1)) return fmi2Error;
        const PmsmFcsFmuType *t = fmu_type_of(vr[i]);
        if (t != NULL && (value[i] < 0 || (uint32_t)value[i] >= t->n_items))
            return fmu_fail(in, "fmi2SetInteger: %s = %d is not allowed: expected 0 to %u (%s)",
                        pmsm_fcs_fmu_variable(vr[i])->name, (int)value[i], t->n_items - 1,
                        t->name);
        if (vr[i] == VR_STATE0 && (value[i] < 0 || value[i] > 7))
            return fmu_fail(in, "fmi2SetInteger: state0 = %d is not allowed: expected a switching "
                        "state 0 to 7", (int)value[i]);
        if (value[i] < 0)
            return fmu_fail(in, "fmi2SetInteger: %s = %d is not allowed: expected a number >= 0",
                        pmsm_fcs_fmu_variable(vr[i])->name, (int)value[i]);
        in->v[vr[i]] = value[i];
    }
    fmu_outputs_from_state0(in);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    CHECK_ARRAYS("fmi2SetBoolean")
    for (size_t i = 0; i < nvr; i++) {
        if (check_access(in, "fmi2SetBoolean", vr[i], FMU_BOOLEAN, 1)) return fmi2Error;
        in->v[vr[i]] = value[i] ? 1.0 : 0.0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    CHECK_ARRAYS("fmi2SetString")
    if (nvr > 0) return fmu_fail(in, "fmi2SetString: value reference %u is not allowed: this "
                             "FMU has no String variable", (unsigned)vr[0]);
    return fmi2OK;
}

fmi2Status fmu_build_controller(Instance *in) {
    const double *v = in->v;
    /* resources/parameters.txt may have been edited: an integer parameter must be one. */
    for (uint32_t vr = 0; vr < FMU_N_VARIABLES; vr++) {
        const PmsmFcsFmuVariable *var = pmsm_fcs_fmu_variable(vr);
        int integer = var->type != FMU_REAL && strcmp(var->causality, "parameter") == 0;
        if (integer && !(v[vr] >= 0 && v[vr] <= 2147483647.0 && v[vr] == floor(v[vr])))
            return fmu_fail(in, "fmi2ExitInitializationMode: %s = %g is not allowed: expected "
                            "an integer from 0 to 2147483647", var->name, v[vr]);
    }
    PmsmFcsMotorParams m = {v[VR_RS], v[VR_LD], v[VR_LQ], v[VR_PSI_F], (uint32_t)v[VR_P],
                            v[VR_J], v[VR_B], v[VR_VDC], v[VR_I_MAX]};
    PmsmFcsConfig cfg;
    pmsm_fcs_config_default(&cfg);
    cfg.strategy = (uint32_t)v[VR_STRATEGY];
    cfg.horizon = (uint32_t)v[VR_HORIZON];
    cfg.cost = (uint32_t)v[VR_COST_KIND];
    cfg.im_cost = (uint32_t)v[VR_IM_COST];
    cfg.node_budget = (uint32_t)v[VR_NODE_BUDGET];
    cfg.beam_width = (uint32_t)v[VR_BEAM_WIDTH];
    cfg.relaxed_bound = v[VR_RELAXED_BOUND] != 0.0;
    cfg.ts = v[VR_TS];
    cfg.lambda_sw = v[VR_LAMBDA_SW];
    cfg.angle_offset = v[VR_ANGLE_OFFSET];
    PmsmFcsError err;
    if (pmsm_fcs_controller_init(&in->ctrl, &m, &cfg, &err) != PMSM_FCS_OK)
        return fmu_fail(in, "fmi2ExitInitializationMode: a parameter is not allowed: %s "
                    "(the FMU's names: motor.<name>, controller.<name>)", err.message);
    uint32_t horizon = 0;
    pmsm_fcs_controller_horizon(&in->ctrl, &horizon);
    fmu_debug(in, "controller built: strategy %u, horizon %u, ts %g s", cfg.strategy, horizon,
          cfg.ts);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_rollback) {
    Instance *in = (Instance *)c;
    (void)no_rollback;
    if (in == NULL) return fmi2Error;
    if (in->mode != MODE_STEP)
        return fmu_fail(in, "fmi2DoStep: not allowed in %s mode", MODE_NAMES[in->mode]);
    double ts = in->v[VR_TS];
    if (!(fabs(h - ts) <= STEP_TOLERANCE * ts))
        return fmu_fail(in, "fmi2DoStep: communicationStepSize = %.17g s is not allowed: expected "
                    "controller.ts = %.17g s (one doStep is one control period)", h, ts);
    const double *v = in->v;
    PmsmFcsMeasurement m = {v[VR_I_D], v[VR_I_Q], v[VR_THETA_E], v[VR_W_E],
                            v[VR_I_D_REF], v[VR_I_Q_REF], (uint32_t)v[VR_STATE]};
    PmsmFcsDecision d;
    PmsmFcsStatus st = pmsm_fcs_decide_warm(&in->ctrl, &m, in->sequence, in->sequence_len, &d);
    if (st != PMSM_FCS_OK)
        return fmu_fail(in, "fmi2DoStep at t = %g s: %s", t, pmsm_fcs_error_message(st));
    set_state(in, d.state);
    in->v[VR_COST] = d.cost;
    in->v[VR_LIMITED] = d.limited;
    in->v[VR_FAULT] = d.fault;
    in->v[VR_BUDGET_HIT] = d.budget_hit;
    in->sequence_len = d.sequence_len;
    memcpy(in->sequence, d.sequence, sizeof in->sequence);
    if (d.fault) fmu_debug(in, "t = %g s: an input is not finite, fault decision V%u", t, d.state);
    return fmi2OK;
}
