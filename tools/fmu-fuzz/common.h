/* Shared pieces of the fuzz driver: FMU specs (written by spec.py), the
 * loaded library and its functions, the state table, a seeded PRNG. */
#ifndef FMUFUZZ_COMMON_H
#define FMUFUZZ_COMMON_H

#include <stdint.h>
#include <stdio.h>

#include "fmi2_functions.h"

/* ---- the FMI 2.0 state machines -------------------------------------
 * Written once here from the FMI 2.0.4 standard, section 4.2.4 (the state
 * machine of a Co-Simulation slave and the table of which function may be
 * called in which state) and section 3.2.3 (the same for Model Exchange:
 * EventMode and ContinuousTimeMode instead of StepComplete and StepFailed;
 * each function belongs to one interface or both), with this project's rule that after fmi2Error
 * only the getters, fmi2Reset, fmi2FreeFMUstate, the status queries and
 * fmi2FreeInstance remain, and after fmi2Fatal only fmi2FreeInstance.
 * tests/fmi/test_robustness.py checks that it says exactly what
 * crates/fmu-runtime/src/state_machine.rs (FmiFunction::allowed_in and ::interfaces) says. The numbers are those
 * of the runtime's ModelState, which a serialized state holds. */
enum State { ST_I, ST_IM, ST_SC, ST_SF, ST_T, ST_E, ST_F, ST_EM, ST_CT, ST_COUNT };
extern const char *const STATE_NAME[ST_COUNT];

enum Fn {
    F_FreeInstance,
    F_SetDebugLogging,
    F_SetupExperiment,
    F_EnterInitializationMode,
    F_ExitInitializationMode,
    F_Terminate,
    F_Reset,
    F_GetReal,
    F_GetInteger,
    F_GetBoolean,
    F_GetString,
    F_SetReal,
    F_SetInteger,
    F_SetBoolean,
    F_SetString,
    F_GetFMUstate,
    F_SetFMUstate,
    F_FreeFMUstate,
    F_SerializedFMUstateSize,
    F_SerializeFMUstate,
    F_DeSerializeFMUstate,
    F_GetDirectionalDerivative,
    F_SetRealInputDerivatives,
    F_GetRealOutputDerivatives,
    F_DoStep,
    F_CancelStep,
    F_GetStatus,
    F_GetRealStatus,
    F_GetIntegerStatus,
    F_GetBooleanStatus,
    F_GetStringStatus,
    F_EnterEventMode,
    F_NewDiscreteStates,
    F_EnterContinuousTimeMode,
    F_CompletedIntegratorStep,
    F_SetTime,
    F_SetContinuousStates,
    F_GetDerivatives,
    F_GetEventIndicators,
    F_GetContinuousStates,
    F_GetNominalsOfContinuousStates,
    F_COUNT
};

/* The interfaces, as bits of FnInfo.interfaces. */
enum { IF_CS = 1, IF_ME = 2 };

typedef struct {
    const char *name;
    unsigned allowed;    /* bit s set: allowed in state s */
    unsigned interfaces; /* IF_CS | IF_ME: the interfaces it belongs to */
} FnInfo;
extern const FnInfo FN[F_COUNT];
#define ALLOWED(fn, st) ((FN[fn].allowed >> (st)) & 1u)
/* Whether an instance of interface `iface` can ever be in state `st`. */
int state_belongs(int st, unsigned iface);

/* ---- specs ------------------------------------------------------------ */
typedef struct {
    unsigned vr;
    char type;        /* R I B S */
    char causality;   /* p c i o l x */
    char variability; /* k f t d c */
    double min, max;  /* -inf/+inf when not declared */
    double start_r;
    int start_i;      /* Integer and Boolean start */
    char *start_s;    /* String start (malloc'd) */
    char name[160];
} Var;

