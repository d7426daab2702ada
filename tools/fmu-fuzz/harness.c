/* The fixed harness modes of fmufuzz: leak cycles (run under valgrind or
 * LeakSanitizer), 64 instances on 8 threads against sequential runs, and a
 * state saved in one process and continued in another. */
#define _GNU_SOURCE
#include "harness.h"

#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct {
    int errors;   /* messages with status >= Error */
    int messages;
} LogCount;

static void count_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                         fmi2String message, ...) {
    (void)instance;
    (void)category;
    (void)message;
    LogCount *lc = env;
    if (!lc) return;
    __atomic_add_fetch(&lc->messages, 1, __ATOMIC_RELAXED);
    if (status >= fmi2Error) __atomic_add_fetch(&lc->errors, 1, __ATOMIC_RELAXED);
}

static fmi2Component make(const Lib *L, const Spec *sp, const char *name, LogCount *lc, fmi2CallbackFunctions *cb) {
    cb->logger = count_logger;
    cb->allocateMemory = calloc;
    cb->freeMemory = free;
    cb->stepFinished = NULL;
    cb->componentEnvironment = lc;
    return L->Instantiate(name, fmi2CoSimulation, sp->guid, sp->resources, cb, 0, 0);
}

/* Sets every Real input to drive_real(v, k, n) and every Boolean input to
 * true (k < 0) or to (k % 3 != 0). */
static int set_drive_inputs(const Lib *L, const Spec *sp, fmi2Component c, int k, int n) {
    for (int i = 0; i < sp->nvars; i++) {
        const Var *v = &sp->vars[i];
        if (v->causality != 'i') continue;
        fmi2ValueReference vr = v->vr;
        if (v->type == 'R') {
            fmi2Real x = drive_real(v, k, n);
            if (L->SetReal(c, &vr, 1, &x) > fmi2Warning) return -1;
        } else if (v->type == 'B') {
            fmi2Boolean b = k < 0 ? 1 : (k % 3 != 0);
            if (L->SetBoolean(c, &vr, 1, &b) > fmi2Warning) return -1;
        }
    }
    return 0;
}

static int initialize(const Lib *L, const Spec *sp, fmi2Component c, int k, int n) {
    if (L->SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) > fmi2Warning) return -1;
    if (L->EnterInitializationMode(c) > fmi2Warning) return -1;
    if (set_drive_inputs(L, sp, c, k, n)) return -1;
    if (L->ExitInitializationMode(c) > fmi2Warning) return -1;
    return 0;
}

#define CHECK(cond, ...)                                                                                     \
    do {                                                                                                     \
        if (!(cond)) {                                                                                       \
            fprintf(stderr, "fmufuzz: %s: ", sp->id);                                                        \
            fprintf(stderr, __VA_ARGS__);                                                                    \
            fprintf(stderr, "\n");                                                                           \
            return 1;                                                                                        \
        }                                                                                                    \
    } while (0)

/* ---------------------------------------------------------------- cycles */

