/* The native C-ABI harness of the step-cost benchmark.
 *
 * For every line of a plan file (one FMU binary per line, written by
 * tools/fmu-bench/plan.py from each FMU's modelDescription.xml, or by the
 * bench-plan binary for the benchmark's own floor and C fixture) it
 * dlopen()s the binary, instantiates it with the plan's GUID as a
 * Co-Simulation slave with logging off, and times the loop a master runs:
 *
 *     for each step: fmi2SetReal(every Real input), fmi2DoStep(t, h),
 *                    fmi2GetReal(every Real output)
 *
 * A repetition is `steps` such steps, in runs of at most the FMU's
 * DefaultExperiment (start..stop at its step size), each run on a fresh
 * instance; only the step loops are timed (CLOCK_MONOTONIC), so
 * instantiation and initialization are not in the figure. `steps` is
 * calibrated per FMU from a first probe of up to 2000 steps so that a
 * repetition takes about --target-ms. The repetitions of all FMUs of the
 * plan are interleaved (repetition 1 of every FMU, then repetition 2, ...),
 * so that a burst of load on the machine hits every row alike and the
 * ratios between rows stay fair. Output: one JSON line per FMU with the ns
 * per step of every repetition.
 *
 * The harness also counts the heap allocations made inside the timed step
 * loops: malloc, calloc, realloc, free and the aligned allocators are
 * defined here and forward to glibc's __libc_* entry points; the executable
 * exports them (-rdynamic), so a dlopen()ed FMU binary calls these. A
 * nonzero count means the C-ABI path of that FMU allocates.
 *
 * Usage: harness --plan FILE --column NAME [--target-ms MS] [--reps N] */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2_functions.h"

/* ---- allocation counting ------------------------------------------------ */

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);

static volatile int counting;          /* on only inside the timed step loops */
static volatile uint64_t allocations;  /* malloc/calloc/realloc/aligned while counting */

#define COUNT() do { if (counting) allocations++; } while (0)
void *malloc(size_t n) { COUNT(); return __libc_malloc(n); }
void *calloc(size_t k, size_t n) { COUNT(); return __libc_calloc(k, n); }
void *realloc(void *p, size_t n) { COUNT(); return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
void *memalign(size_t a, size_t n) { COUNT(); return __libc_memalign(a, n); }
void *aligned_alloc(size_t a, size_t n) { COUNT(); return __libc_memalign(a, n); }
int posix_memalign(void **out, size_t a, size_t n) {
    COUNT();
    void *p = __libc_memalign(a, n);
    if (p == NULL) return ENOMEM;
    *out = p;
    return 0;
}

/* ---- the master's logger ------------------------------------------------ */

static uint64_t log_messages;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    log_messages++;
    if (log_messages <= 5) {
        va_list args;
        va_start(args, message);
        fprintf(stderr, "harness: [%s] %s status %d: ", category ? category : "?", name ? name : "?", (int)status);
        vfprintf(stderr, message, args);
        fputc('\n', stderr);
        va_end(args);
    }
}

/* ---- one plan line ------------------------------------------------------ */

#define MAX_FIELDS 10
#define MAX_REPS 64

typedef struct {
    fmi2InstantiateTYPE instantiate;
    fmi2FreeInstanceTYPE free_instance;
    fmi2SetupExperimentTYPE setup_experiment;
    fmi2EnterInitializationModeTYPE enter_init;
    fmi2ExitInitializationModeTYPE exit_init;
    fmi2TerminateTYPE terminate;
    fmi2SetRealTYPE set_real;
    fmi2GetRealTYPE get_real;
    fmi2DoStepTYPE do_step;
} Api;

typedef struct {
    char *identifier, *so_path, *fmu_dir, *guid;
    double start, stop, h;
    fmi2ValueReference *in_vr, *out_vr;
    double *in_value, *out_value;
    size_t n_in, n_out;
    char *resource_uri;
    /* the measurement */
    Api api;
    long steps, steps_per_run, runs_per_rep;
    double rep_ns[MAX_REPS];
    int reps_done;
    uint64_t allocations, counted_steps, log_messages, warning_runs;
    char error[512];
} Entry;

/* Splits `line` at tabs in place (empty fields kept); -1 if not `max` fields. */
static int split_tabs(char *line, char **fields, int max) {
    int n = 0;
    fields[n++] = line;
    for (char *p = line; *p; p++) {
        if (*p == '\n' || *p == '\r') { *p = 0; break; }
        if (*p == '\t') {
            *p = 0;
            if (n == max) return -1;
            fields[n++] = p + 1;
        }
    }
    return n;
}

/* Counts the items of a comma-separated list ("-" is the empty list). */
static size_t list_length(const char *text) {
    if (strcmp(text, "-") == 0 || *text == 0) return 0;
    size_t n = 1;
    for (const char *p = text; *p; p++) n += (*p == ',');
    return n;
}

