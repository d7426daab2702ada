#define _GNU_SOURCE
#include "common.h"

#include <dlfcn.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

const char *const STATE_NAME[ST_COUNT] = {
    "Instantiated", "InitializationMode", "StepComplete", "StepFailed", "Terminated", "Error", "Fatal",
    "EventMode",    "ContinuousTimeMode",
};

#define I_ (1u << ST_I)
#define IM (1u << ST_IM)
#define SC (1u << ST_SC)
#define SF (1u << ST_SF)
#define T_ (1u << ST_T)
#define E_ (1u << ST_E)
#define F_ (1u << ST_F)
#define EM (1u << ST_EM)
#define CT (1u << ST_CT)
#define BOTH (IF_CS | IF_ME)

int state_belongs(int st, unsigned iface) {
    if (st == ST_SC || st == ST_SF) return (iface & IF_CS) != 0;
    if (st == ST_EM || st == ST_CT) return (iface & IF_ME) != 0;
    return 1;
}

/* FMI 2.0.4 section 4.2.4, figure "Calling sequence of Co-Simulation C
 * functions" and the table below it, and section 3.2.3, the Model Exchange
 * figure and table (EM, CT); after Error / Fatal the project's stricter
 * rule (common.h). A common function's EM and CT bits come from section
 * 3.2.3's table, its SC and SF bits from section 4.2.4's. */
const FnInfo FN[F_COUNT] = {
    [F_FreeInstance] = {"fmi2FreeInstance", I_ | IM | SC | SF | EM | CT | T_ | E_ | F_, BOTH},
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_SetupExperiment] = {"fmi2SetupExperiment", I_, BOTH},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", I_, BOTH},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", IM, BOTH},
    [F_Terminate] = {"fmi2Terminate", SC | SF | EM | CT, BOTH},
    [F_Reset] = {"fmi2Reset", I_ | IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_GetReal] = {"fmi2GetReal", IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_GetInteger] = {"fmi2GetInteger", IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_GetBoolean] = {"fmi2GetBoolean", IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_GetString] = {"fmi2GetString", IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_SetReal] = {"fmi2SetReal", I_ | IM | SC | EM | CT, BOTH},
    [F_SetInteger] = {"fmi2SetInteger", I_ | IM | SC | EM | CT, BOTH},
    [F_SetBoolean] = {"fmi2SetBoolean", I_ | IM | SC | EM | CT, BOTH},
    [F_SetString] = {"fmi2SetString", I_ | IM | SC | EM | CT, BOTH},
    [F_GetFMUstate] = {"fmi2GetFMUstate", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_SetFMUstate] = {"fmi2SetFMUstate", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", I_ | IM | SC | SF | EM | CT | T_ | E_, BOTH},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", I_ | IM | SC | SF | EM | CT | T_, BOTH},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", IM | SC | SF | EM | CT | T_, BOTH},
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", IM | SC | SF | T_, IF_CS},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", IM | SC | SF | T_, IF_CS},
#ifdef FMUFUZZ_SELFTEST_WRONG_TABLE
    /* a deliberately wrong row: tests/fmi/test_robustness.py checks the oracle notices */
    [F_DoStep] = {"fmi2DoStep", SC | IM, IF_CS},
#else
    [F_DoStep] = {"fmi2DoStep", SC, IF_CS},