static int one_cycle(const Lib *L, const Spec *sp, int cycle, int steps) {
    LogCount lc = {0, 0};
    fmi2CallbackFunctions cb;
    if (cycle % 10 == 9) {
        /* the refusal path allocates its message too */
        fmi2CallbackFunctions cb2;
        LogCount lc2 = {0, 0};
        cb2.logger = count_logger, cb2.allocateMemory = calloc, cb2.freeMemory = free, cb2.stepFinished = NULL;
        cb2.componentEnvironment = &lc2;
        fmi2Component bad = L->Instantiate("refused", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                                           sp->resources, &cb2, 0, 0);
        CHECK(!bad && lc2.errors == 1, "a wrong GUID was not refused with one message");
    }
    fmi2Component c = make(L, sp, "cycle", &lc, &cb);
    CHECK(c, "fmi2Instantiate refused (cycle %d)", cycle);
    CHECK(!initialize(L, sp, c, cycle % 7, 7), "initialization failed");
    double t = 0.0;
    for (int i = 0; i < steps; i++, t += sp->step) CHECK(L->DoStep(c, t, sp->step, 1) <= fmi2Warning, "step %d failed", i);
    /* every value of every type */
    fmi2Real r[512];
    fmi2Integer iv[512];
    fmi2String sv[512];
    CHECK(L->GetReal(c, sp->by_type[0], (size_t)sp->n_by_type[0], r) == fmi2OK, "fmi2GetReal");
    CHECK(L->GetInteger(c, sp->by_type[1], (size_t)sp->n_by_type[1], iv) == fmi2OK, "fmi2GetInteger");
    CHECK(L->GetBoolean(c, sp->by_type[2], (size_t)sp->n_by_type[2], iv) == fmi2OK, "fmi2GetBoolean");
    CHECK(L->GetString(c, sp->by_type[3], (size_t)sp->n_by_type[3], sv) == fmi2OK, "fmi2GetString");
    CHECK(!set_drive_inputs(L, sp, c, (cycle + 3) % 7, 7), "setting inputs");
    /* FMU state: get, serialize, deserialize, set, free both */
    fmi2FMUstate s1 = NULL, s2 = NULL;
    size_t n = 0;
    CHECK(L->GetFMUstate(c, &s1) == fmi2OK && s1, "fmi2GetFMUstate");
    CHECK(L->GetFMUstate(c, &s1) == fmi2OK, "fmi2GetFMUstate (overwrite)");
    CHECK(L->SerializedFMUstateSize(c, s1, &n) == fmi2OK && n > 0, "fmi2SerializedFMUstateSize");
    char *buf = malloc(n);
    CHECK(L->SerializeFMUstate(c, s1, buf, n) == fmi2OK, "fmi2SerializeFMUstate");
    CHECK(L->DeSerializeFMUstate(c, buf, n, &s2) == fmi2OK && s2, "fmi2DeSerializeFMUstate");
    free(buf);
    CHECK(L->DoStep(c, t, sp->step, 1) <= fmi2Warning, "step after the state was taken");
    CHECK(L->SetFMUstate(c, s2) == fmi2OK, "fmi2SetFMUstate");
    CHECK(L->FreeFMUstate(c, &s1) == fmi2OK && !s1, "fmi2FreeFMUstate");
    CHECK(L->FreeFMUstate(c, &s2) == fmi2OK && !s2, "fmi2FreeFMUstate");
    /* an error path (it formats and logs a message), then reset and run again */
    fmi2ValueReference unknown = 999999;
    CHECK(L->GetReal(c, &unknown, 1, r) == fmi2Error && lc.errors == 1, "unknown value reference not refused once");
    CHECK(L->Reset(c) == fmi2OK, "fmi2Reset after an error");
    CHECK(!initialize(L, sp, c, -1, 0), "initialization after reset");
    CHECK(L->DoStep(c, 0.0, sp->step, 1) <= fmi2Warning, "step after reset");
    CHECK(L->Terminate(c) == fmi2OK, "fmi2Terminate");
    L->FreeInstance(c);
    return 0;
}

int mode_cycles(const Lib *L, const Spec *specs, int nspecs, int cycles, int steps) {
    if (getenv("FMUFUZZ_SELFTEST_LEAK")) {
        /* a deliberate leak, so a test can see that the leak checker is awake */
        volatile char *lost = malloc(64);
        lost[0] = 1;
        lost = NULL;
    }
    for (int k = 0; k < nspecs; k++) {
        const Spec *sp = &specs[k];
        double t0 = now_seconds();
        for (int i = 0; i < cycles; i++)
            if (one_cycle(L, sp, i, steps)) return 1;
        printf("{\"mode\": \"cycles\", \"fmu\": \"%s\", \"cycles\": %d, \"steps\": %d, \"seconds\": %.3f}\n", sp->id,
               cycles, steps, now_seconds() - t0);
        fflush(stdout);
    }
    return 0;
}

/* ---------------------------------------------------------------- threads */

#define NTHREADS_MAX 64
#define NINST_MAX 1024

typedef struct {
    const Lib *L;
    const Spec *sp;
    int steps;
    int ninst;
    uint64_t hash[NINST_MAX];
    double last[NINST_MAX][8];
    int failed;
    char why[256];
} Run;

/* FNV-1a over the bits of every Real output after every step. */
static uint64_t fold(uint64_t h, const double *y, size_t n) {
    const unsigned char *b = (const unsigned char *)y;
    for (size_t i = 0; i < n * sizeof(double); i++) h = (h ^ b[i]) * 0x100000001b3ull;
    return h;
}

typedef struct {
    fmi2Component c;
    LogCount lc;
    fmi2CallbackFunctions cb;
    double t;
    uint64_t hash;
    char name[32];
} Slot;

static int slot_start(Run *run, Slot *s, int k) {
    const Spec *sp = run->sp;
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "thread-instance-%d", k);
    s->hash = 0xcbf29ce484222325ull;
    s->c = make(run->L, sp, s->name, &s->lc, &s->cb);
    if (!s->c || initialize(run->L, sp, s->c, k, run->ninst)) return -1;
    return 0;
}