/* Parses a list of `n` reals (vrs == NULL) or value references. */
static int parse_list(const char *text, size_t n, double *reals, fmi2ValueReference *vrs) {
    const char *p = text;
    for (size_t k = 0; k < n; k++) {
        char *end;
        if (reals) reals[k] = strtod(p, &end);
        else vrs[k] = (fmi2ValueReference)strtoul(p, &end, 10);
        if (end == p || (*end != ',' && *end != 0)) return -1;
        p = (*end == ',') ? end + 1 : end;
    }
    return 0;
}

static char *copy(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

static int parse_entry(char *line, Entry *e) {
    char *f[MAX_FIELDS];
    if (split_tabs(line, f, MAX_FIELDS) != MAX_FIELDS) return -1;
    memset(e, 0, sizeof *e);
    e->identifier = copy(f[0]), e->so_path = copy(f[1]), e->fmu_dir = copy(f[2]), e->guid = copy(f[3]);
    e->start = strtod(f[4], NULL), e->stop = strtod(f[5], NULL), e->h = strtod(f[6], NULL);
    e->n_in = list_length(f[7]);
    e->n_out = list_length(f[9]);
    if (list_length(f[8]) != e->n_in) return -1;
    e->in_vr = calloc(e->n_in + 1, sizeof *e->in_vr);
    e->in_value = calloc(e->n_in + 1, sizeof *e->in_value);
    e->out_vr = calloc(e->n_out + 1, sizeof *e->out_vr);
    e->out_value = calloc(e->n_out + 1, sizeof *e->out_value);
    size_t uri_size = strlen(e->fmu_dir) + 32;
    e->resource_uri = malloc(uri_size);
    if (!e->in_vr || !e->in_value || !e->out_vr || !e->out_value || !e->resource_uri) return -1;
    if (parse_list(f[7], e->n_in, NULL, e->in_vr) || parse_list(f[8], e->n_in, e->in_value, NULL) ||
        parse_list(f[9], e->n_out, NULL, e->out_vr))
        return -1;
    if (!(e->h > 0.0) || !(e->stop > e->start)) return -1;
    snprintf(e->resource_uri, uri_size, "file://%s/resources", e->fmu_dir);
    e->steps_per_run = lround((e->stop - e->start) / e->h);
    if (e->steps_per_run < 1) e->steps_per_run = 1;
    return 0;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* One run on a fresh instance: `steps` communication steps from the start
 * time (never more than the DefaultExperiment holds). Adds the step loop's
 * duration to *elapsed_ns. */
static int run(Entry *e, long steps, double *elapsed_ns) {
    static const fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
    const Api *api = &e->api;
    uint64_t messages_before = log_messages;
    fmi2Component c = api->instantiate("bench", fmi2CoSimulation, e->guid, e->resource_uri, &callbacks, 0, 0);
    if (c == NULL) {
        snprintf(e->error, sizeof e->error, "fmi2Instantiate refused GUID %s", e->guid);
        return -1;
    }
    int rc = -1;
    if (api->setup_experiment(c, 0, 0.0, e->start, 0, 0.0) != fmi2OK ||
        api->enter_init(c) != fmi2OK ||
        (e->n_in && api->set_real(c, e->in_vr, e->n_in, e->in_value) != fmi2OK) ||
        api->exit_init(c) != fmi2OK) {
        snprintf(e->error, sizeof e->error, "initialization failed");
        goto done;
    }
    const double start = e->start, h = e->h;
    const fmi2ValueReference *in_vr = e->in_vr, *out_vr = e->out_vr;
    const double *in_value = e->in_value;
    double *out_value = e->out_value;
    const size_t n_in = e->n_in, n_out = e->n_out;
    unsigned worst = 0;
    uint64_t allocations_before = allocations;
    counting = 1;
    double t0 = now_ns();
    for (long k = 0; k < steps; k++) {
        worst |= (unsigned)api->set_real(c, in_vr, n_in, in_value);
        worst |= (unsigned)api->do_step(c, start + (double)k * h, h, 1);
        worst |= (unsigned)api->get_real(c, out_vr, n_out, out_value);
    }
    double t1 = now_ns();
    counting = 0;
    e->allocations += allocations - allocations_before;
    e->counted_steps += (uint64_t)steps;
    /* fmi2Warning (1) is a legal answer (a tank ran dry); anything worse
     * ends the FMU's measurement. The statuses are OR-ed: above 1 is worse. */
    if (worst > (unsigned)fmi2Warning) {
        snprintf(e->error, sizeof e->error, "a step returned fmi2Discard, fmi2Error or fmi2Fatal");
        goto done;
    }
    if (worst == (unsigned)fmi2Warning) e->warning_runs++;
    for (size_t j = 0; j < n_out; j++) {
        if (!isfinite(out_value[j])) {
            snprintf(e->error, sizeof e->error, "output vr %u is %g after the run", out_vr[j], out_value[j]);
            goto done;
        }
    }
    *elapsed_ns += t1 - t0;
    api->terminate(c);
    rc = 0;
done:
    api->free_instance(c);
    e->log_messages += log_messages - messages_before;
    return rc;
}

/* One repetition: `steps` steps in runs of at most the DefaultExperiment. */
static int repetition(Entry *e, long steps, double *ns_per_step) {
    double elapsed = 0.0;
    long done = 0;
    e->runs_per_rep = 0;
    while (done < steps) {
        long n = steps - done < e->steps_per_run ? steps - done : e->steps_per_run;
        if (run(e, n, &elapsed) != 0) return -1;
        done += n;
        e->runs_per_rep++;
    }
    *ns_per_step = elapsed / (double)steps;
    return 0;
}

/* dlopen, dlsym, and the calibration probe (also the warm-up). */
static int prepare(Entry *e, double target_ms) {
    void *lib = dlopen(e->so_path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        snprintf(e->error, sizeof e->error, "dlopen: %s", dlerror());
        return -1;
    }
#define SYM(field, name)                                                                   \
    if ((*(void **)&e->api.field = dlsym(lib, name)) == NULL) {                            \
        snprintf(e->error, sizeof e->error, "%s is not exported", name);                   \
        return -1;                                                                         \
    }
    SYM(instantiate, "fmi2Instantiate") SYM(free_instance, "fmi2FreeInstance")
    SYM(setup_experiment, "fmi2SetupExperiment") SYM(enter_init, "fmi2EnterInitializationMode")
    SYM(exit_init, "fmi2ExitInitializationMode") SYM(terminate, "fmi2Terminate")
    SYM(set_real, "fmi2SetReal") SYM(get_real, "fmi2GetReal") SYM(do_step, "fmi2DoStep")
#undef SYM
    /* The library stays loaded: Rust cdylibs are not meant to be unloaded. */
    double ns;
    long probe = e->steps_per_run < 2000 ? e->steps_per_run : 2000;
    if (repetition(e, probe, &ns) != 0) return -1;
    e->steps = (long)ceil(target_ms * 1e6 / (ns > 1.0 ? ns : 1.0));
    if (e->steps < 1) e->steps = 1;
    return 0;
}

static void json_string(const char *s) {
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') putchar('\\');
        if ((unsigned char)*s >= 0x20) putchar(*s);
    }
    putchar('"');
}

static void report(const Entry *e, const char *column) {
    printf("{\"identifier\": ");
    json_string(e->identifier);
    printf(", \"column\": ");
    json_string(column);
    if (e->error[0]) {
        printf(", \"error\": ");
        json_string(e->error);
        printf("}\n");
        return;
    }
    printf(", \"ns_per_step\": [");
    for (int r = 0; r < e->reps_done; r++) printf("%s%.3f", r ? ", " : "", e->rep_ns[r]);
    printf("], \"steps_per_rep\": %ld, \"runs_per_rep\": %ld, \"allocations\": %llu, \"counted_steps\": %llu, "
           "\"log_messages\": %llu, \"warning_runs\": %llu, \"error\": null}\n",
           e->steps, e->runs_per_rep, (unsigned long long)e->allocations, (unsigned long long)e->counted_steps,
           (unsigned long long)e->log_messages, (unsigned long long)e->warning_runs);
}

int main(int argc, char **argv) {
    const char *plan_file = NULL, *column = "c_abi";
    double target_ms = 25.0;
    int reps = 7;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--plan") == 0) plan_file = argv[i + 1];
        else if (strcmp(argv[i], "--column") == 0) column = argv[i + 1];
        else if (strcmp(argv[i], "--target-ms") == 0) target_ms = strtod(argv[i + 1], NULL);
        else if (strcmp(argv[i], "--reps") == 0) reps = atoi(argv[i + 1]);
        else { fprintf(stderr, "harness: unknown option %s\n", argv[i]); return 2; }
    }
    if (plan_file == NULL || reps < 1 || reps > MAX_REPS || !(target_ms > 0.0)) {
        fprintf(stderr, "usage: harness --plan FILE [--column NAME] [--target-ms MS] [--reps 1..%d]\n", MAX_REPS);
        return 2;
    }
    FILE *f = fopen(plan_file, "r");
    if (f == NULL) { perror(plan_file); return 2; }
    static char line[1 << 20];
    Entry *entries = NULL;
    size_t n = 0;
    int line_no = 0;
    while (fgets(line, sizeof line, f)) {
        line_no++;
        if (line[0] == '#' || line[0] == '\n') continue;
        Entry *grown = realloc(entries, (n + 1) * sizeof *entries);
        if (grown == NULL) { fprintf(stderr, "harness: out of memory\n"); return 1; }
        entries = grown;
        if (parse_entry(line, &entries[n]) != 0) {
            fprintf(stderr, "harness: %s line %d is not a plan line\n", plan_file, line_no);
            return 2;
        }
        n++;
    }
    fclose(f);
    for (size_t i = 0; i < n; i++) prepare(&entries[i], target_ms);
    for (int r = 0; r < reps; r++) {
        for (size_t i = 0; i < n; i++) {
            Entry *e = &entries[i];
            if (e->error[0]) continue;
            if (repetition(e, e->steps, &e->rep_ns[e->reps_done]) == 0) e->reps_done++;
        }
    }
    for (size_t i = 0; i < n; i++) report(&entries[i], column);
    fflush(stdout);
    return 0;
}
