/* The FMU's life: instantiate, initialise, terminate, reset, free; and the FMI 2.0
 * functions this FMU does not offer (each says so in fmi2Error with a logged message). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_instance.h"

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
    (void)visible;
    if (functions == NULL) return NULL;
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.cb = *functions;
    snprintf(probe.name, sizeof probe.name, "%s", name ? name : "pmsm_fcs");
    if (type != fmi2CoSimulation) {
        fmu_fail(&probe, "fmi2Instantiate: fmuType = %d is not allowed: this FMU is for "
                 "co-simulation only (fmi2CoSimulation)", (int)type);
        return NULL;
    }
    char file_guid[64], why[512];
    if (fmu_read_parameters(resources, probe.exported, file_guid, sizeof file_guid, why,
                            sizeof why) != 0) {
        fmu_fail(&probe, "fmi2Instantiate: %s", why);
        return NULL;
    }
    if (guid == NULL || strcmp(guid, file_guid) != 0) {
        fmu_fail(&probe, "fmi2Instantiate: fmuGUID = '%s' is not allowed: expected '%s', the "
                 "GUID of this FMU's resources (modelDescription.xml and binary differ)",
                 guid ? guid : "(null)", file_guid);
        return NULL;
    }
    Instance *in = functions->allocateMemory ? functions->allocateMemory(1, sizeof *in)
                                             : calloc(1, sizeof *in);
    if (in == NULL) {
        fmu_fail(&probe, "fmi2Instantiate: out of memory");
        return NULL;
    }
    *in = probe;
    in->logging_on = logging_on;
    memcpy(in->v, in->exported, sizeof in->v);
    in->mode = MODE_INSTANTIATED;
    fmu_outputs_from_state0(in);
    fmu_debug(in, "instantiated with pmsm-fcs C API %s", pmsm_fcs_version());
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return;
    if (in->cb.freeMemory) in->cb.freeMemory(in);
    else free(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (n > 0 && categories == NULL)
        return fmu_fail(in, "fmi2SetDebugLogging: categories is NULL with n = %zu", n);
    for (size_t i = 0; i < n; i++) {
        const char *cat = categories[i] ? categories[i] : "(null)";
        if (strcmp(cat, "logEvents") != 0 && strcmp(cat, "logStatusError") != 0)
            return fmu_fail(in, "fmi2SetDebugLogging: category '%s' is not allowed: expected "
                            "logEvents or logStatusError", cat);
    }
    in->logging_on = on;
    return fmi2OK;
}

static fmi2Status expect_mode(Instance *in, const char *fn, Mode a, Mode b) {
    if (in->mode == a || in->mode == b) return fmi2OK;
    return fmu_fail(in, "%s: not allowed in %s mode", fn, MODE_NAMES[in->mode]);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined,
                               fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                               fmi2Real stop) {
    (void)tolerance_defined, (void)tolerance, (void)start, (void)stop_defined, (void)stop;
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    return expect_mode(in, "fmi2SetupExperiment", MODE_INSTANTIATED, MODE_INSTANTIATED);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (expect_mode(in, "fmi2EnterInitializationMode", MODE_INSTANTIATED, MODE_INSTANTIATED))
        return fmi2Error;
    in->mode = MODE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (expect_mode(in, "fmi2ExitInitializationMode", MODE_INIT, MODE_INIT)) return fmi2Error;
    if (fmu_build_controller(in) != fmi2OK) return fmi2Error;
    fmu_outputs_from_state0(in);
    in->mode = MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (expect_mode(in, "fmi2Terminate", MODE_STEP, MODE_INIT)) return fmi2Error;
    in->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    memcpy(in->v, in->exported, sizeof in->v);
    in->mode = MODE_INSTANTIATED;
    fmu_outputs_from_state0(in);
    return fmi2OK;
}

/* -- not offered: the capability flags in modelDescription.xml say so -------------------- */

#define NOT_OFFERED(fn, why)                                                                \
    Instance *in = (Instance *)c;                                                           \
    if (in == NULL) return fmi2Error;                                                       \
    return fmu_fail(in, fn ": not supported by this FMU (" why ")");

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    NOT_OFFERED("fmi2GetFMUstate", "canGetAndSetFMUstate is false")
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    NOT_OFFERED("fmi2SetFMUstate", "canGetAndSetFMUstate is false")
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    NOT_OFFERED("fmi2FreeFMUstate", "canGetAndSetFMUstate is false")
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s, (void)n;
    NOT_OFFERED("fmi2SerializedFMUstateSize", "canSerializeFMUstate is false")
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s, (void)b, (void)n;
    NOT_OFFERED("fmi2SerializeFMUstate", "canSerializeFMUstate is false")
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) {
    (void)s, (void)b, (void)n;
    NOT_OFFERED("fmi2DeSerializeFMUstate", "canSerializeFMUstate is false")
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    NOT_OFFERED("fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false")
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_OFFERED("fmi2SetRealInputDerivatives", "canInterpolateInputs is false")
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_OFFERED("fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0")
}
fmi2Status fmi2CancelStep(fmi2Component c) {
    NOT_OFFERED("fmi2CancelStep", "doStep never runs asynchronously")
}

/* doStep always completes before it returns: there is no pending step to ask about. */
#define NO_STATUS(fn, T)                                                                    \
    fmi2Status fn(fmi2Component c, const fmi2StatusKind s, T *value) {                      \
        (void)s, (void)value;                                                               \
        Instance *in = (Instance *)c;                                                       \
        if (in == NULL) return fmi2Error;                                                   \
        return fmi2Discard;                                                                 \
    }
NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetRealStatus, fmi2Real)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetBooleanStatus, fmi2Boolean)
NO_STATUS(fmi2GetStringStatus, fmi2String)
