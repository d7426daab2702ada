/* Checks that a pass-through binary makes the checks the benchmark's floor
 * comparison assumes (tools/fmu-bench/c/passthrough_fmu.c's header): run.sh
 * runs it on the C fixture and on the Rust floor before timing them, so the
 * two are compared doing the same work. Value references: u1 = 0, u2 = 1,
 * y1 = 2, y2 = 3.
 *
 * usage: same_checks BINARY.so GUID RESOURCE_DIR   (exit 0: every check held) */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_functions.h"

static int failures;
#define EXPECT(cond, what)                                                   \
    do {                                                                     \
        if (!(cond)) {                                                       \
            fprintf(stderr, "same_checks: %s: FAILED: %s\n", so, what);      \
            failures++;                                                      \
        }                                                                    \
    } while (0)

static void quiet(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e, (void)n, (void)s, (void)c, (void)m;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: same_checks BINARY.so GUID RESOURCE_DIR\n");
        return 2;
    }
    const char *so = argv[1], *guid = argv[2];
    char uri[4096];
    snprintf(uri, sizeof uri, "file://%s", argv[3]);
    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "same_checks: %s\n", dlerror()); return 2; }
    fmi2InstantiateTYPE instantiate = (fmi2InstantiateTYPE)dlsym(lib, "fmi2Instantiate");
    fmi2FreeInstanceTYPE free_instance = (fmi2FreeInstanceTYPE)dlsym(lib, "fmi2FreeInstance");
    fmi2SetupExperimentTYPE setup = (fmi2SetupExperimentTYPE)dlsym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE enter = (fmi2EnterInitializationModeTYPE)dlsym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE exit_init = (fmi2ExitInitializationModeTYPE)dlsym(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE set_real = (fmi2SetRealTYPE)dlsym(lib, "fmi2SetReal");
    fmi2GetRealTYPE get_real = (fmi2GetRealTYPE)dlsym(lib, "fmi2GetReal");
    fmi2DoStepTYPE do_step = (fmi2DoStepTYPE)dlsym(lib, "fmi2DoStep");
    if (!instantiate || !free_instance || !setup || !enter || !exit_init || !set_real || !get_real || !do_step) {
        fprintf(stderr, "same_checks: %s: a function is missing\n", so);
        return 2;
    }
    const fmi2CallbackFunctions cb = {quiet, NULL, NULL, NULL, NULL};
    const fmi2ValueReference in[2] = {0, 1}, out[2] = {2, 3}, unknown = 99, output = 2;
    double u[2] = {1.5, -2.5}, y[2] = {0, 0}, nan = NAN;

    EXPECT(instantiate("x", fmi2CoSimulation, "{not-the-guid}", uri, &cb, 0, 0) == NULL, "a wrong GUID is refused");

    /* The state table: no step and no output before initialization. */
    fmi2Component c = instantiate("x", fmi2CoSimulation, guid, uri, &cb, 0, 0);
    EXPECT(c != NULL, "instantiates");
    if (!c) return 1;
    EXPECT(do_step(c, 0.0, 0.1, 1) == fmi2Error, "fmi2DoStep before initialization is refused");
    free_instance(c);

    c = instantiate("x", fmi2CoSimulation, guid, uri, &cb, 0, 0);
    EXPECT(setup(c, 0, 0.0, 0.0, 1, 1.0) == fmi2OK && enter(c) == fmi2OK && exit_init(c) == fmi2OK, "initializes");
    EXPECT(set_real(c, in, 2, u) == fmi2OK, "sets the inputs");
    EXPECT(do_step(c, 0.0, 0.1, 1) == fmi2OK, "steps");
    EXPECT(get_real(c, out, 2, y) == fmi2OK && y[0] == u[0] && y[1] == u[1], "outputs equal the inputs");
    /* Step continuity and the stop time. */
    EXPECT(do_step(c, 0.1, 0.95, 1) == fmi2Error, "a step past the stop time is refused");
    free_instance(c);

#define FRESH()                                                                       \
    c = instantiate("x", fmi2CoSimulation, guid, uri, &cb, 0, 0);                     \
    setup(c, 0, 0.0, 0.0, 0, 0.0), enter(c), exit_init(c)
    FRESH();
    EXPECT(do_step(c, 0.5, 0.1, 1) == fmi2Error, "a step from the wrong time is refused");
    EXPECT(set_real(c, in, 2, u) == fmi2Error, "after an error the instance is in Error: no more setting");
    free_instance(c);
    FRESH();
    EXPECT(do_step(c, 0.0, 0.0, 1) == fmi2Error, "a zero step size is refused");
    free_instance(c);
    FRESH();
    EXPECT(do_step(c, 0.0, nan, 1) == fmi2Error, "a NaN step size is refused");
    free_instance(c);
    /* Value references, causality, finite values, all checked before any write. */
    FRESH();
    EXPECT(set_real(c, &unknown, 1, u) == fmi2Error, "an unknown value reference is refused");
    free_instance(c);
    FRESH();
    EXPECT(set_real(c, &output, 1, u) == fmi2Error, "setting an output is refused");
    free_instance(c);
    FRESH();
    double mixed[2] = {7.0, NAN};
    EXPECT(set_real(c, in, 2, mixed) == fmi2Error, "a NaN input is refused");
    EXPECT(get_real(c, out, 2, y) == fmi2OK && y[0] == 0.0, "a refused fmi2SetReal wrote nothing");
    free_instance(c);
    FRESH();
    EXPECT(get_real(c, &unknown, 1, y) == fmi2Error, "reading an unknown value reference is refused");
    free_instance(c);
    FRESH();
    EXPECT(set_real(c, NULL, 2, u) == fmi2Error, "a NULL array is refused");
    free_instance(c);
    /* No instance at all. */
    EXPECT(do_step(NULL, 0.0, 0.1, 1) == fmi2Error, "a NULL instance is refused");

    if (failures == 0) printf("same_checks: %s: every check held\n", so);
    return failures ? 1 : 0;
}