#endif
    [F_CancelStep] = {"fmi2CancelStep", IM | SC | SF | T_, IF_CS},
    [F_GetStatus] = {"fmi2GetStatus", SC | SF | T_ | E_, IF_CS},
    [F_GetRealStatus] = {"fmi2GetRealStatus", SC | SF | T_ | E_, IF_CS},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", SC | SF | T_ | E_, IF_CS},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", SC | SF | T_ | E_, IF_CS},
    [F_GetStringStatus] = {"fmi2GetStringStatus", SC | SF | T_ | E_, IF_CS},
    [F_EnterEventMode] = {"fmi2EnterEventMode", EM | CT, IF_ME},
    [F_NewDiscreteStates] = {"fmi2NewDiscreteStates", EM, IF_ME},
    [F_EnterContinuousTimeMode] = {"fmi2EnterContinuousTimeMode", EM, IF_ME},
    [F_CompletedIntegratorStep] = {"fmi2CompletedIntegratorStep", CT, IF_ME},
    [F_SetTime] = {"fmi2SetTime", EM | CT, IF_ME},
    [F_SetContinuousStates] = {"fmi2SetContinuousStates", CT, IF_ME},
    [F_GetDerivatives] = {"fmi2GetDerivatives", EM | CT | T_ | E_, IF_ME},
    [F_GetEventIndicators] = {"fmi2GetEventIndicators", IM | EM | CT | T_ | E_, IF_ME},
    [F_GetContinuousStates] = {"fmi2GetContinuousStates", IM | EM | CT | T_ | E_, IF_ME},
    [F_GetNominalsOfContinuousStates] = {"fmi2GetNominalsOfContinuousStates", I_ | EM | CT | T_ | E_, IF_ME},
};

int type_index(char t) {
    switch (t) {
    case 'R': return 0;
    case 'I': return 1;
    case 'B': return 2;
    default: return 3;
    }
}

static double parse_bound(const char *s, double missing) {
    return strcmp(s, "-") == 0 ? missing : strtod(s, NULL);
}

static char *unhex(const char *s) {
    if (strcmp(s, "-") == 0) return strdup("");
    size_t n = strlen(s) / 2;
    char *out = malloc(n + 1);
    for (size_t i = 0; i < n; i++) {
        unsigned byte;
        sscanf(s + 2 * i, "%2x", &byte);
        out[i] = (char)byte;
    }
    out[n] = 0;
    return out;
}

