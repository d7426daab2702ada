/* The benchmark's C fixture: the least a hand-written C FMU can do
 * for the same pass-through as the Rust floor block BenchPassThrough
 * (tools/fmu-bench/floor): y1 = u1, y2 = u2, value references 0..3 in the
 * same order, and the same checks on every call that the Rust runtime makes:
 *   - the component pointer is not NULL and carries the live magic number;
 *   - the call is legal in the instance's state (one bit test in a table,
 *     FMI 2.0.4 section 4.2.4);
 *   - every value reference exists, is a Real and, for fmi2SetReal, is an
 *     input; NULL arrays only for n = 0;
 *   - every value set is finite, and all are checked before any is written;
 *   - fmi2DoStep: h > 0, t is the end of the previous step (relative
 *     tolerance 1e-9), t + h does not pass the stop time, and every value
 *     computed over the step is finite;
 * and on a failed check the instance moves to Error and the logger (if any)
 * gets one message, formatted only then. Only the functions the harness
 * calls are exported. Written for this project; not a general FMU. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_functions.h"

#define EXPORT __attribute__((visibility("default")))

/* Must equal C_FIXTURE_GUID in tools/fmu-bench/src/lib.rs. */
static const char GUID[] = "{impact-fmu-bench-passthrough-c}";
static const unsigned long long MAGIC = 0x43504153534e4f43ull; /* live component */
static const double TIME_TOLERANCE = 1e-9;

enum State { INSTANTIATED, INIT_MODE, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE, FATAL_STATE };
#define BIT(s) (1u << (s))
#define ALLOW_SET (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(STEP_COMPLETE))
#define ALLOW_GET (BIT(INIT_MODE) | BIT(STEP_COMPLETE) | BIT(STEP_FAILED) | BIT(TERMINATED) | BIT(ERROR_STATE))
#define ALLOW_STEP BIT(STEP_COMPLETE)

enum Causality { INPUT, OUTPUT };
#define NVARS 4u
static const enum Causality CAUSALITY[NVARS] = {INPUT, INPUT, OUTPUT, OUTPUT};

typedef struct {
    unsigned long long magic;
    enum State state;
    double values[NVARS]; /* u1, u2, y1, y2 */
    double time, stop_time;
    int stop_defined;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char name[64];
} Instance;

static Instance *live(fmi2Component c) {
    Instance *i = (Instance *)c;
    return (i != NULL && i->magic == MAGIC) ? i : NULL;
}

/* The failure path: Error state and one logger message. */
static fmi2Status fail(Instance *i, const char *function, const char *what, double value) {
    if (i->state != FATAL_STATE) i->state = ERROR_STATE;
    if (i->logger) {
        char text[160];
        snprintf(text, sizeof text, "%s: %s (%g)", function, what, value);
        i->logger(i->environment, i->name, fmi2Error, "logStatusError", "%s", text);
    }
    return fmi2Error;
}

static int allowed(const Instance *i, unsigned mask) { return (mask & BIT(i->state)) != 0; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean logging) {
    (void)resources, (void)visible, (void)logging;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) return NULL;
    Instance *i = calloc(1, sizeof *i);
    if (i == NULL) return NULL;
    i->magic = MAGIC;
    i->state = INSTANTIATED;
    i->logger = functions ? functions->logger : NULL;
    i->environment = functions ? functions->componentEnvironment : NULL;
    snprintf(i->name, sizeof i->name, "%s", name ? name : "?");
    return i;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *i = live(c);
    if (i == NULL) return;
    i->magic = 0;
    free(i);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined, (void)tol;
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, BIT(INSTANTIATED))) return fail(i, "fmi2SetupExperiment", "illegal call in this state", i->state);
    if (!isfinite(start)) return fail(i, "fmi2SetupExperiment", "startTime is not finite", start);
    if (stop_defined && !(stop >= start)) return fail(i, "fmi2SetupExperiment", "stopTime before startTime", stop);
    i->time = start;
    i->stop_defined = stop_defined != 0;
    i->stop_time = stop;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, BIT(INSTANTIATED))) return fail(i, "fmi2EnterInitializationMode", "illegal call", i->state);
    i->state = INIT_MODE;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, BIT(INIT_MODE))) return fail(i, "fmi2ExitInitializationMode", "illegal call", i->state);
    i->values[2] = i->values[0];
    i->values[3] = i->values[1];
    i->state = STEP_COMPLETE;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, BIT(STEP_COMPLETE) | BIT(STEP_FAILED))) return fail(i, "fmi2Terminate", "illegal call", i->state);
    i->state = TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, ALLOW_SET)) return fail(i, "fmi2SetReal", "illegal call in this state", i->state);
    if (n > 0 && (vr == NULL || value == NULL)) return fail(i, "fmi2SetReal", "NULL array", (double)n);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVARS) return fail(i, "fmi2SetReal", "unknown value reference", vr[k]);
        if (CAUSALITY[vr[k]] != INPUT) return fail(i, "fmi2SetReal", "not an input", vr[k]);
        if (!isfinite(value[k])) return fail(i, "fmi2SetReal", "value is not finite", value[k]);
    }
    for (size_t k = 0; k < n; k++) i->values[vr[k]] = value[k];
    /* Direct feedthrough: the outputs follow the inputs at once. */
    i->values[2] = i->values[0];
    i->values[3] = i->values[1];
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, ALLOW_GET)) return fail(i, "fmi2GetReal", "illegal call in this state", i->state);
    if (n > 0 && (vr == NULL || value == NULL)) return fail(i, "fmi2GetReal", "NULL array", (double)n);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVARS) return fail(i, "fmi2GetReal", "unknown value reference", vr[k]);
        value[k] = i->values[vr[k]];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    (void)no_set_prior;
    Instance *i = live(c);
    if (i == NULL) return fmi2Error;
    if (!allowed(i, ALLOW_STEP)) return fail(i, "fmi2DoStep", "illegal call in this state", i->state);
    if (!(h > 0.0) || isinf(h)) return fail(i, "fmi2DoStep", "communicationStepSize is not > 0", h);
    double scale = fabs(i->time) > 1.0 ? fabs(i->time) : 1.0;
    if (!isfinite(t) || fabs(t - i->time) > TIME_TOLERANCE * scale)
        return fail(i, "fmi2DoStep", "currentCommunicationPoint is not the end of the previous step", t);
    double end = t + h;
    if (i->stop_defined) {
        double stop_scale = fabs(i->stop_time) > 1.0 ? fabs(i->stop_time) : 1.0;
        if (end > i->stop_time + TIME_TOLERANCE * stop_scale) return fail(i, "fmi2DoStep", "passes stopTime", end);
    }
    /* Definition of the pass-through. */
    i->values[2] = i->values[0];
    i->values[3] = i->values[1];
    i->time = end;
    if (!isfinite(i->values[2]) || !isfinite(i->values[3]))
        return fail(i, "fmi2DoStep", "an output became non-finite over the step", i->values[2] + i->values[3]);
    return fmi2OK;
}