typedef struct {
    char id[96];
    char guid[96];
    char so[4096];
    char resdir[4096];
    char resources[4200];
    double step, stop;
    int nvars;
    Var *vars;
    /* value references by type, and the settable ones */
    int n_by_type[4];
    unsigned *by_type[4];
    int n_real_inputs, n_real_outputs;
    unsigned *real_inputs, *real_outputs;
    int maxstep_vr; /* vr of "integrator.maxStep", or -1 */
    int n_reals;    /* Real variables: the length of a snapshot's Real vector */
    int me;         /* offers Model Exchange */
    int nx, ni;     /* continuous states, event indicators */
} Spec;

int type_index(char t); /* R I B S -> 0..3 */
int spec_load(Spec *sp, const char *path);
void spec_free(Spec *sp);
const Var *spec_var(const Spec *sp, unsigned vr); /* NULL if unknown */

/* ---- the library ------------------------------------------------------ */
typedef struct {
    void *dl;
    fmi2GetTypesPlatformTYPE GetTypesPlatform;
    fmi2GetVersionTYPE GetVersion;
    fmi2SetDebugLoggingTYPE SetDebugLogging;
    fmi2InstantiateTYPE Instantiate;
    fmi2FreeInstanceTYPE FreeInstance;
    fmi2SetupExperimentTYPE SetupExperiment;
    fmi2VoidTYPE EnterInitializationMode, ExitInitializationMode, Terminate, Reset, CancelStep;
    fmi2GetRealTYPE GetReal;
    fmi2GetIntegerTYPE GetInteger;
    fmi2GetBooleanTYPE GetBoolean;
    fmi2GetStringTYPE GetString;
    fmi2SetRealTYPE SetReal;
    fmi2SetIntegerTYPE SetInteger;
    fmi2SetBooleanTYPE SetBoolean;
    fmi2SetStringTYPE SetString;
    fmi2GetFMUstateTYPE GetFMUstate;
    fmi2SetFMUstateTYPE SetFMUstate;
    fmi2FreeFMUstateTYPE FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE DeSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE GetDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE SetRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE GetRealOutputDerivatives;
    fmi2DoStepTYPE DoStep;
    fmi2GetStatusTYPE GetStatus;
    fmi2GetRealStatusTYPE GetRealStatus;
    fmi2GetIntegerStatusTYPE GetIntegerStatus;
    fmi2GetBooleanStatusTYPE GetBooleanStatus;
    fmi2GetStringStatusTYPE GetStringStatus;
    fmi2VoidTYPE EnterEventMode, EnterContinuousTimeMode;
    fmi2NewDiscreteStatesTYPE NewDiscreteStates;
    fmi2CompletedIntegratorStepTYPE CompletedIntegratorStep;
    fmi2SetTimeTYPE SetTime;
    fmi2SetContinuousStatesTYPE SetContinuousStates;
    fmi2GetVectorTYPE GetDerivatives, GetEventIndicators, GetContinuousStates, GetNominalsOfContinuousStates;
    int me; /* exports every Model Exchange function */
} Lib;

int lib_load(Lib *lib, const char *so_path);

/* ---- PRNG: xoshiro256** seeded through splitmix64 (Blackman & Vigna,
 * "Scrambled linear pseudorandom number generators", 2021) ------------- */
typedef struct {
    uint64_t s[4];
} Rng;
void rng_seed(Rng *r, uint64_t seed, uint64_t stream);
uint64_t rng_next(Rng *r);
static inline unsigned rng_below(Rng *r, unsigned n) { return n ? (unsigned)(rng_next(r) % n) : 0; }
static inline double rng_unit(Rng *r) { return (double)(rng_next(r) >> 11) * 0x1.0p-53; }
static inline int rng_chance(Rng *r, double p) { return rng_unit(r) < p; }

/* ---- helpers for the harness modes ------------------------------------ */
/* The inputs the generic pytest suite drives with (tests/fmi/test_fmi_conformance.py
 * drive_inputs): every Real input at the middle of its declared range, or
 * 1.0 without one, every Boolean input true. `k` of `n` spreads instances
 * over the range instead (k = -1: the middle). */
double drive_real(const Var *v, int k, int n);

double now_seconds(void);

#endif