int spec_load(Spec *sp, const char *path) {
    memset(sp, 0, sizeof *sp);
    sp->maxstep_vr = -1;
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "fmufuzz: cannot open spec %s\n", path);
        return -1;
    }
    char line[8192];
    int cap = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = 0;
        char key[16];
        if (sscanf(line, "%15s", key) != 1) continue;
        const char *rest = line + strlen(key) + 1;
        if (strcmp(key, "fmu") == 0) snprintf(sp->id, sizeof sp->id, "%s", rest);
        else if (strcmp(key, "guid") == 0) snprintf(sp->guid, sizeof sp->guid, "%s", rest);
        else if (strcmp(key, "so") == 0) snprintf(sp->so, sizeof sp->so, "%s", rest);
        else if (strcmp(key, "resdir") == 0) snprintf(sp->resdir, sizeof sp->resdir, "%s", rest);
        else if (strcmp(key, "resources") == 0) snprintf(sp->resources, sizeof sp->resources, "%s", rest);
        else if (strcmp(key, "step") == 0) sp->step = strtod(rest, NULL);
        else if (strcmp(key, "stop") == 0) sp->stop = strtod(rest, NULL);
        else if (strcmp(key, "me") == 0) sp->me = atoi(rest);
        else if (strcmp(key, "nx") == 0) sp->nx = atoi(rest);
        else if (strcmp(key, "ni") == 0) sp->ni = atoi(rest);
        else if (strcmp(key, "var") == 0) {
            if (sp->nvars == cap) {
                cap = cap ? 2 * cap : 32;
                sp->vars = realloc(sp->vars, (size_t)cap * sizeof(Var));
            }
            Var *v = &sp->vars[sp->nvars];
            memset(v, 0, sizeof *v);
            char type[4], caus[4], var[4], lo[64], hi[64], start[4096];
            int used = 0;
            if (sscanf(rest, "%u %3s %3s %3s %63s %63s %4095s %n", &v->vr, type, caus, var, lo, hi, start, &used) < 7) {
                fprintf(stderr, "fmufuzz: bad var line in %s: %s\n", path, line);
                fclose(f);
                return -1;
            }
            snprintf(v->name, sizeof v->name, "%s", rest + used);
            v->type = type[0];
            v->causality = caus[0];
            v->variability = var[0];
            v->min = parse_bound(lo, -INFINITY);
            v->max = parse_bound(hi, INFINITY);
            if (v->type == 'R') v->start_r = strtod(start, NULL);
            else if (v->type == 'S') v->start_s = unhex(start);
            else v->start_i = atoi(start);
            if ((int)v->vr != sp->nvars) {
                fprintf(stderr, "fmufuzz: %s: value references are not 0..n-1 in order\n", path);
                fclose(f);
                return -1;
            }
            sp->nvars++;
        }
    }
    fclose(f);
    if (!sp->id[0] || !sp->guid[0] || !sp->so[0] || !sp->nvars) {
        fprintf(stderr, "fmufuzz: incomplete spec %s\n", path);
        return -1;
    }
    if (sp->nx < 0 || sp->nx >= 64 || sp->ni < 0 || sp->ni >= 64) { /* fuzz.c's MAXVEC */
        fprintf(stderr, "fmufuzz: %s: nx %d / ni %d beyond the fuzzer's vectors\n", path, sp->nx, sp->ni);
        return -1;
    }
    for (int t = 0; t < 4; t++) sp->by_type[t] = calloc((size_t)sp->nvars, sizeof(unsigned));
    sp->real_inputs = calloc((size_t)sp->nvars, sizeof(unsigned));
    sp->real_outputs = calloc((size_t)sp->nvars, sizeof(unsigned));
    for (int i = 0; i < sp->nvars; i++) {
        Var *v = &sp->vars[i];
        int t = type_index(v->type);
        sp->by_type[t][sp->n_by_type[t]++] = v->vr;
        if (v->type == 'R') sp->n_reals++;
        if (v->type == 'R' && v->causality == 'i') sp->real_inputs[sp->n_real_inputs++] = v->vr;
        if (v->type == 'R' && v->causality == 'o') sp->real_outputs[sp->n_real_outputs++] = v->vr;
        if (v->type == 'R' && v->causality == 'p' && strcmp(v->name, "integrator.maxStep") == 0)
            sp->maxstep_vr = (int)v->vr;
    }
    return 0;
}

void spec_free(Spec *sp) {
    for (int i = 0; i < sp->nvars; i++) free(sp->vars[i].start_s);
    free(sp->vars);
    for (int t = 0; t < 4; t++) free(sp->by_type[t]);
    free(sp->real_inputs);
    free(sp->real_outputs);
}

const Var *spec_var(const Spec *sp, unsigned vr) {
    return vr < (unsigned)sp->nvars ? &sp->vars[vr] : NULL;
}

#define SYM(field, name)                                                                                     \
    do {                                                                                                     \
        *(void **)(&lib->field) = dlsym(lib->dl, name);                                                     \
        if (!lib->field) {                                                                                   \
            fprintf(stderr, "fmufuzz: %s does not export %s\n", so_path, name);                              \
            return -1;                                                                                       \
        }                                                                                                    \
    } while (0)

#define OPTIONAL_SYM(field, name)                                                                            \
    do {                                                                                                     \
        *(void **)(&lib->field) = dlsym(lib->dl, name);                                                     \
        if (!lib->field) lib->me = 0;                                                                        \
    } while (0)