static int slot_step(Run *run, Slot *s, int k) {
    const Spec *sp = run->sp;
    if (run->L->DoStep(s->c, s->t, sp->step, 1) > fmi2Warning) return -1;
    s->t += sp->step;
    double y[512];
    size_t ny = (size_t)(sp->n_real_outputs < 512 ? sp->n_real_outputs : 512);
    if (run->L->GetReal(s->c, sp->real_outputs, ny, y) != fmi2OK) return -1;
    s->hash = fold(s->hash, y, ny);
    memcpy(run->last[k], y, sizeof(double) * (ny < 8 ? ny : 8));
    return 0;
}

typedef struct {
    Run *run;
    int first, stride;
    pthread_barrier_t *barrier;
} ThreadArg;

static void *thread_main(void *p) {
    ThreadArg *a = p;
    Run *run = a->run;
    Slot slots[NINST_MAX / 2];
    int mine = 0;
    for (int k = a->first; k < run->ninst; k += a->stride) mine++;
    pthread_barrier_wait(a->barrier); /* every thread instantiates at once */
    for (int j = 0, k = a->first; k < run->ninst; k += a->stride, j++)
        if (slot_start(run, &slots[j], k)) {
            run->failed = 1;
            snprintf(run->why, sizeof run->why, "instance %d could not be initialized", k);
        }
    pthread_barrier_wait(a->barrier);
    for (int i = 0; i < run->steps && !run->failed; i++)
        for (int j = 0, k = a->first; k < run->ninst; k += a->stride, j++)
            if (slot_step(run, &slots[j], k)) {
                run->failed = 1;
                snprintf(run->why, sizeof run->why, "instance %d failed step %d", k, i);
            }
    for (int j = 0, k = a->first; j < mine; k += a->stride, j++) {
        run->hash[k] = slots[j].hash;
        if (slots[j].c) {
            run->L->Terminate(slots[j].c);
            run->L->FreeInstance(slots[j].c);
        }
    }
    return NULL;
}

int mode_threads(const Lib *L, const Spec *specs, int nspecs, int ninst, int nthreads, int steps) {
    if (ninst > NINST_MAX || nthreads > NTHREADS_MAX || ninst / nthreads >= NINST_MAX / 2) return 2;
    int bad = 0;
    for (int s = 0; s < nspecs; s++) {
        const Spec *sp = &specs[s];
        static Run seq, par;
        memset(&seq, 0, sizeof seq);
        seq.L = L, seq.sp = sp, seq.steps = steps, seq.ninst = ninst;
        par = seq;
        double t0 = now_seconds();
        /* one after another */
        for (int k = 0; k < ninst; k++) {
            Slot slot;
            if (slot_start(&seq, &slot, k)) CHECK(0, "sequential instance %d could not be initialized", k);
            for (int i = 0; i < steps; i++) CHECK(!slot_step(&seq, &slot, k), "sequential instance %d step %d", k, i);
            seq.hash[k] = slot.hash;
            L->Terminate(slot.c);
            L->FreeInstance(slot.c);
        }
        double t1 = now_seconds();
        /* all at once */
        pthread_t th[NTHREADS_MAX];
        ThreadArg args[NTHREADS_MAX];
        pthread_barrier_t barrier;
        pthread_barrier_init(&barrier, NULL, (unsigned)nthreads);
        for (int j = 0; j < nthreads; j++) {
            args[j] = (ThreadArg){&par, j, nthreads, &barrier};
            pthread_create(&th[j], NULL, thread_main, &args[j]);
        }
        for (int j = 0; j < nthreads; j++) pthread_join(th[j], NULL);
        pthread_barrier_destroy(&barrier);
        double t2 = now_seconds();
        CHECK(!par.failed, "threaded run: %s", par.why);
        int mismatches = 0, distinct = 0;
        for (int k = 0; k < ninst; k++) {
            if (seq.hash[k] != par.hash[k] || memcmp(seq.last[k], par.last[k], sizeof seq.last[k]) != 0) mismatches++;
            if (k && seq.hash[k] != seq.hash[k - 1]) distinct++;
        }
        printf("{\"mode\": \"threads\", \"fmu\": \"%s\", \"instances\": %d, \"threads\": %d, \"steps\": %d, "
               "\"mismatches\": %d, \"distinct_runs\": %d, \"sequential_s\": %.3f, \"threaded_s\": %.3f}\n",
               sp->id, ninst, nthreads, steps, mismatches, distinct + 1, t1 - t0, t2 - t1);
        fflush(stdout);
        if (mismatches) bad = 1;
    }
    return bad;
}

/* ---------------------------------------------------------------- state across processes */

