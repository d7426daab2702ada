#ifndef FMUFUZZ_FUZZ_H
#define FMUFUZZ_FUZZ_H

#include "common.h"

/* What one fuzz worker counts; lives in shared memory so that the parent
 * still has it when the worker crashes or hangs. */
typedef struct {
    volatile uint64_t seq_current; /* the sequence being run */
    volatile uint64_t calls;       /* FMI calls made so far (the parent's hang watchdog) */
    volatile int finished;
    uint64_t sequences;            /* sequences completed */
    uint64_t failures;             /* oracle violations (status, logger, state) */
    uint64_t fatal;                /* fmi2Fatal returned (a panic inside the FMU) */
    uint64_t nonfinite_outputs;    /* steps after which a Real output was NaN or infinite */
    uint64_t instances;            /* instances created */
    uint64_t me_instances;         /* of them, Model Exchange instances */
    uint64_t expected_errors;      /* fmi2Error where the oracle required it */
    uint64_t status_count[6];
    uint64_t coverage[F_COUNT][ST_COUNT]; /* calls made per (function, state) */
    uint64_t first_failure_seq;
    char first_failure[1536];
    uint64_t first_nonfinite_seq;
    char first_nonfinite[512];
} Stats;

typedef struct {
    Lib *lib;
    Spec *specs;
    int nspecs;
    uint64_t seed;
    int trace;      /* print every call */
    int max_report; /* failures printed to stderr per worker */
    const char *replay_hint; /* the command line prefix that replays a sequence */
} FuzzConfig;

/* Runs sequences first, first + stride, ... while fewer than `count` have
 * run (count 0: no limit) and the clock is before `deadline` (0: none). */
void fuzz_worker(const FuzzConfig *cfg, Stats *st, uint64_t first, uint64_t stride, uint64_t count,
                 double deadline);

#endif
