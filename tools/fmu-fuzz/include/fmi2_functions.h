/* The FMI 2.0 C ABI for the C tools, the fuzz driver (tools/fmu-fuzz) and
 * the benchmark's harness and C fixture (tools/fmu-bench/c, built with
 * -I tools/fmu-fuzz/include): the types of the standard's
 * fmi2TypesPlatform.h ("default" platform) and the signatures of
 * fmi2FunctionTypes.h, written out from FMI 2.0.x section 2.1 (types) and
 * sections 2.1.x / 3.2.x / 4.2.x (functions). Declared here rather than
 * taken from the standard's headers so that both tools build with nothing
 * but gcc and libc; one copy, so that they cannot disagree. */
#ifndef IMPACT_FMU_FMI2_FUNCTIONS_H
#define IMPACT_FMU_FMI2_FUNCTIONS_H

#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

/* section 2.1.3 */
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
/* section 2.1.5 */
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
/* section 4.2.3 */
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String instanceName, fmi2Status,
                                   fmi2String category, fmi2String message, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef const char *(*fmi2GetTypesPlatformTYPE)(void);
typedef const char *(*fmi2GetVersionTYPE)(void);
typedef fmi2Status (*fmi2SetDebugLoggingTYPE)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                             const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                              fmi2Real);
/* Not a name of the standard: the one signature of the calls with no argument but the instance,
 * for a caller that picks one of them. */
typedef fmi2Status (*fmi2VoidTYPE)(fmi2Component);
typedef fmi2VoidTYPE fmi2EnterInitializationModeTYPE, fmi2ExitInitializationModeTYPE, fmi2TerminateTYPE,
    fmi2ResetTYPE, fmi2CancelStepTYPE;
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*fmi2GetIntegerTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status (*fmi2GetBooleanTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
typedef fmi2Status (*fmi2GetStringTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status (*fmi2SetIntegerTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                         const fmi2Integer[]);
typedef fmi2Status (*fmi2SetBooleanTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                         const fmi2Boolean[]);
typedef fmi2Status (*fmi2SetStringTYPE)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]);
typedef fmi2Status (*fmi2GetFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SetFMUstateTYPE)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*fmi2FreeFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SerializedFMUstateSizeTYPE)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*fmi2SerializeFMUstateTYPE)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
typedef fmi2Status (*fmi2DeSerializeFMUstateTYPE)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
typedef fmi2Status (*fmi2GetDirectionalDerivativeTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                                       const fmi2ValueReference[], size_t, const fmi2Real[],
                                                       fmi2Real[]);
typedef fmi2Status (*fmi2SetRealInputDerivativesTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                                      const fmi2Integer[], const fmi2Real[]);
typedef fmi2Status (*fmi2GetRealOutputDerivativesTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                                       const fmi2Integer[], fmi2Real[]);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*fmi2GetStatusTYPE)(fmi2Component, fmi2StatusKind, fmi2Status *);
typedef fmi2Status (*fmi2GetRealStatusTYPE)(fmi2Component, fmi2StatusKind, fmi2Real *);
typedef fmi2Status (*fmi2GetIntegerStatusTYPE)(fmi2Component, fmi2StatusKind, fmi2Integer *);
typedef fmi2Status (*fmi2GetBooleanStatusTYPE)(fmi2Component, fmi2StatusKind, fmi2Boolean *);
typedef fmi2Status (*fmi2GetStringStatusTYPE)(fmi2Component, fmi2StatusKind, fmi2String *);

/* Model Exchange (FMI 2.0 section 3.2) */
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded;
    fmi2Boolean terminateSimulation;
    fmi2Boolean nominalsOfContinuousStatesChanged;
    fmi2Boolean valuesOfContinuousStatesChanged;
    fmi2Boolean nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;
typedef fmi2Status (*fmi2NewDiscreteStatesTYPE)(fmi2Component, fmi2EventInfo *);
typedef fmi2Status (*fmi2CompletedIntegratorStepTYPE)(fmi2Component, fmi2Boolean, fmi2Boolean *, fmi2Boolean *);
typedef fmi2Status (*fmi2SetTimeTYPE)(fmi2Component, fmi2Real);
typedef fmi2Status (*fmi2SetContinuousStatesTYPE)(fmi2Component, const fmi2Real[], size_t);
typedef fmi2VoidTYPE fmi2EnterEventModeTYPE, fmi2EnterContinuousTimeModeTYPE;
/* Not a name of the standard either: the one signature of the four vector getters. */
typedef fmi2Status (*fmi2GetVectorTYPE)(fmi2Component, fmi2Real[], size_t);
typedef fmi2GetVectorTYPE fmi2GetDerivativesTYPE, fmi2GetEventIndicatorsTYPE, fmi2GetContinuousStatesTYPE,
    fmi2GetNominalsOfContinuousStatesTYPE;

#endif