int lib_load(Lib *lib, const char *so_path) {
    memset(lib, 0, sizeof *lib);
    lib->dl = dlopen(so_path, RTLD_NOW | RTLD_LOCAL);
    if (!lib->dl) {
        fprintf(stderr, "fmufuzz: dlopen %s: %s\n", so_path, dlerror());
        return -1;
    }
    lib->me = 1;
    SYM(GetTypesPlatform, "fmi2GetTypesPlatform");
    SYM(GetVersion, "fmi2GetVersion");
    SYM(SetDebugLogging, "fmi2SetDebugLogging");
    SYM(Instantiate, "fmi2Instantiate");
    SYM(FreeInstance, "fmi2FreeInstance");
    SYM(SetupExperiment, "fmi2SetupExperiment");
    SYM(EnterInitializationMode, "fmi2EnterInitializationMode");
    SYM(ExitInitializationMode, "fmi2ExitInitializationMode");
    SYM(Terminate, "fmi2Terminate");
    SYM(Reset, "fmi2Reset");
    SYM(CancelStep, "fmi2CancelStep");
    SYM(GetReal, "fmi2GetReal");
    SYM(GetInteger, "fmi2GetInteger");
    SYM(GetBoolean, "fmi2GetBoolean");
    SYM(GetString, "fmi2GetString");
    SYM(SetReal, "fmi2SetReal");
    SYM(SetInteger, "fmi2SetInteger");
    SYM(SetBoolean, "fmi2SetBoolean");
    SYM(SetString, "fmi2SetString");
    SYM(GetFMUstate, "fmi2GetFMUstate");
    SYM(SetFMUstate, "fmi2SetFMUstate");
    SYM(FreeFMUstate, "fmi2FreeFMUstate");
    SYM(SerializedFMUstateSize, "fmi2SerializedFMUstateSize");
    SYM(SerializeFMUstate, "fmi2SerializeFMUstate");
    SYM(DeSerializeFMUstate, "fmi2DeSerializeFMUstate");
    SYM(GetDirectionalDerivative, "fmi2GetDirectionalDerivative");
    SYM(SetRealInputDerivatives, "fmi2SetRealInputDerivatives");
    SYM(GetRealOutputDerivatives, "fmi2GetRealOutputDerivatives");
    SYM(DoStep, "fmi2DoStep");
    SYM(GetStatus, "fmi2GetStatus");
    SYM(GetRealStatus, "fmi2GetRealStatus");
    SYM(GetIntegerStatus, "fmi2GetIntegerStatus");
    SYM(GetBooleanStatus, "fmi2GetBooleanStatus");
    SYM(GetStringStatus, "fmi2GetStringStatus");
    /* Model Exchange is fuzzed where the binary has all of its functions
     * (a library built before it had none: Co-Simulation only). */
    OPTIONAL_SYM(EnterEventMode, "fmi2EnterEventMode");
    OPTIONAL_SYM(EnterContinuousTimeMode, "fmi2EnterContinuousTimeMode");
    OPTIONAL_SYM(NewDiscreteStates, "fmi2NewDiscreteStates");
    OPTIONAL_SYM(CompletedIntegratorStep, "fmi2CompletedIntegratorStep");
    OPTIONAL_SYM(SetTime, "fmi2SetTime");
    OPTIONAL_SYM(SetContinuousStates, "fmi2SetContinuousStates");
    OPTIONAL_SYM(GetDerivatives, "fmi2GetDerivatives");
    OPTIONAL_SYM(GetEventIndicators, "fmi2GetEventIndicators");
    OPTIONAL_SYM(GetContinuousStates, "fmi2GetContinuousStates");
    OPTIONAL_SYM(GetNominalsOfContinuousStates, "fmi2GetNominalsOfContinuousStates");
    return 0;
}

static uint64_t splitmix64(uint64_t *x) {
    uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

void rng_seed(Rng *r, uint64_t seed, uint64_t stream) {
    uint64_t x = seed ^ (stream * 0xd1342543de82ef95ull + 0x2545f4914f6cdd1dull);
    for (int i = 0; i < 4; i++) r->s[i] = splitmix64(&x);
}

static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t rng_next(Rng *r) {
    uint64_t *s = r->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double drive_real(const Var *v, int k, int n) {
    if (isfinite(v->min) && isfinite(v->max)) {
        if (k < 0) return 0.5 * (v->min + v->max);
        return v->min + (v->max - v->min) * (k + 1.0) / (n + 1.0);
    }
    if (k < 0) return 1.0;
    return 1.0 + k;
}

double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