static int write_rows(FILE *f, const Lib *L, const Spec *sp, fmi2Component c, double t, int steps) {
    for (int i = 0; i < steps; i++, t += sp->step) {
        if (L->DoStep(c, t, sp->step, 1) > fmi2Warning) return -1;
        double y[512];
        size_t ny = (size_t)(sp->n_real_outputs < 512 ? sp->n_real_outputs : 512);
        if (L->GetReal(c, sp->real_outputs, ny, y) != fmi2OK) return -1;
        for (size_t j = 0; j < ny; j++) {
            uint64_t bits;
            memcpy(&bits, &y[j], 8);
            fprintf(f, "%s%016llx", j ? " " : "", (unsigned long long)bits);
        }
        fprintf(f, "\n");
    }
    return 0;
}

int mode_save(const Lib *L, const Spec *sp, const char *blob_path, const char *rows_path, int before, int after) {
    LogCount lc = {0, 0};
    fmi2CallbackFunctions cb;
    fmi2Component c = make(L, sp, "saver", &lc, &cb);
    CHECK(c && !initialize(L, sp, c, -1, 0), "could not initialize");
    double t = 0.0;
    for (int i = 0; i < before; i++, t += sp->step) CHECK(L->DoStep(c, t, sp->step, 1) <= fmi2Warning, "step %d", i);
    fmi2FMUstate s = NULL;
    size_t n = 0;
    CHECK(L->GetFMUstate(c, &s) == fmi2OK && L->SerializedFMUstateSize(c, s, &n) == fmi2OK, "getting the state");
    char *buf = malloc(n);
    CHECK(L->SerializeFMUstate(c, s, buf, n) == fmi2OK, "serializing the state");
    FILE *f = fopen(blob_path, "wb");
    CHECK(f && fwrite(buf, 1, n, f) == n && fclose(f) == 0, "writing %s", blob_path);
    free(buf);
    L->FreeFMUstate(c, &s);
    FILE *rows = fopen(rows_path, "w");
    CHECK(rows && !write_rows(rows, L, sp, c, t, after) && fclose(rows) == 0, "continuing and writing %s", rows_path);
    L->Terminate(c);
    L->FreeInstance(c);
    return 0;
}

int mode_load(const Lib *L, const Spec *sp, const char *blob_path, const char *rows_path, int after) {
    FILE *f = fopen(blob_path, "rb");
    CHECK(f, "cannot read %s", blob_path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n);
    CHECK(fread(buf, 1, (size_t)n, f) == (size_t)n, "short read");
    fclose(f);
    LogCount lc = {0, 0};
    fmi2CallbackFunctions cb;
    fmi2Component c = make(L, sp, "loader", &lc, &cb);
    CHECK(c, "could not instantiate");
    fmi2FMUstate s = NULL;
    CHECK(L->DeSerializeFMUstate(c, buf, (size_t)n, &s) == fmi2OK, "fmi2DeSerializeFMUstate refused the bytes");
    free(buf);
    CHECK(L->SetFMUstate(c, s) == fmi2OK, "fmi2SetFMUstate");
    CHECK(L->FreeFMUstate(c, &s) == fmi2OK, "fmi2FreeFMUstate");
    double t = 0;
    CHECK(L->GetRealStatus(c, fmi2LastSuccessfulTime, &t) == fmi2OK, "fmi2GetRealStatus");
    FILE *rows = fopen(rows_path, "w");
    CHECK(rows && !write_rows(rows, L, sp, c, t, after) && fclose(rows) == 0, "continuing and writing %s", rows_path);
    L->Terminate(c);
    L->FreeInstance(c);
    return 0;
}

/* ---------------------------------------------------------------- one step, with a watchdog */

static void on_alarm(int sig) {
    (void)sig;
    static const char msg[] = "fmufuzz: the step did not return within the time limit\n";
    if (write(2, msg, sizeof msg - 1) < 0) _exit(3);
    _exit(3);
}

int mode_step(const Lib *L, const Spec *sp, double h, int seconds) {
    LogCount lc = {0, 0};
    fmi2CallbackFunctions cb;
    fmi2Component c = make(L, sp, "stepper", &lc, &cb);
    CHECK(c && !initialize(L, sp, c, -1, 0), "could not initialize");
    signal(SIGALRM, on_alarm);
    alarm((unsigned)seconds);
    double t0 = now_seconds();
    int s = L->DoStep(c, 0.0, h, 1);
    alarm(0);
    printf("{\"mode\": \"step\", \"fmu\": \"%s\", \"h\": %g, \"status\": %d, \"seconds\": %.3f}\n", sp->id, h, s,
           now_seconds() - t0);
    L->FreeInstance(c);
    return 0;
}
