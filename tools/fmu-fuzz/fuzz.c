/* The fuzz oracle: random sequences of FMI 2.0 calls on the real exported
 * functions of one library, each result checked against
 *  - the state table (common.c): a call outside its states must return
 *    fmi2Error and move the instance to Error, and the message must name
 *    the state the fuzzer's shadow state machine predicts;
 *  - the arguments: a call with an argument the standard or the declared
 *    variables make invalid (unknown value reference, wrong type, NaN,
 *    a parameter outside [min, max], a variable that cannot be set in this
 *    state, NULL arrays, a step size <= 0, a communication point that is
 *    not the end of the last step, a step past the stop time, a foreign or
 *    mismatched FMU state, corrupt serialized bytes) must return fmi2Error
 *    with a message naming the function and the culprit;
 *  - everything else: fmi2OK (or Warning / Discard where the standard
 *    allows them), except where the outcome depends on the block's own
 *    physics or data (exiting initialization with parameters changed, a
 *    step, reading outputs after a table file was renamed), where fmi2Error
 *    is allowed too — but still with a message naming the function;
 *  - the logger: every message carries the instance's own name and
 *    environment, the category of its status, and respects the categories
 *    switched on; nothing is logged outside a call;
 *  - never fmi2Fatal (a panic inside the FMU), never a crash or a hang
 *    (both caught by the parent process, see main.c);
 *  - after any error the instance can be reset, then initialized and
 *    stepped with its defaults again, and freed.
 * Every sequence is a pure function of (seed, sequence number), so any
 * failure is replayed with `--from N --count 1 --trace`. */
#define _GNU_SOURCE
#include "fuzz.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define MAXMSG 8
#define MAXINST 3
#define MAXSTATES 6
#define MAXBLOBS 4
#define MAXSTR 16
#define INST_MAGIC 0x46555a5au

/* Expected statuses, as a bit set over fmi2Status values. */
#define B_OK (1u << fmi2OK)
#define B_WARN (1u << fmi2Warning)
#define B_DISC (1u << fmi2Discard)
#define B_ERR (1u << fmi2Error)
#define MUST_OK (B_OK | B_WARN)
#define MAY_FAIL (B_OK | B_WARN | B_DISC | B_ERR)

/* Log categories of the modelDescription (LogCategories), as bits; the
 * default set is what an instance starts with when loggingOn is false. */
enum { L_EVENTS = 1, L_WARNING = 2, L_DISCARD = 4, L_ERROR = 8, L_FATAL = 16, L_ALL = 31 };
#define L_DEFAULT (L_WARNING | L_DISCARD | L_ERROR | L_FATAL)
static const char *const CATEGORY[5] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal"};

/* The runtime's tolerance on communication points and the stop time
 * (crates/fmu-runtime/src/instance.rs, TIME_TOLERANCE): a relative 1e-9. */
#define TIME_TOLERANCE 1e-9
/* The most RK4 sub-steps the fuzzer asks of one legal step, so that a
 * sequence stays fast (h / integrator.maxStep). */
#define SUBSTEP_BUDGET 2000.0

typedef struct {
    int status;
    int inst_null;
    char inst[64];
    char category[32];
    char text[700];
} Msg;

typedef struct {
    int state; /* ST_* */
    double time, start, stop;
    int stop_def, time_known;
    int params_dirty, inputs_dirty, wild, nonfinite;
    unsigned char sdirty[MAXSTR]; /* String variable i differs from its start */
    double maxstep;
} Shadow;

typedef struct {
    uint32_t magic;
    int live;
    unsigned iface; /* IF_CS or IF_ME: the fmuType it was instantiated with */
    fmi2Component c;
    int spi;
    char name[48];
    Shadow sh;
    unsigned filter;
    int nolog; /* instantiated without a logger */
    int saw_error;
    int in_call;
    int nmsg;
    Msg msg[MAXMSG];
    fmi2CallbackFunctions cb;
} Inst;

typedef struct {
    fmi2FMUstate s;
    int spi;
    int unknown; /* deserialized from randomly corrupted bytes */
    Shadow sh;
} Saved;

typedef struct {
    unsigned char *bytes;
    size_t size;
    int spi;
    Shadow sh;
} Blob;

typedef struct {
    const FuzzConfig *cfg;
    Lib *L;
    Stats *st;
    Rng rng;
    uint64_t seq;
    int call_no;
    int failed_this_seq;
    Inst inst[MAXINST];
    Inst probe; /* receives the messages of refused instantiations */
    Saved saved[MAXSTATES];
    int nsaved;
    Blob blob[MAXBLOBS];
    int nblob;
    _Alignas(16) unsigned char foreign[4096]; /* a pointer that is not an FMU state */
    int stray_messages;
} Ctx;

static Ctx *g; /* the logger's way back to the context (one worker = one thread) */

/* ---------------------------------------------------------------- logger */

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    Inst *in = env;
    if (!in || in->magic != INST_MAGIC || !in->in_call) {
        if (g) g->stray_messages++;
        return;
    }
    if (in->nmsg < MAXMSG) {
        Msg *m = &in->msg[in->nmsg];
        m->status = status;
        m->inst_null = instance == NULL;
        snprintf(m->inst, sizeof m->inst, "%s", instance ? instance : "");
        snprintf(m->category, sizeof m->category, "%s", category ? category : "(null)");
        va_list ap;
        va_start(ap, message);
        vsnprintf(m->text, sizeof m->text, message ? message : "(null)", ap);
        va_end(ap);
    }
    in->nmsg++;
}

/* ---------------------------------------------------------------- reporting */

static const char *status_name(int s) {
    static const char *const n[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return s >= 0 && s <= 5 ? n[s] : "?";
}

static void mask_text(unsigned mask, char *buf, size_t n) {
    buf[0] = 0;
    for (int s = 0; s <= 5; s++)
        if (mask & (1u << s)) {
            size_t l = strlen(buf);
            snprintf(buf + l, n - l, "%s%s", l ? "|" : "", status_name(s));
        }
}

static void fail(Ctx *x, const char *fmt, ...) {
    char text[1200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    x->st->failures++;
    x->failed_this_seq = 1;
    if (x->st->failures == 1) {
        x->st->first_failure_seq = x->seq;
        snprintf(x->st->first_failure, sizeof x->st->first_failure, "sequence %llu call %d: %s",
                 (unsigned long long)x->seq, x->call_no, text);
    }
    if (x->st->failures <= (uint64_t)x->cfg->max_report || x->cfg->trace) {
        fprintf(stderr, "FAIL sequence %llu call %d: %s\n", (unsigned long long)x->seq, x->call_no, text);
        if (!x->cfg->trace && x->cfg->replay_hint)
            fprintf(stderr, "     replay: %s --seed %llu --from %llu --count 1 --trace\n", x->cfg->replay_hint,
                    (unsigned long long)x->cfg->seed, (unsigned long long)x->seq);
    }
}

static const Spec *spec_of(Ctx *x, const Inst *in) { return &x->cfg->specs[in->spi]; }

/* ---------------------------------------------------------------- the call protocol */

static void pre(Ctx *x, Inst *in, int fn) {
    x->call_no++;
    x->st->calls++;
    if (in) {
        in->nmsg = 0;
        in->in_call = 1;
        if (in->sh.state >= 0 && in->sh.state < ST_COUNT) x->st->coverage[fn][in->sh.state]++;
    }
    x->stray_messages = 0;
}

static int category_of(int status) { return status >= 0 && status <= 4 ? status : 0; }

/* Checks what the FMU logged during one call on `in` that returned `status`;
 * `culprit`, when known, must appear in the error message. */
static void check_log(Ctx *x, Inst *in, int fn, int status, const char *culprit) {
    const char *fname = FN[fn].name;
    int errors = 0, warnings = 0, discards = 0;
    int n = in->nmsg < MAXMSG ? in->nmsg : MAXMSG;
    for (int i = 0; i < n; i++) {
        Msg *m = &in->msg[i];
        if (m->inst_null || strcmp(m->inst, in->name) != 0)
            fail(x, "%s: message for instance \"%s\" arrived with instance name \"%s\": %s", fname, in->name,
                 m->inst, m->text);
        if (strcmp(m->category, CATEGORY[category_of(m->status)]) != 0)
            fail(x, "%s: a %s message came under category %s", fname, status_name(m->status), m->category);
        if (fn != F_SetDebugLogging && !(in->filter & (1u << category_of(m->status))))
            fail(x, "%s: logged under %s although that category is switched off: %s", fname, m->category, m->text);
        if (m->status > status)
            fail(x, "%s: returned %s but logged a %s message: %s", fname, status_name(status), status_name(m->status),
                 m->text);
        errors += m->status == fmi2Error;
        warnings += m->status == fmi2Warning;
        discards += m->status == fmi2Discard;
    }
    if (in->nolog) return;
    size_t flen = strlen(fname);
    if (status == fmi2Error && (in->filter & L_ERROR)) {
        if (errors != 1) {
            fail(x, "%s returned Error with %d error messages (one expected)", fname, errors);
            return;
        }
        for (int i = 0; i < n; i++) {
            Msg *m = &in->msg[i];
            if (m->status != fmi2Error) continue;
            if (strncmp(m->text, fname, flen) != 0 || strncmp(m->text + flen, ": ", 2) != 0 ||
                strlen(m->text) < flen + 6)
                fail(x, "%s: the error message does not start with the function's name: \"%s\"", fname, m->text);
            else if (culprit && !strstr(m->text, culprit))
                fail(x, "%s: the error message does not name \"%s\": \"%s\"", fname, culprit, m->text);
        }
    }
    if (status == fmi2Warning && (in->filter & L_WARNING) && fn != F_SetDebugLogging && warnings == 0)
        fail(x, "%s returned Warning without a warning message", fname);
    if (status == fmi2Discard && (in->filter & L_DISCARD) && discards == 0)
        fail(x, "%s returned Discard without a message", fname);
}

/* Checks the status of a call on `in` (NULL: a call with a NULL
 * component), then applies the Error / Fatal transition. Returns status. */
static int post(Ctx *x, Inst *in, int fn, int status, unsigned expect, const char *culprit) {
    if (in) in->in_call = 0;
    if (status >= 0 && status <= 5) x->st->status_count[status]++;
    if (x->stray_messages)
        fail(x, "%s: %d logger message(s) arrived for an instance that was not being called", FN[fn].name,
             x->stray_messages);
    char want[64];
    mask_text(expect, want, sizeof want);
    if (status == fmi2Fatal) {
        x->st->fatal++;
        fail(x, "%s returned Fatal (a panic inside the FMU?) in state %s: %s", FN[fn].name,
             in ? STATE_NAME[in->sh.state] : "-", in && in->nmsg ? in->msg[0].text : "(no message)");
    } else if (!(expect & (1u << status))) {
        fail(x, "%s on %s in state %s returned %s, expected %s%s%s", FN[fn].name,
             in ? spec_of(x, in)->id : "NULL", in ? STATE_NAME[in->sh.state] : "-", status_name(status), want,
             in && in->nmsg ? "; message: " : "", in && in->nmsg ? in->msg[0].text : "");
    } else if (status == fmi2Error && expect == B_ERR) {
        x->st->expected_errors++;
    }
    if (in) {
        check_log(x, in, fn, status, expect == B_ERR ? culprit : NULL);
        if (status == fmi2Error || status == fmi2Fatal) in->saw_error = 1;
        if (status == fmi2Fatal) in->sh.state = ST_F;
        else if (status == fmi2Error && in->sh.state != ST_F) in->sh.state = ST_E;
    }
    if (x->cfg->trace)
        fprintf(stderr, "  #%d %-28s %-14s %-18s -> %-7s (expected %s)%s%s\n", x->call_no, FN[fn].name,
                in ? spec_of(x, in)->id : "NULL", in ? in->name : "", status_name(status), want,
                in && in->nmsg ? " | " : "", in && in->nmsg ? in->msg[in->nmsg < MAXMSG ? in->nmsg - 1 : 0].text : "");
    return status;
}

/* The culprit text of an illegal call, as the runtime words it: a function
 * of the other interface is refused as such in every state. */
static const char *illegal(Inst *in, int fn, char *buf, size_t n) {
    if (!(FN[fn].interfaces & in->iface))
        snprintf(buf, n, "not a function of this instance's interface (it was instantiated as %s)",
                 in->iface == IF_ME ? "fmi2ModelExchange" : "fmi2CoSimulation");
    else snprintf(buf, n, "illegal call in state %s", STATE_NAME[in->sh.state]);
    return buf;
}

static int allowed(Inst *in, int fn) { return ALLOWED(fn, in->sh.state) && (FN[fn].interfaces & in->iface); }

/* ---------------------------------------------------------------- shadow helpers */

static void shadow_fresh(Shadow *s, const Spec *sp) {
    memset(s, 0, sizeof *s);
    s->state = ST_I;
    s->time_known = 1;
    s->maxstep = sp->maxstep_vr >= 0 ? sp->vars[sp->maxstep_vr].start_r : 0.0;
}

static int strings_dirty(const Shadow *s) {
    for (int i = 0; i < MAXSTR; i++)
        if (s->sdirty[i]) return 1;
    return 0;
}

/* Outcomes that depend on the block (validation, tables, physics). */
static int block_may_fail(const Shadow *s) { return s->params_dirty || s->wild || strings_dirty(s); }

static int string_index(const Spec *sp, unsigned vr) {
    int k = 0;
    for (int i = 0; i < sp->n_by_type[3]; i++, k++)
        if (sp->by_type[3][i] == vr) return k < MAXSTR ? k : MAXSTR - 1;
    return 0;
}

static Inst *live_inst(Ctx *x, int k) { return x->inst[k].live ? &x->inst[k] : NULL; }

static Inst *pick_inst(Ctx *x) {
    int live[MAXINST], n = 0;
    for (int k = 0; k < MAXINST; k++)
        if (x->inst[k].live) live[n++] = k;
    return n ? &x->inst[live[rng_below(&x->rng, (unsigned)n)]] : NULL;
}

/* ---------------------------------------------------------------- value generators */

static int is_settable(const Var *v, int state) {
    if (v->causality == 'i') return 1;
    if (v->causality == 'p' && v->variability == 't') return 1;
    if (v->causality == 'p' && v->variability == 'f') return state == ST_I || state == ST_IM;
    return 0;
}

static const char *causality_name(char c) {
    switch (c) {
    case 'p': return "parameter";
    case 'c': return "calculatedParameter";
    case 'i': return "input";
    case 'o': return "output";
    case 'l': return "local";
    default: return "independent";
    }
}

static int is_maxstep(const Spec *sp, const Var *v) { return sp->maxstep_vr >= 0 && (int)v->vr == sp->maxstep_vr; }

/* A Real for variable v; *bad: the runtime must refuse it (non-finite, or
 * a parameter outside [min, max]); *wild: far from the start value. */
static double gen_real(Ctx *x, const Spec *sp, const Var *v, int chaos, int *bad, int *wild) {
    Rng *r = &x->rng;
    double u = rng_unit(r), val;
    double scale = fabs(v->start_r) > 0 ? fabs(v->start_r) : 1.0;
    int param = v->causality == 'p';
    *bad = 0;
    *wild = 0;
    if (chaos && u < 0.03) val = NAN;
    else if (chaos && u < 0.045) val = INFINITY;
    else if (chaos && u < 0.06) val = -INFINITY;
    else if (chaos && param && u < 0.09 && isfinite(v->min)) val = v->min - (1.0 + fabs(v->min)) * (0.001 + rng_unit(r));
    else if (chaos && param && u < 0.11 && isfinite(v->max)) val = v->max + (1.0 + fabs(v->max)) * (0.001 + rng_unit(r));
    else if (chaos && u < 0.13 && param && isfinite(v->min)) val = v->min;
    else if (chaos && u < 0.15 && param && isfinite(v->max)) val = v->max;
    else if (chaos && u < 0.20 && !is_maxstep(sp, v)) {
        static const double extremes[] = {1e300, -1e300, 1.7976931348623157e308, -1.7976931348623157e308, 1e-300,
                                          -0.0, 4.9406564584124654e-324, 1e6, -1e6};
        val = extremes[rng_below(r, sizeof extremes / sizeof extremes[0])];
    } else if (is_maxstep(sp, v)) {
        val = v->start_r * pow(10.0, 2.0 * rng_unit(r) - 1.0); /* start/10 .. start*10 */
    } else if (isfinite(v->min) && isfinite(v->max)) {
        val = v->min + (v->max - v->min) * rng_unit(r);
    } else {
        val = v->start_r + scale * (2.0 * rng_unit(r) - 1.0);
        if (val < v->min) val = v->min + (v->min - val);
        if (val > v->max) val = v->max - (val - v->max);
        if (val < v->min || val > v->max) val = v->start_r;
    }
    if (!isfinite(val)) *bad = 1;
    else if (param && (val < v->min || val > v->max)) *bad = 1;
    /* maxStep below start/10 (its min, say) would cost millions of sub-steps per step */
    if (!*bad && is_maxstep(sp, v) && val < v->start_r / 10.0) val = v->start_r;
    if (!*bad && (fabs(val) > 1e6 * fmax(1.0, fabs(v->start_r)) || (val != 0 && fabs(val) < 1e-200))) *wild = 1;
    return val;
}

static int gen_int(Ctx *x, const Var *v, int chaos, int *bad) {
    Rng *r = &x->rng;
    double u = rng_unit(r);
    long long val;
    if (chaos && u < 0.05) val = INT_MIN;
    else if (chaos && u < 0.10) val = INT_MAX;
    else if (chaos && u < 0.15 && isfinite(v->min)) val = (long long)v->min - 1;
    else if (chaos && u < 0.20 && isfinite(v->max)) val = (long long)v->max + 1;
    else val = v->start_i + (long long)rng_below(r, 5) - 2;
    if (val < INT_MIN) val = INT_MIN;
    if (val > INT_MAX) val = INT_MAX;
    *bad = v->causality == 'p' && ((double)val < v->min || (double)val > v->max);
    return (int)val;
}

static const char *const GARBAGE_FILES[] = {
    "no_such_table.json", "", "../../../../../../etc/hostname", "/", "nested/dir/none.json",
    "resources/../../../../../../proc/self/cmdline",
};
static char long_name[1200];
static const char NOT_UTF8[] = "\xff\xfe\xfd.json";

/* ---------------------------------------------------------------- value reference lists */

typedef struct {
    fmi2ValueReference vr[8];
    size_t n;
    int null_vr, null_val;
    char culprit[300];
    int bad; /* the call must fail, with `culprit` in the message */
} VrList;

/* n value references of type t (0..3), maybe with an unknown or a
 * mistyped one, or NULL arrays. */
static void gen_vrs(Ctx *x, const Spec *sp, int t, int chaos, VrList *l) {
    Rng *r = &x->rng;
    memset(l, 0, sizeof *l);
    l->n = rng_below(r, 5);
    for (size_t i = 0; i < l->n; i++) {
        if (sp->n_by_type[t]) l->vr[i] = sp->by_type[t][rng_below(r, (unsigned)sp->n_by_type[t])];
        else l->vr[i] = rng_below(r, (unsigned)sp->nvars); /* no variable of this type: wrong type */
    }
    if (chaos && l->n && rng_chance(r, 0.06))
        l->vr[rng_below(r, (unsigned)l->n)] =
            rng_chance(r, 0.5) ? (fmi2ValueReference)sp->nvars + rng_below(r, 1000) : 0xffffffffu;
    if (chaos && l->n && rng_chance(r, 0.05)) l->vr[rng_below(r, (unsigned)l->n)] = rng_below(r, (unsigned)sp->nvars);
    if (chaos && l->n && rng_chance(r, 0.02)) l->null_vr = 1;
    if (chaos && l->n && rng_chance(r, 0.02)) l->null_val = 1;
}

static const char *TYPE_NAME[4] = {"Real", "Integer", "Boolean", "String"};

/* The first reason a getter must fail on these value references. */
static void get_culprit(const Spec *sp, int t, VrList *l) {
    if (l->null_vr) { l->bad = 1; snprintf(l->culprit, sizeof l->culprit, "argument \"vr\" is NULL"); return; }
    if (l->null_val) { l->bad = 1; snprintf(l->culprit, sizeof l->culprit, "argument \"value\" is NULL"); return; }
    for (size_t i = 0; i < l->n; i++) {
        const Var *v = spec_var(sp, l->vr[i]);
        if (!v) { l->bad = 1; snprintf(l->culprit, sizeof l->culprit, "unknown value reference %u", l->vr[i]); return; }
        if (type_index(v->type) != t) {
            l->bad = 1;
            snprintf(l->culprit, sizeof l->culprit, "variable \"%s\" is of type %s, not %s", v->name,
                     TYPE_NAME[type_index(v->type)], TYPE_NAME[t]);
            return;
        }
    }
}

/* ---------------------------------------------------------------- operations */

static void op_setup(Ctx *x, Inst *in, int chaos) {
    Rng *r = &x->rng;
    char ib[96];
    double u = rng_unit(r);
    double start = u < 0.8 || !chaos ? 0.0 : u < 0.9 ? 10.0 * rng_unit(r) : u < 0.93 ? 1e12 : u < 0.96 ? -5.0 : NAN;
    if (chaos && u > 0.985) start = INFINITY;
    int stop_def = rng_chance(r, 0.3);
    double stop = start + 1.0 + 1000.0 * rng_unit(r);
    if (chaos && stop_def) {
        double w = rng_unit(r);
        if (w < 0.05) stop = start - 1.0;
        else if (w < 0.08) stop = NAN;
        else if (w < 0.10) stop = INFINITY;
        else if (w < 0.12) stop = start; /* a zero-length experiment */
    }
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_SetupExperiment)) expect = B_ERR, culprit = illegal(in, F_SetupExperiment, ib, sizeof ib);
    else if (!isfinite(start)) expect = B_ERR, culprit = "startTime";
    else if (stop_def && (isnan(stop) || stop < start)) expect = B_ERR, culprit = "stopTime";
    else expect = B_OK;
    pre(x, in, F_SetupExperiment);
    int s = x->L->SetupExperiment(in->c, rng_chance(r, 0.5), 1e-6, start, stop_def, stop);
    if (post(x, in, F_SetupExperiment, s, expect, culprit) == fmi2OK) {
        in->sh.start = start;
        in->sh.time = start;
        in->sh.stop_def = stop_def;
        in->sh.stop = stop;
    }
}

static void op_plain(Ctx *x, Inst *in, int fn) {
    char ib[96];
    fmi2VoidTYPE f = fn == F_EnterInitializationMode ? x->L->EnterInitializationMode
                     : fn == F_ExitInitializationMode ? x->L->ExitInitializationMode
                     : fn == F_Terminate              ? x->L->Terminate
                     : fn == F_Reset                  ? x->L->Reset
                     : fn == F_EnterEventMode         ? x->L->EnterEventMode
                     : fn == F_EnterContinuousTimeMode ? x->L->EnterContinuousTimeMode
                                                      : x->L->CancelStep;
    unsigned expect = MUST_OK;
    const char *culprit = NULL;
    if (!allowed(in, fn)) expect = B_ERR, culprit = illegal(in, fn, ib, sizeof ib);
    else if (fn == F_CancelStep) expect = B_ERR, culprit = "not supported";
    else if (fn == F_ExitInitializationMode && block_may_fail(&in->sh)) expect = MAY_FAIL;
    pre(x, in, fn);
    int s = f(in->c);
    s = post(x, in, fn, s, expect, culprit);
    if (s != fmi2OK && s != fmi2Warning) return;
    const Spec *sp = spec_of(x, in);
    switch (fn) {
    case F_EnterInitializationMode:
        in->sh.state = ST_IM;
        in->sh.time = in->sh.start;
        break;
    /* FMI 2.0 sections 4.2.4 and 3.2.3: stepping, or the first event. */
    case F_ExitInitializationMode: in->sh.state = in->iface == IF_ME ? ST_EM : ST_SC; break;
    case F_Terminate: in->sh.state = ST_T; break;
    case F_Reset: shadow_fresh(&in->sh, sp); break;
    case F_EnterEventMode: in->sh.state = ST_EM; break;
    case F_EnterContinuousTimeMode: in->sh.state = ST_CT; break;
    default: break;
    }
}

static void op_get(Ctx *x, Inst *in, int t, int chaos) {
    const Spec *sp = spec_of(x, in);
    static const int FNS[4] = {F_GetReal, F_GetInteger, F_GetBoolean, F_GetString};
    int fn = FNS[t];
    char ib[96];
    VrList l;
    gen_vrs(x, sp, t, chaos, &l);
    get_culprit(sp, t, &l);
    unsigned expect;
    const char *culprit = NULL;
    /* Reading may load the tables again (after a String parameter changed). */
    int may = in->sh.state != ST_E && strings_dirty(&in->sh);
    /* Model Exchange computes the outputs on demand and refuses non-finite
     * ones (FMI 2.0 section 3.2.1): a read after wild values may fail. */
    if (in->iface == IF_ME && in->sh.state != ST_E && in->sh.state != ST_I && block_may_fail(&in->sh)) may = 1;
    if (!allowed(in, fn)) expect = B_ERR, culprit = illegal(in, fn, ib, sizeof ib);
    else if (l.bad) expect = B_ERR, culprit = may ? NULL : l.culprit;
    else expect = may ? MAY_FAIL : B_OK;
    if (expect == B_ERR && !culprit) expect = B_ERR; /* still must fail */
    fmi2Real rv[8];
    fmi2Integer iv[8];
    fmi2String sv[8];
    const fmi2ValueReference *vr = l.null_vr ? NULL : l.vr;
    pre(x, in, fn);
    int s;
    switch (t) {
    case 0: s = x->L->GetReal(in->c, vr, l.n, l.null_val ? NULL : rv); break;
    case 1: s = x->L->GetInteger(in->c, vr, l.n, l.null_val ? NULL : iv); break;
    case 2: s = x->L->GetBoolean(in->c, vr, l.n, l.null_val ? NULL : iv); break;
    default:
        memset(sv, 0, sizeof sv);
        s = x->L->GetString(in->c, vr, l.n, l.null_val ? NULL : sv);
        break;
    }
    s = post(x, in, fn, s, expect, culprit);
    if (s != fmi2OK) return;
    for (size_t i = 0; i < l.n; i++) {
        if (t == 2 && iv[i] != 0 && iv[i] != 1) fail(x, "fmi2GetBoolean returned %d (not fmi2True/fmi2False)", iv[i]);
        if (t == 3) {
            if (!sv[i]) fail(x, "fmi2GetString returned a NULL string");
            else if (strlen(sv[i]) > 100000) fail(x, "fmi2GetString returned an implausibly long string");
        }
    }
}

static void op_set(Ctx *x, Inst *in, int t, int chaos) {
    const Spec *sp = spec_of(x, in);
    Rng *r = &x->rng;
    static const int FNS[4] = {F_SetReal, F_SetInteger, F_SetBoolean, F_SetString};
    int fn = FNS[t];
    char ib[96];
    VrList l;
    memset(&l, 0, sizeof l);
    /* Mostly variables that can be set now; sometimes any variable of the type. */
    unsigned cand[512];
    int nc = 0;
    for (int i = 0; i < sp->n_by_type[t] && nc < 512; i++) {
        const Var *v = spec_var(sp, sp->by_type[t][i]);
        if (is_settable(v, in->sh.state) || (chaos && rng_chance(r, 0.1))) cand[nc++] = v->vr;
    }
    l.n = nc ? 1 + rng_below(r, 3) : (chaos ? rng_below(r, 2) : 0);
    for (size_t i = 0; i < l.n; i++)
        l.vr[i] = nc ? cand[rng_below(r, (unsigned)nc)] : (sp->nvars ? rng_below(r, (unsigned)sp->nvars) : 0);
    if (chaos && l.n && rng_chance(r, 0.05)) l.vr[rng_below(r, (unsigned)l.n)] = (fmi2ValueReference)sp->nvars + rng_below(r, 50);
    if (chaos && l.n && rng_chance(r, 0.05)) l.vr[rng_below(r, (unsigned)l.n)] = rng_below(r, (unsigned)sp->nvars);
    if (chaos && l.n && rng_chance(r, 0.02)) l.null_vr = 1;
    if (chaos && l.n && rng_chance(r, 0.02)) l.null_val = 1;

    fmi2Real rv[8];
    fmi2Integer iv[8];
    fmi2String sv[8];
    int badv[8] = {0}, wild[8] = {0};
    int ptr_bad = -1; /* a String value the boundary refuses before any variable is looked at */
    for (size_t i = 0; i < l.n; i++) {
        const Var *v = spec_var(sp, l.vr[i]);
        Var dummy = {0};
        dummy.min = -INFINITY;
        dummy.max = INFINITY;
        if (!v) v = &dummy;
        switch (t) {
        case 0: rv[i] = gen_real(x, sp, v, chaos, &badv[i], &wild[i]); break;
        case 1: iv[i] = gen_int(x, v, chaos, &badv[i]); break;
        case 2: iv[i] = rng_chance(r, 0.8) ? (int)rng_below(r, 2) : (int)(rng_next(r) & 0xff) - 128; break;
        default: {
            double u = rng_unit(r);
            if (v->type == 'S' && (u < 0.55 || !chaos)) sv[i] = v->start_s;
            else if (chaos && u < 0.60) sv[i] = NULL, ptr_bad = ptr_bad < 0 ? (int)i : ptr_bad;
            else if (chaos && u < 0.65) sv[i] = NOT_UTF8, ptr_bad = ptr_bad < 0 ? (int)i : ptr_bad;
            else if (u < 0.70) sv[i] = long_name;
            else sv[i] = GARBAGE_FILES[rng_below(r, sizeof GARBAGE_FILES / sizeof GARBAGE_FILES[0])];
        }
        }
    }
    /* The runtime's order of checks: NULL arrays; each String pointer; then
     * per variable: known, of this type, settable now, a legal value. */
    if (l.null_vr) l.bad = 1, snprintf(l.culprit, sizeof l.culprit, "argument \"vr\" is NULL");
    else if (l.null_val) l.bad = 1, snprintf(l.culprit, sizeof l.culprit, "argument \"value\" is NULL");
    else if (t == 3 && ptr_bad >= 0) l.bad = 1, snprintf(l.culprit, sizeof l.culprit, "argument \"value\"");
    else {
        for (size_t i = 0; i < l.n && !l.bad; i++) {
            const Var *v = spec_var(sp, l.vr[i]);
            if (!v) { l.bad = 1; snprintf(l.culprit, sizeof l.culprit, "unknown value reference %u", l.vr[i]); }
            else if (type_index(v->type) != t) {
                l.bad = 1;
                snprintf(l.culprit, sizeof l.culprit, "variable \"%s\" is of type %s, not %s", v->name,
                         TYPE_NAME[type_index(v->type)], TYPE_NAME[t]);
            } else if (!is_settable(v, in->sh.state)) {
                l.bad = 1;
                snprintf(l.culprit, sizeof l.culprit, "variable \"%s\" (%s) cannot be set in state %s", v->name,
                         causality_name(v->causality), STATE_NAME[in->sh.state]);
            } else if (badv[i]) {
                l.bad = 1;
                snprintf(l.culprit, sizeof l.culprit, "variable \"%s\" set to", v->name);
            }
        }
    }
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, fn)) expect = B_ERR, culprit = illegal(in, fn, ib, sizeof ib);
    else if (l.bad) expect = B_ERR, culprit = l.culprit;
    else expect = B_OK;
    const fmi2ValueReference *vr = l.null_vr ? NULL : l.vr;
    pre(x, in, fn);
    int s;
    switch (t) {
    case 0: s = x->L->SetReal(in->c, vr, l.n, l.null_val ? NULL : rv); break;
    case 1: s = x->L->SetInteger(in->c, vr, l.n, l.null_val ? NULL : iv); break;
    case 2: s = x->L->SetBoolean(in->c, vr, l.n, l.null_val ? NULL : iv); break;
    default: s = x->L->SetString(in->c, vr, l.n, l.null_val ? NULL : sv); break;
    }
    s = post(x, in, fn, s, expect, culprit);
    if (x->cfg->trace && !l.null_vr && !l.null_val)
        for (size_t i = 0; i < l.n; i++) {
            const Var *v = spec_var(sp, l.vr[i]);
            if (t == 0) fprintf(stderr, "       %s = %.17g\n", v ? v->name : "?", rv[i]);
            else if (t < 3) fprintf(stderr, "       %s = %d\n", v ? v->name : "?", iv[i]);
            else fprintf(stderr, "       %s = \"%s\"\n", v ? v->name : "?", sv[i] && sv[i] != NOT_UTF8 ? sv[i] : "(bad)");
        }
    if (s != fmi2OK) return;
    for (size_t i = 0; i < l.n; i++) {
        const Var *v = spec_var(sp, l.vr[i]);
        int differs = 0;
        switch (t) {
        case 0:
            differs = memcmp(&rv[i], &v->start_r, sizeof(double)) != 0;
            if (is_maxstep(sp, v)) in->sh.maxstep = rv[i];
            if (wild[i]) in->sh.wild = 1;
            break;
        case 1: differs = iv[i] != v->start_i; break;
        case 2: differs = (iv[i] != 0) != (v->start_i != 0); break;
        default: in->sh.sdirty[string_index(sp, v->vr)] = strcmp(sv[i], v->start_s) != 0; break;
        }
        if (differs && v->causality == 'p') in->sh.params_dirty = 1;
        if (differs && v->causality == 'i') in->sh.inputs_dirty = 1;
    }
}

/* ---- FMU states ---- */

/* The layout of a serialized state (crates/fmu-runtime/src/snapshot.rs):
 * 8 magic bytes "IMPACTFS", a u32 format version, then bincode 1 (fixed
 * integers, little endian, u64 lengths) of Snapshot { guid: String,
 * state: ModelState (u32 variant), time: f64, start_time: f64, stop_time:
 * Option<f64> (u8 tag), terminated_by_model: bool, outputs_stale: bool,
 * reals: Vec<f64>, integers: Vec<i32>, booleans: Vec<bool>, strings:
 * Vec<String> }. */
typedef struct {
    int ok;
    size_t off_state, off_reals;
    uint32_t state;
    double time, start, stop;
    int stop_def;
    uint64_t nreals;
    int nonfinite;
    char why[120];
} Parsed;

static int rd(const unsigned char *b, size_t n, size_t *off, void *out, size_t k) {
    if (*off + k > n) return 0;
    memcpy(out, b + *off, k);
    *off += k;
    return 1;
}

static void parse_blob(const unsigned char *b, size_t n, const Spec *sp, Parsed *p) {
    memset(p, 0, sizeof *p);
    size_t off = 0;
    uint32_t version;
    uint64_t len;
#define NEED(cond, msg) do { if (!(cond)) { snprintf(p->why, sizeof p->why, "%s at byte %zu", msg, off); return; } } while (0)
    NEED(n >= 12 && memcmp(b, "IMPACTFS", 8) == 0, "no IMPACTFS magic");
    off = 8;
    NEED(rd(b, n, &off, &version, 4) && version == 1, "format version is not 1");
    NEED(rd(b, n, &off, &len, 8) && len == strlen(sp->guid) && off + len <= n, "GUID length");
    NEED(memcmp(b + off, sp->guid, len) == 0, "GUID differs");
    off += len;
    p->off_state = off;
    NEED(rd(b, n, &off, &p->state, 4) && p->state < ST_COUNT, "state variant");
    NEED(rd(b, n, &off, &p->time, 8) && rd(b, n, &off, &p->start, 8), "times");
    unsigned char tag, flag;
    NEED(rd(b, n, &off, &tag, 1) && tag <= 1, "stop-time tag");
    p->stop_def = tag;
    if (tag) NEED(rd(b, n, &off, &p->stop, 8), "stop time");
    NEED(rd(b, n, &off, &flag, 1) && flag <= 1 && rd(b, n, &off, &flag, 1) && flag <= 1, "flags");
    NEED(rd(b, n, &off, &p->nreals, 8) && p->nreals == (uint64_t)sp->n_reals, "number of Reals");
    p->off_reals = off;
    for (uint64_t i = 0; i < p->nreals; i++) {
        double v;
        NEED(rd(b, n, &off, &v, 8), "Reals");
        if (!isfinite(v)) p->nonfinite = 1;
    }
    NEED(rd(b, n, &off, &len, 8) && len == (uint64_t)sp->n_by_type[1] && off + 4 * len <= n, "Integers");
    off += 4 * len;
    NEED(rd(b, n, &off, &len, 8) && len == (uint64_t)sp->n_by_type[2] && off + len <= n, "Booleans");
    off += len;
    NEED(rd(b, n, &off, &len, 8) && len == (uint64_t)sp->n_by_type[3], "Strings");
    for (uint64_t i = 0; i < len; i++) {
        uint64_t sl;
        NEED(rd(b, n, &off, &sl, 8) && off + sl <= n, "String");
        off += sl;
    }
    NEED(off == n, "trailing bytes");
#undef NEED
    p->ok = 1;
}

static void forget_saved(Ctx *x, Saved *sv) {
    *sv = x->saved[--x->nsaved];
}

/* Which state to pass: 0 NULL, 1 foreign, 2 one of ours (if any). */
static int pick_state_kind(Ctx *x, int chaos) {
    if (!chaos) return x->nsaved ? 2 : -1;
    double u = rng_unit(&x->rng);
    if (u < 0.05) return 0;
    if (u < 0.10) return 1;
    return x->nsaved ? 2 : (u < 0.5 ? 0 : 1);
}

static int serialize_into(Ctx *x, Inst *in, Saved *sv, int chaos, unsigned char **bytes, size_t *size);

static void op_get_state(Ctx *x, Inst *in, int chaos) {
    char ib[96];
    Rng *r = &x->rng;
    double u = rng_unit(r);
    fmi2FMUstate slot = NULL;
    Saved *over = NULL;
    int null_ptr = chaos && u < 0.04, foreign = chaos && !null_ptr && u < 0.08;
    if (!null_ptr && !foreign && x->nsaved && u < 0.3) {
        over = &x->saved[rng_below(r, (unsigned)x->nsaved)];
        slot = over->s;
    }
    if (foreign) slot = x->foreign;
    if (!over && !foreign && x->nsaved >= MAXSTATES) return;
    unsigned expect = B_OK;
    const char *culprit = NULL;
    if (!allowed(in, F_GetFMUstate)) expect = B_ERR, culprit = illegal(in, F_GetFMUstate, ib, sizeof ib);
    else if (null_ptr) expect = B_ERR, culprit = "argument \"FMUstate\" is NULL";
    else if (foreign) expect = B_ERR, culprit = "foreign pointer";
    pre(x, in, F_GetFMUstate);
    int s = x->L->GetFMUstate(in->c, null_ptr ? NULL : &slot);
    if (post(x, in, F_GetFMUstate, s, expect, culprit) != fmi2OK) return;
    if (over && slot != over->s) fail(x, "fmi2GetFMUstate replaced a state it was asked to overwrite");
    if (!slot) {
        fail(x, "fmi2GetFMUstate returned OK and a NULL state");
        return;
    }
    Saved *sv = over ? over : &x->saved[x->nsaved++];
    sv->s = slot;
    sv->spi = in->spi;
    sv->unknown = 0;
    sv->sh = in->sh;
    sv->sh.nonfinite = 0;
    if (in->sh.wild || in->sh.inputs_dirty || in->sh.params_dirty) {
        /* Physics may have produced a NaN somewhere: look at the Reals. */
        unsigned char *b = NULL;
        size_t n = 0;
        if (serialize_into(x, in, sv, 0, &b, &n) && b) {
            Parsed p;
            parse_blob(b, n, spec_of(x, in), &p);
            sv->sh.nonfinite = p.nonfinite;
        }
        free(b);
    }
}

/* fmi2SerializedFMUstateSize + fmi2SerializeFMUstate of sv through in;
 * returns 1 and the bytes when both succeeded. */
static int serialize_into(Ctx *x, Inst *in, Saved *sv, int chaos, unsigned char **bytes, size_t *size) {
    char ib[96];
    Rng *r = &x->rng;
    *bytes = NULL;
    *size = 0;
    int kind = chaos ? pick_state_kind(x, 1) : 2;
    fmi2FMUstate st = kind == 0 ? NULL : kind == 1 ? (fmi2FMUstate)x->foreign : sv ? sv->s : NULL;
    if (kind == 2 && !sv) return 0;
    int null_size = chaos && rng_chance(r, 0.04);
    unsigned expect = B_OK;
    const char *culprit = NULL;
    if (!allowed(in, F_SerializedFMUstateSize)) expect = B_ERR, culprit = illegal(in, F_SerializedFMUstateSize, ib, sizeof ib);
    else if (kind == 0) expect = B_ERR, culprit = "argument \"FMUstate\" is NULL";
    else if (kind == 1) expect = B_ERR, culprit = "not an FMUstate of this FMU";
    else if (null_size) expect = B_ERR, culprit = "argument \"size\" is NULL";
    size_t n = 0;
    pre(x, in, F_SerializedFMUstateSize);
    int s = x->L->SerializedFMUstateSize(in->c, st, null_size ? NULL : &n);
    if (post(x, in, F_SerializedFMUstateSize, s, expect, culprit) != fmi2OK) {
        if (chaos && rng_chance(r, 0.5)) {
            /* serialize anyway, now in the Error state the failure left */
            unsigned char tmp[64];
            pre(x, in, F_SerializeFMUstate);
            s = x->L->SerializeFMUstate(in->c, st, (fmi2Byte *)tmp, sizeof tmp);
            post(x, in, F_SerializeFMUstate, s, B_ERR, illegal(in, F_SerializeFMUstate, ib, sizeof ib));
        }
        return 0;
    }
    if (n < 12 || n > (1u << 24)) {
        fail(x, "fmi2SerializedFMUstateSize gave an implausible size %zu", n);
        return 0;
    }
    double u = chaos ? rng_unit(r) : 1.0;
    size_t give = u < 0.04 ? n + 1 : u < 0.08 ? n - 1 : n;
    int null_buf = u >= 0.08 && u < 0.11;
    unsigned char *buf = malloc(n + 1);
    expect = B_OK;
    culprit = NULL;
    if (!allowed(in, F_SerializeFMUstate)) expect = B_ERR, culprit = illegal(in, F_SerializeFMUstate, ib, sizeof ib);
    else if (give != n) expect = B_ERR, culprit = "bytes given, the state needs";
    else if (null_buf) expect = B_ERR, culprit = "argument \"serializedState\" is NULL";
    pre(x, in, F_SerializeFMUstate);
    s = x->L->SerializeFMUstate(in->c, st, null_buf ? NULL : (fmi2Byte *)buf, give);
    if (post(x, in, F_SerializeFMUstate, s, expect, culprit) != fmi2OK) {
        free(buf);
        return 0;
    }
    const Spec *owner = &x->cfg->specs[sv->spi];
    Parsed p;
    parse_blob(buf, n, owner, &p);
    if (!p.ok && !sv->unknown) {
        fail(x, "a serialized state of %s does not have the documented layout: %s", owner->id, p.why);
    } else if (!sv->unknown) {
        if ((int)p.state != sv->sh.state)
            fail(x, "the serialized state says %s, the state was taken in %s", STATE_NAME[p.state], STATE_NAME[sv->sh.state]);
        if (sv->sh.time_known && memcmp(&p.time, &sv->sh.time, 8) != 0)
            fail(x, "the serialized state holds time %.17g, the instance was at %.17g", p.time, sv->sh.time);
    }
    *bytes = buf;
    *size = n;
    return 1;
}

static void op_serialize(Ctx *x, Inst *in, int chaos) {
    Saved *sv = x->nsaved ? &x->saved[rng_below(&x->rng, (unsigned)x->nsaved)] : NULL;
    unsigned char *b;
    size_t n;
    if (!serialize_into(x, in, sv, chaos, &b, &n)) return;
    if (sv->unknown) { free(b); return; }
    Blob *bl;
    if (x->nblob < MAXBLOBS) bl = &x->blob[x->nblob++];
    else {
        bl = &x->blob[rng_below(&x->rng, MAXBLOBS)];
        free(bl->bytes);
    }
    bl->bytes = b;
    bl->size = n;
    bl->spi = sv->spi;
    bl->sh = sv->sh;
}

static void op_set_state(Ctx *x, Inst *in, int chaos) {
    char ib[96];
    int kind = pick_state_kind(x, chaos);
    if (kind < 0) return;
    Saved *sv = kind == 2 ? &x->saved[rng_below(&x->rng, (unsigned)x->nsaved)] : NULL;
    fmi2FMUstate st = kind == 0 ? NULL : kind == 1 ? (fmi2FMUstate)x->foreign : sv->s;
    unsigned expect = B_OK;
    const char *culprit = NULL;
    char gb[160];
    int unknown = 0;
    if (!allowed(in, F_SetFMUstate)) expect = B_ERR, culprit = illegal(in, F_SetFMUstate, ib, sizeof ib);
    else if (kind == 0) expect = B_ERR, culprit = "argument \"FMUstate\" is NULL";
    else if (kind == 1) expect = B_ERR, culprit = "not an FMUstate of this FMU";
    else if (sv->spi != in->spi) {
        expect = B_ERR;
        snprintf(gb, sizeof gb, "the state belongs to the FMU with GUID %s", x->cfg->specs[sv->spi].guid);
        culprit = gb;
    } else if (sv->unknown) expect = MAY_FAIL, unknown = 1;
    else if (sv->sh.nonfinite) expect = B_ERR, culprit = "non-finite Real";
    else if (!state_belongs(sv->sh.state, in->iface)) expect = B_ERR, culprit = "never has";
    else if (strings_dirty(&sv->sh) && (sv->sh.state == ST_SC || sv->sh.state == ST_SF || sv->sh.state == ST_EM ||
                                        sv->sh.state == ST_CT || sv->sh.state == ST_T))
        expect = MAY_FAIL;
    pre(x, in, F_SetFMUstate);
    int s = x->L->SetFMUstate(in->c, st);
    s = post(x, in, F_SetFMUstate, s, expect, culprit);
    if (unknown) {
        /* Nobody knows what the corrupted bytes said: reset to a known state. */
        pre(x, in, F_Reset);
        int r = x->L->Reset(in->c);
        in->sh.state = ST_E; /* any message goes with Reset's own checks below */
        r = post(x, in, F_Reset, r, B_OK | B_ERR, NULL);
        if (r == fmi2OK) shadow_fresh(&in->sh, spec_of(x, in));
        else in->sh.state = ST_F; /* the bytes said Fatal: only free remains */
        return;
    }
    if (s == fmi2OK) {
        in->sh = sv->sh;
    } else if (s == fmi2Error && expect == MAY_FAIL) {
        /* The values were written before the tables failed to load. */
        in->sh.time_known = 0;
        memcpy(in->sh.sdirty, sv->sh.sdirty, sizeof in->sh.sdirty);
    }
}

static void op_free_state(Ctx *x, Inst *in, int chaos) {
    char ib[96];
    Rng *r = &x->rng;
    double u = rng_unit(r);
    fmi2FMUstate slot = NULL;
    fmi2FMUstate *ptr = &slot;
    Saved *sv = NULL;
    unsigned expect = B_OK;
    const char *culprit = NULL;
    if (chaos && u < 0.05) ptr = NULL;
    else if (chaos && u < 0.10) slot = NULL;
    else if (chaos && u < 0.15) slot = x->foreign, expect = B_ERR, culprit = "not an FMUstate of this FMU";
    else if (x->nsaved) sv = &x->saved[rng_below(r, (unsigned)x->nsaved)], slot = sv->s;
    if (!allowed(in, F_FreeFMUstate)) expect = B_ERR, culprit = illegal(in, F_FreeFMUstate, ib, sizeof ib);
    pre(x, in, F_FreeFMUstate);
    int s = x->L->FreeFMUstate(in->c, ptr);
    if (post(x, in, F_FreeFMUstate, s, expect, culprit) != fmi2OK || !sv) return;
    if (slot != NULL) fail(x, "fmi2FreeFMUstate left the state pointer non-NULL");
    forget_saved(x, sv);
}

/* Structured damage to serialized bytes, each with a known outcome. */
enum { M_NONE, M_TRUNC, M_HEADER, M_NONFINITE, M_REAL, M_STATE, M_BADSTATE, M_RANDOM, M_GARBAGE, M_NULL, M_EMPTY };

static void op_deserialize(Ctx *x, Inst *in, int chaos) {
    char ib[96], gb[320];
    Rng *r = &x->rng;
    const Spec *sp = spec_of(x, in);
    Blob *src = x->nblob ? &x->blob[rng_below(r, (unsigned)x->nblob)] : NULL;
    int m = M_NONE;
    if (!src) m = chaos ? (rng_chance(r, 0.5) ? M_GARBAGE : M_EMPTY) : -1;
    else if (chaos) {
        double u = rng_unit(r);
        m = u < 0.55 ? M_NONE : u < 0.60 ? M_TRUNC : u < 0.64 ? M_HEADER : u < 0.70 ? M_NONFINITE : u < 0.78 ? M_REAL
          : u < 0.82 ? M_STATE : u < 0.84 ? M_BADSTATE : u < 0.92 ? M_RANDOM : u < 0.95 ? M_GARBAGE : u < 0.975 ? M_NULL : M_EMPTY;
    }
    if (m < 0) return;
    unsigned char *buf = NULL;
    size_t n = 0;
    Shadow sh;
    int spi = src ? src->spi : in->spi;
    memset(&sh, 0, sizeof sh);
    if (src) {
        n = src->size;
        buf = malloc(n ? n : 1);
        memcpy(buf, src->bytes, n);
        sh = src->sh;
    }
    Parsed p;
    memset(&p, 0, sizeof p);
    if (src) parse_blob(buf, n, &x->cfg->specs[src->spi], &p);
    if (src && !p.ok && m != M_NONE && m != M_TRUNC && m != M_GARBAGE && m != M_NULL && m != M_EMPTY) m = M_NONE;
    const Spec *owner = &x->cfg->specs[spi];
    int des_bad = 0, unknown = 0;
    switch (m) {
    case M_TRUNC: n = rng_below(r, (unsigned)n); des_bad = 1; break;
    case M_HEADER: buf[rng_below(r, 12)] ^= (unsigned char)(1 + rng_below(r, 255)); des_bad = 1; break;
    case M_NONFINITE:
    case M_REAL: {
        if (!p.nreals) { m = M_NONE; break; }
        int j = (int)rng_below(r, (unsigned)p.nreals);
        double v;
        unsigned vr = owner->by_type[0][j];
        const Var *var = spec_var(owner, vr);
        if (m == M_NONFINITE) {
            v = rng_chance(r, 0.5) ? NAN : -INFINITY;
            sh.nonfinite = 1;
        } else if (is_maxstep(owner, var)) {
            v = var->start_r * pow(10.0, 2.0 * rng_unit(r) - 1.0);
            sh.maxstep = v;
        } else {
            v = (rng_chance(r, 0.5) ? 1e12 : -3.0) * (0.5 + rng_unit(r));
            sh.wild = 1;
            sh.params_dirty = 1;
        }
        memcpy(buf + p.off_reals + 8 * (size_t)j, &v, 8);
        break;
    }
    case M_STATE: {
        /* Instantiated .. Terminated, EventMode, ContinuousTimeMode (of
         * either interface: restoring checks the instance's) */
        static const uint32_t GENUINE[] = {ST_I, ST_IM, ST_SC, ST_SF, ST_T, ST_EM, ST_CT};
        uint32_t s = GENUINE[rng_below(r, sizeof GENUINE / sizeof GENUINE[0])];
        memcpy(buf + p.off_state, &s, 4);
        sh.state = (int)s;
        break;
    }
    case M_BADSTATE: {
        uint32_t s = ST_COUNT + rng_below(r, 1000);
        memcpy(buf + p.off_state, &s, 4);
        des_bad = 1;
        break;
    }
    case M_RANDOM: {
        int flips = 1 + (int)rng_below(r, 3);
        for (int i = 0; i < flips; i++) buf[12 + rng_below(r, (unsigned)(n - 12))] ^= (unsigned char)(1u << rng_below(r, 8));
        unknown = 1;
        break;
    }
    case M_GARBAGE: {
        free(buf);
        n = rng_below(r, 64);
        buf = malloc(n + 1);
        for (size_t i = 0; i < n; i++) buf[i] = (unsigned char)rng_next(r);
        des_bad = 1;
        break;
    }
    case M_NULL: des_bad = 1; break;
    case M_EMPTY: n = 0; des_bad = 1; break;
    default: break;
    }
    double u = rng_unit(r);
    int null_slot = chaos && u < 0.04, foreign_slot = chaos && !null_slot && u < 0.07;
    Saved *over = NULL;
    fmi2FMUstate slot = NULL;
    if (!null_slot && !foreign_slot && x->nsaved && u < 0.2) over = &x->saved[rng_below(r, (unsigned)x->nsaved)], slot = over->s;
    if (foreign_slot) slot = x->foreign;
    if (!over && x->nsaved >= MAXSTATES) { free(buf); return; }
    unsigned expect = B_OK;
    const char *culprit = NULL;
    if (!allowed(in, F_DeSerializeFMUstate)) expect = B_ERR, culprit = illegal(in, F_DeSerializeFMUstate, ib, sizeof ib);
    else if (m == M_NULL && n > 0) expect = B_ERR, culprit = "argument \"serializedState\" is NULL";
    else if (des_bad) expect = B_ERR, culprit = "FMU state: ";
    else if (unknown) expect = B_OK | B_ERR;
    else if (spi != in->spi) {
        expect = B_ERR;
        snprintf(gb, sizeof gb, "the state belongs to the FMU with GUID %s, not %s", owner->guid, sp->guid);
        culprit = gb;
    } else if (null_slot) expect = B_ERR, culprit = "argument \"FMUstate\" is NULL";
    else if (foreign_slot) expect = B_ERR, culprit = "foreign pointer";
    if (unknown && (null_slot || foreign_slot || spi != in->spi)) expect = B_ERR;
    pre(x, in, F_DeSerializeFMUstate);
    int s = x->L->DeSerializeFMUstate(in->c, m == M_NULL ? NULL : (const fmi2Byte *)buf, n, null_slot ? NULL : &slot);
    free(buf);
    if (post(x, in, F_DeSerializeFMUstate, s, expect, culprit) != fmi2OK) return;
    if (!slot) {
        fail(x, "fmi2DeSerializeFMUstate returned OK and a NULL state");
        return;
    }
    if (over && slot != over->s) fail(x, "fmi2DeSerializeFMUstate replaced a state it was asked to overwrite");
    Saved *sv = over ? over : &x->saved[x->nsaved++];
    sv->s = slot;
    sv->spi = spi;
    sv->unknown = unknown;
    sv->sh = sh;
}

/* ---- the step ---- */

static void op_do_step(Ctx *x, Inst *in, int chaos) {
    Rng *r = &x->rng;
    const Spec *sp = spec_of(x, in);
    Shadow *sh = &in->sh;
    char ib[96];
    double t = sh->time, h;
    double u = chaos ? rng_unit(r) : 0.0;
    if (u > 0.97) t = NAN;
    else if (u > 0.95) t = sh->time + 1.0;
    else if (u > 0.93) t = sh->time - 0.5 * fmax(1.0, fabs(sh->time));
    else if (u > 0.90) t = sh->time * (1.0 + 1e-13) + 1e-13; /* within the tolerance */
    double w = chaos ? rng_unit(r) : rng_unit(r) * 0.7;
    double base = sp->step > 0 ? sp->step : 1e-2;
    if (w < 0.40) h = base;
    else if (w < 0.55) h = base * (0.01 + 3.0 * rng_unit(r));
    else if (w < 0.62) h = base * 0.5;
    else if (w < 0.70) h = sh->stop_def && sh->stop > t ? sh->stop - t : base * 10.0; /* exactly to the stop */
    else if (w < 0.74) h = 1e-9;
    else if (w < 0.78) h = 0.0;
    else if (w < 0.82) h = -base;
    else if (w < 0.85) h = NAN;
    else if (w < 0.87) h = INFINITY;
    else if (w < 0.88) h = -INFINITY;
    else if (w < 0.92) h = -0.0;
    else h = sh->stop_def && isfinite(sh->stop) ? (sh->stop - t) + 1e6 + 1e300 * rng_unit(r) : base * 100.0;
    /* Keep a legal step within the sub-step budget (see SUBSTEP_BUDGET). */
    if (isfinite(h) && h > 0 && sh->maxstep > 0 && h / sh->maxstep > SUBSTEP_BUDGET &&
        !(sh->stop_def && t + h > sh->stop + TIME_TOLERANCE * fmax(fabs(sh->stop), 1.0)))
        h = sh->maxstep * SUBSTEP_BUDGET;
    if (isfinite(h) && h > 1e6 && !sh->stop_def) h = base; /* an unbounded enormous step: see test_robustness.py */
    unsigned expect;
    const char *culprit = NULL;
    double end = t + h;
    if (!allowed(in, F_DoStep)) expect = B_ERR, culprit = illegal(in, F_DoStep, ib, sizeof ib);
    else if (isnan(h) || h <= 0.0 || isinf(h)) expect = B_ERR, culprit = "communicationStepSize";
    else if (!isfinite(t) || fabs(t - sh->time) > TIME_TOLERANCE * fmax(fabs(sh->time), 1.0))
        expect = B_ERR, culprit = "currentCommunicationPoint";
    else if (sh->stop_def && end > sh->stop + TIME_TOLERANCE * fmax(fabs(sh->stop), 1.0))
        expect = B_ERR, culprit = "passes the stop time";
    else expect = MAY_FAIL;
    pre(x, in, F_DoStep);
    int s = x->L->DoStep(in->c, t, h, rng_chance(r, 0.5));
    s = post(x, in, F_DoStep, s, expect, culprit);
    if (s == fmi2OK || s == fmi2Warning) {
        sh->time = end;
        if (!in->saw_error || rng_chance(r, 0.3)) {
            /* After a step every Real output is a finite number (or the block said why not). */
            fmi2Real y[512];
            size_t ny = (size_t)(sp->n_real_outputs < 512 ? sp->n_real_outputs : 512);
            pre(x, in, F_GetReal);
            int g2 = x->L->GetReal(in->c, sp->real_outputs, ny, y);
            if (post(x, in, F_GetReal, g2, B_OK, NULL) == fmi2OK) {
                for (size_t i = 0; i < ny; i++)
                    if (!isfinite(y[i])) {
                        x->st->nonfinite_outputs++;
                        if (x->st->nonfinite_outputs == 1) {
                            x->st->first_nonfinite_seq = x->seq;
                            snprintf(x->st->first_nonfinite, sizeof x->st->first_nonfinite, "%s.%s = %g at t = %g (sequence %llu)",
                                     sp->id, spec_var(sp, sp->real_outputs[i])->name, y[i], end, (unsigned long long)x->seq);
                        }
                        break;
                    }
            }
        }
    } else if (s == fmi2Discard) {
        sh->state = ST_SF;
    }
}

/* ---- Model Exchange (FMI 2.0 section 3.2) ---- */

#define MAXVEC 64 /* room for the longest state or indicator vector, and wrong lengths beyond it */

/* Outcomes of the calls that evaluate the model: they may fail only where
 * a step may (block_may_fail), since a legal sequence keeps states and time
 * where the block's equations hold. */
static unsigned me_eval_expect(const Inst *in) { return block_may_fail(&in->sh) ? MAY_FAIL : MUST_OK; }

/* A vector length for a call that expects `n`: right, or (chaos) one off,
 * zero or far off. */
static size_t gen_length(Ctx *x, int n, int chaos) {
    Rng *r = &x->rng;
    double u = chaos ? rng_unit(r) : 1.0;
    if (u < 0.06) return (size_t)n + 1;
    if (u < 0.10 && n > 0) return (size_t)n - 1;
    if (u < 0.13) return 0;
    if (u < 0.15) return MAXVEC;
    return (size_t)n;
}

/* fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates,
 * fmi2GetNominalsOfContinuousStates: `out` receives the vector (MAXVEC
 * room). Returns the status. */
static int op_get_vector(Ctx *x, Inst *in, int fn, int chaos, fmi2Real *out) {
    const Spec *sp = spec_of(x, in);
    char ib[96], lb[96];
    fmi2GetVectorTYPE f = fn == F_GetDerivatives       ? x->L->GetDerivatives
                          : fn == F_GetEventIndicators ? x->L->GetEventIndicators
                          : fn == F_GetContinuousStates ? x->L->GetContinuousStates
                                                        : x->L->GetNominalsOfContinuousStates;
    int expected_n = fn == F_GetEventIndicators ? sp->ni : sp->nx;
    const char *argument = fn == F_GetDerivatives        ? "derivatives"
                           : fn == F_GetEventIndicators  ? "eventIndicators"
                           : fn == F_GetContinuousStates ? "x"
                                                         : "x_nominal";
    size_t n = gen_length(x, expected_n, chaos);
    int null_array = chaos && rng_chance(&x->rng, 0.05);
    unsigned expect;
    const char *culprit = NULL;
    /* The runtime's order: state, NULL array (n > 0), length, then the model. */
    if (!allowed(in, fn)) expect = B_ERR, culprit = illegal(in, fn, ib, sizeof ib);
    else if (null_array && n > 0) {
        snprintf(lb, sizeof lb, "argument \"%s\" is NULL", argument);
        expect = B_ERR, culprit = lb;
    } else if (n != (size_t)expected_n) {
        snprintf(lb, sizeof lb, "argument \"%s\" = %zu: this FMU has %d", fn == F_GetEventIndicators ? "ni" : "nx", n,
                 expected_n);
        expect = B_ERR, culprit = lb;
    } else if (fn == F_GetDerivatives || fn == F_GetEventIndicators) {
        /* They compute (in Error too: the getters of the table stay legal). */
        expect = in->sh.state == ST_E ? MAY_FAIL : me_eval_expect(in);
    } else expect = B_OK;
    for (int i = 0; i < MAXVEC; i++) out[i] = NAN;
    pre(x, in, fn);
    int s = post(x, in, fn, f(in->c, null_array ? NULL : out, n), expect, culprit);
    if (s == fmi2OK && n == (size_t)expected_n) {
        for (size_t i = 0; i < n; i++)
            if (!isfinite(out[i]) || (fn == F_GetNominalsOfContinuousStates && out[i] <= 0.0)) {
                fail(x, "%s returned element %zu = %g (a finite%s number expected)", FN[fn].name, i, out[i],
                     fn == F_GetNominalsOfContinuousStates ? ", positive" : "");
                break;
            }
    }
    return s;
}

/* fmi2SetTime: forward by a small step (legal progress), or anywhere,
 * NaN and infinities (chaos). */
static void op_set_time(Ctx *x, Inst *in, int chaos, double h) {
    Rng *r = &x->rng;
    char ib[96];
    double t = in->sh.time + h, u = chaos ? rng_unit(r) : 1.0;
    int jump = 0;
    if (u < 0.05) t = NAN;
    else if (u < 0.08) t = INFINITY;
    else if (u < 0.10) t = -INFINITY;
    else if (u < 0.20) t = in->sh.time - h * (1.0 + 10.0 * rng_unit(r)), jump = 1;
    else if (u < 0.25) t = 1e300 * rng_unit(r), jump = 1;
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_SetTime)) expect = B_ERR, culprit = illegal(in, F_SetTime, ib, sizeof ib);
    else if (!isfinite(t)) expect = B_ERR, culprit = "variable \"time\" set to";
    else expect = B_OK;
    pre(x, in, F_SetTime);
    if (post(x, in, F_SetTime, x->L->SetTime(in->c, t), expect, culprit) == fmi2OK) {
        in->sh.time = t;
        if (jump) in->sh.wild = 1; /* time tables and time-dependent inputs far outside their range */
    }
}

/* fmi2SetContinuousStates with `x` (nx values), or (chaos) wrong lengths,
 * a NULL array, NaN / infinite or far-off values. */
static void op_set_states(Ctx *x, Inst *in, int chaos, fmi2Real *xs) {
    Rng *r = &x->rng;
    const Spec *sp = spec_of(x, in);
    char ib[96], lb[96];
    size_t n = gen_length(x, sp->nx, chaos);
    int null_array = chaos && rng_chance(r, 0.05);
    int nonfinite = 0, wild = 0;
    for (size_t i = (size_t)sp->nx; i < MAXVEC; i++) xs[i] = 1.0;
    if (chaos && sp->nx > 0) {
        double u = rng_unit(r);
        size_t k = rng_below(r, (unsigned)sp->nx);
        if (u < 0.08) xs[k] = rng_chance(r, 0.5) ? NAN : rng_chance(r, 0.5) ? INFINITY : -INFINITY, nonfinite = 1;
        else if (u < 0.20) xs[k] = (rng_chance(r, 0.5) ? 1e300 : -1e12) * rng_unit(r), wild = 1;
    }
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_SetContinuousStates)) expect = B_ERR, culprit = illegal(in, F_SetContinuousStates, ib, sizeof ib);
    else if (null_array && n > 0) expect = B_ERR, culprit = "argument \"x\" is NULL";
    else if (n != (size_t)sp->nx) {
        snprintf(lb, sizeof lb, "argument \"nx\" = %zu: this FMU has %d", n, sp->nx);
        expect = B_ERR, culprit = lb;
    } else if (nonfinite) expect = B_ERR, culprit = "only finite values are accepted";
    else expect = B_OK;
    pre(x, in, F_SetContinuousStates);
    int s = x->L->SetContinuousStates(in->c, null_array ? NULL : xs, n);
    if (post(x, in, F_SetContinuousStates, s, expect, culprit) == fmi2OK && wild) in->sh.wild = 1;
}

/* fmi2NewDiscreteStates, with a NULL eventInfo now and then. */
static void op_new_discrete_states(Ctx *x, Inst *in, int chaos) {
    char ib[96];
    fmi2EventInfo info;
    memset(&info, 0xa5, sizeof info);
    int null_info = chaos && rng_chance(&x->rng, 0.08);
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_NewDiscreteStates)) expect = B_ERR, culprit = illegal(in, F_NewDiscreteStates, ib, sizeof ib);
    else if (null_info) expect = B_ERR, culprit = "argument \"fmi2eventInfo\" is NULL";
    /* The event runs the block's discrete update, which checks the inputs'
     * physics as a step does (a negative frequency is refused), so inputs
     * that differ from their starts may fail it, as they may fail fmi2DoStep. */
    else if (in->sh.inputs_dirty) expect = MAY_FAIL;
    else expect = me_eval_expect(in);
    pre(x, in, F_NewDiscreteStates);
    int s = post(x, in, F_NewDiscreteStates, x->L->NewDiscreteStates(in->c, null_info ? NULL : &info), expect, culprit);
    if (s != fmi2OK) return;
    /* One event iteration suffices and the simulation goes on (the runtime
     * settles discrete states in one pass); a next event lies ahead. */
    if (info.newDiscreteStatesNeeded != 0 || info.terminateSimulation != 0 ||
        info.valuesOfContinuousStatesChanged > 1 || info.nextEventTimeDefined > 1 ||
        (info.nextEventTimeDefined && !(info.nextEventTime > in->sh.time)))
        fail(x, "fmi2NewDiscreteStates: implausible eventInfo (needed %d, terminate %d, changed %d, next %d at %g, t = %g)",
             info.newDiscreteStatesNeeded, info.terminateSimulation, info.valuesOfContinuousStatesChanged,
             info.nextEventTimeDefined, info.nextEventTime, in->sh.time);
}

/* fmi2CompletedIntegratorStep, with NULL flags now and then. */
static void op_completed_step(Ctx *x, Inst *in, int chaos) {
    char ib[96];
    fmi2Boolean enter = 7, terminate = 7;
    double u = chaos ? rng_unit(&x->rng) : 1.0;
    int null_enter = u < 0.05, null_terminate = u >= 0.05 && u < 0.10;
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_CompletedIntegratorStep))
        expect = B_ERR, culprit = illegal(in, F_CompletedIntegratorStep, ib, sizeof ib);
    else if (null_enter) expect = B_ERR, culprit = "argument \"enterEventMode\" is NULL";
    else if (null_terminate) expect = B_ERR, culprit = "argument \"terminateSimulation\" is NULL";
    else expect = me_eval_expect(in);
    pre(x, in, F_CompletedIntegratorStep);
    int s = x->L->CompletedIntegratorStep(in->c, rng_chance(&x->rng, 0.5), null_enter ? NULL : &enter,
                                          null_terminate ? NULL : &terminate);
    if (post(x, in, F_CompletedIntegratorStep, s, expect, culprit) == fmi2OK &&
        ((enter != 0 && enter != 1) || terminate != 0))
        fail(x, "fmi2CompletedIntegratorStep: enterEventMode %d, terminateSimulation %d", enter, terminate);
}

/* One explicit Euler step of the integrator a Model Exchange master is
 * (FMI 2.0 section 3.1, the pseudo-code of a simulation): time, states,
 * derivatives, x += h dx, completed step; at an event: event mode, one
 * event iteration, back to continuous time. h = maxStep / 2 keeps Euler
 * inside the stability region RK4 is given by integrator.maxStep. */
static void me_euler_step(Ctx *x, Inst *in) {
    const Spec *sp = spec_of(x, in);
    double h = in->sh.maxstep > 0 ? 0.5 * in->sh.maxstep : 0.1 * (sp->step > 0 ? sp->step : 1e-2);
    fmi2Real xs[MAXVEC], dx[MAXVEC];
    if (op_get_vector(x, in, F_GetContinuousStates, 0, xs) != fmi2OK) return;
    if (op_get_vector(x, in, F_GetDerivatives, 0, dx) != fmi2OK) return;
    op_set_time(x, in, 0, h);
    if (in->sh.state != ST_CT) return;
    for (int i = 0; i < sp->nx; i++) xs[i] += h * dx[i];
    op_set_states(x, in, 0, xs);
    if (in->sh.state == ST_CT) op_completed_step(x, in, 0);
}

/* ---- status queries, unsupported functions, logging ---- */

static void op_status(Ctx *x, Inst *in, int fn, int chaos) {
    Rng *r = &x->rng;
    char ib[96];
    static const int kinds[] = {fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated, 4, 77, -1};
    int kind = kinds[rng_below(r, sizeof kinds / sizeof kinds[0])];
    int null_val = chaos && rng_chance(r, 0.05);
    unsigned expect = B_DISC;
    const char *culprit = NULL;
    if (fn == F_GetRealStatus && kind == fmi2LastSuccessfulTime) expect = B_OK;
    if (fn == F_GetBooleanStatus && kind == fmi2Terminated) expect = B_OK;
    if (!allowed(in, fn)) expect = B_ERR, culprit = illegal(in, fn, ib, sizeof ib);
    else if (null_val) expect = B_ERR, culprit = "argument \"value\" is NULL";
    fmi2Status sv = -1;
    fmi2Real rv = -1;
    fmi2Integer iv = -1;
    fmi2Boolean bv = -1;
    fmi2String strv = NULL;
    pre(x, in, fn);
    int s;
    switch (fn) {
    case F_GetStatus: s = x->L->GetStatus(in->c, kind, null_val ? NULL : &sv); break;
    case F_GetRealStatus: s = x->L->GetRealStatus(in->c, kind, null_val ? NULL : &rv); break;
    case F_GetIntegerStatus: s = x->L->GetIntegerStatus(in->c, kind, null_val ? NULL : &iv); break;
    case F_GetBooleanStatus: s = x->L->GetBooleanStatus(in->c, kind, null_val ? NULL : &bv); break;
    default: s = x->L->GetStringStatus(in->c, kind, null_val ? NULL : &strv); break;
    }
    int state_before = in->sh.state;
    s = post(x, in, fn, s, expect, culprit);
    if (s == fmi2Discard && in->nmsg && !strstr(in->msg[0].text, "status kind"))
        fail(x, "%s: the Discard message does not name the status kind: %s", FN[fn].name, in->msg[0].text);
    if (s == fmi2OK && fn == F_GetRealStatus && in->sh.time_known && state_before != ST_E &&
        memcmp(&rv, &in->sh.time, 8) != 0)
        fail(x, "fmi2LastSuccessfulTime is %.17g, the last step ended at %.17g", rv, in->sh.time);
    if (s == fmi2OK && fn == F_GetBooleanStatus && bv != 0 && bv != 1)
        fail(x, "fmi2Terminated status is %d, not a Boolean", bv);
}

static void op_unsupported(Ctx *x, Inst *in, int fn) {
    char ib[96];
    unsigned expect = B_ERR;
    const char *culprit = allowed(in, fn) ? "not supported" : illegal(in, fn, ib, sizeof ib);
    fmi2ValueReference vr[1] = {0};
    fmi2Real dv[1] = {1.0}, out[1];
    fmi2Integer order[1] = {1};
    pre(x, in, fn);
    int s;
    if (fn == F_GetDirectionalDerivative) s = x->L->GetDirectionalDerivative(in->c, vr, 1, vr, 1, dv, out);
    else if (fn == F_SetRealInputDerivatives) s = x->L->SetRealInputDerivatives(in->c, vr, 1, order, dv);
    else if (fn == F_GetRealOutputDerivatives) s = x->L->GetRealOutputDerivatives(in->c, vr, 1, order, out);
    else s = x->L->CancelStep(in->c);
    post(x, in, fn, s, expect, culprit);
}

static void op_debug_logging(Ctx *x, Inst *in, int chaos) {
    Rng *r = &x->rng;
    char ib[96];
    int on = rng_chance(r, 0.6);
    fmi2String cats[4];
    size_t n = rng_chance(r, 0.3) ? 0 : 1 + rng_below(r, 3);
    int null_array = chaos && n && rng_chance(r, 0.03);
    int null_at = -1;
    for (size_t i = 0; i < n; i++) {
        double u = rng_unit(r);
        if (chaos && u < 0.05) { cats[i] = NULL; if (null_at < 0) null_at = (int)i; }
        else if (chaos && u < 0.15) cats[i] = "noSuchCategory";
        else cats[i] = CATEGORY[rng_below(r, 5)];
    }
    /* The runtime applies the categories one by one, stopping at a NULL. */
    unsigned filter = in->filter;
    int unknown = 0;
    unsigned expect;
    const char *culprit = NULL;
    if (!allowed(in, F_SetDebugLogging)) expect = B_ERR, culprit = illegal(in, F_SetDebugLogging, ib, sizeof ib);
    else if (null_array) expect = B_ERR, culprit = "argument \"categories\" is NULL";
    else {
        if (n == 0) filter = on ? L_ALL : 0;
        for (size_t i = 0; i < n; i++) {
            if (!cats[i]) break;
            int k = -1;
            for (int c = 0; c < 5; c++)
                if (strcmp(cats[i], CATEGORY[c]) == 0) k = c;
            if (k < 0) unknown = 1;
            else if (on) filter |= 1u << k;
            else filter &= ~(1u << k);
        }
        if (null_at >= 0) expect = B_ERR, culprit = "argument \"categories\" is NULL";
        else expect = unknown ? B_WARN : B_OK;
    }
    pre(x, in, F_SetDebugLogging);
    int s = x->L->SetDebugLogging(in->c, on, n, null_array ? NULL : cats);
    if (allowed(in, F_SetDebugLogging) && !null_array) in->filter = filter; /* before the log check */
    post(x, in, F_SetDebugLogging, s, expect, culprit);
}

/* ---- instances ---- */

static int name_counter;

static void op_instantiate(Ctx *x, int chaos) {
    Rng *r = &x->rng;
    int k = -1;
    for (int i = 0; i < MAXINST; i++)
        if (!x->inst[i].live) { k = i; break; }
    if (k < 0) return;
    Inst *in = &x->inst[k];
    int spi = (int)rng_below(r, (unsigned)x->cfg->nspecs);
    const Spec *sp = &x->cfg->specs[spi];
    memset(in, 0, sizeof *in);
    in->magic = INST_MAGIC;
    snprintf(in->name, sizeof in->name, "s%llu.i%d", (unsigned long long)x->seq, name_counter++);
    char resbuf[4300];
    const char *name = in->name, *guid = sp->guid, *res = sp->resources;
    /* Either interface of the one binary (FMI 2.0 section 2.1.5, fmuType). */
    int type = sp->me && x->L->me && rng_chance(r, 0.5) ? fmi2ModelExchange : fmi2CoSimulation;
    const char *culprit = NULL; /* NULL: must succeed */
    if (chaos) {
        double u = rng_unit(r);
        if (u < 0.02) name = NULL, culprit = "argument \"instanceName\" is NULL";
        else if (u < 0.03) name = NOT_UTF8, culprit = "instanceName";
        else if (u < 0.05) type = rng_chance(r, 0.5) ? -1 : 7, culprit = "fmuType";
        else if (u < 0.08) guid = "{00000000-0000-0000-0000-000000000000}", culprit = "matches no block";
        else if (u < 0.09) guid = NULL, culprit = "argument \"fmuGUID\" is NULL";
        else if (u < 0.11) res = "file:///no/such/impact/resources", culprit = "cannot be read";
        else if (u < 0.12) res = "http://example.invalid/resources", culprit = "is not a file: URI";
        else if (u < 0.13) res = NULL, culprit = "argument \"fmuResourceLocation\" is NULL";
        else if (u < 0.14) snprintf(resbuf, sizeof resbuf, "%s/../modelDescription.xml", sp->resdir), res = resbuf,
                           culprit = "is not a directory";
        else if (u < 0.17) res = sp->resdir; /* a plain absolute path: accepted */
        else if (u < 0.20) snprintf(resbuf, sizeof resbuf, "file:%s", sp->resdir), res = resbuf;
        else if (u < 0.22) snprintf(resbuf, sizeof resbuf, "file://localhost%s", sp->resdir), res = resbuf;
    }
    int cbkind = chaos ? (int)rng_below(r, 20) : 5; /* 0: NULL callbacks, 1: NULL logger */
    in->cb.logger = cbkind == 1 ? NULL : logger;
    in->cb.allocateMemory = calloc;
    in->cb.freeMemory = free;
    in->cb.stepFinished = NULL;
    in->cb.componentEnvironment = in;
    int logging_on = rng_chance(r, 0.3);
    in->nolog = cbkind <= 1;
    /* A refused instance's message goes to the probe (its environment). */
    Inst *probe = &x->probe;
    memset(probe, 0, sizeof *probe);
    probe->magic = INST_MAGIC;
    snprintf(probe->name, sizeof probe->name, "%s", name && name != NOT_UTF8 ? name : "?");
    probe->filter = logging_on ? L_ALL : L_DEFAULT;
    fmi2CallbackFunctions pcb = in->cb;
    pcb.componentEnvironment = culprit ? (void *)probe : (void *)in;
    probe->in_call = culprit != NULL;
    in->in_call = culprit == NULL;
    x->call_no++;
    x->st->calls++;
    x->stray_messages = 0;
    fmi2Component c = x->L->Instantiate(name, type, guid, res, cbkind == 0 ? NULL : &pcb, rng_chance(r, 0.5), logging_on);
    probe->in_call = 0;
    in->in_call = 0;
    if (x->cfg->trace)
        fprintf(stderr, "  #%d fmi2Instantiate %-14s %-18s -> %s (expected %s)%s%s\n", x->call_no, sp->id, in->name,
                c ? "instance" : "NULL", culprit ? "NULL" : "instance", probe->nmsg ? " | " : "",
                probe->nmsg ? probe->msg[0].text : "");
    if (x->stray_messages) fail(x, "fmi2Instantiate: a message arrived outside the instance being made");
    if (culprit) {
        if (c) {
            fail(x, "fmi2Instantiate accepted an instance it must refuse (%s)", culprit);
            x->L->FreeInstance(c);
        } else if (cbkind > 1) {
            if (probe->nmsg != 1) fail(x, "fmi2Instantiate refused with %d messages (one expected)", probe->nmsg);
            else if (strncmp(probe->msg[0].text, "fmi2Instantiate: ", 17) != 0 || !strstr(probe->msg[0].text, culprit))
                fail(x, "fmi2Instantiate's refusal does not name \"%s\": %s", culprit, probe->msg[0].text);
            else if (strcmp(probe->msg[0].inst, probe->name) != 0)
                fail(x, "fmi2Instantiate's refusal names instance \"%s\", not \"%s\"", probe->msg[0].inst, probe->name);
        }
        in->magic = 0;
        return;
    }
    if (!c) {
        fail(x, "fmi2Instantiate refused %s with valid arguments (resources %s): %s", sp->id, res,
             in->nmsg ? in->msg[0].text : "(no message)");
        in->magic = 0;
        return;
    }
    if (in->nmsg) fail(x, "fmi2Instantiate logged on success: %s", in->msg[0].text);
    x->st->instances++;
    if (type == fmi2ModelExchange) x->st->me_instances++;
    in->live = 1;
    in->c = c;
    in->spi = spi;
    in->iface = type == fmi2ModelExchange ? IF_ME : IF_CS;
    in->filter = in->nolog ? 0 : logging_on ? L_ALL : L_DEFAULT;
    shadow_fresh(&in->sh, sp);
}

static void op_free(Ctx *x, Inst *in) {
    pre(x, in, F_FreeInstance);
    x->L->FreeInstance(in->c);
    in->in_call = 0;
    if (x->cfg->trace) fprintf(stderr, "  #%d fmi2FreeInstance             %-14s %s\n", x->call_no, spec_of(x, in)->id, in->name);
    if (in->nmsg) fail(x, "fmi2FreeInstance logged: %s", in->msg[0].text);
    if (x->stray_messages) fail(x, "fmi2FreeInstance: a message arrived for another instance");
    in->live = 0;
    in->magic = 0;
}

static void op_null_component(Ctx *x) {
    Rng *r = &x->rng;
    int fn = (int)rng_below(r, F_COUNT);
    if (FN[fn].interfaces == IF_ME && !x->L->me) fn = F_DoStep; /* a library without them */
    fmi2ValueReference vr[1] = {0};
    fmi2Real rv[1] = {0};
    fmi2Integer iv[1] = {0};
    fmi2FMUstate st = NULL;
    size_t sz = 0;
    fmi2Status ss;
    int s = fmi2Error;
    pre(x, NULL, fn);
    switch (fn) {
    case F_FreeInstance: x->L->FreeInstance(NULL); post(x, NULL, fn, fmi2Error, B_ERR, NULL); return;
    case F_SetDebugLogging: s = x->L->SetDebugLogging(NULL, 1, 0, NULL); break;
    case F_SetupExperiment: s = x->L->SetupExperiment(NULL, 0, 0, 0, 0, 0); break;
    case F_EnterInitializationMode: s = x->L->EnterInitializationMode(NULL); break;
    case F_ExitInitializationMode: s = x->L->ExitInitializationMode(NULL); break;
    case F_Terminate: s = x->L->Terminate(NULL); break;
    case F_Reset: s = x->L->Reset(NULL); break;
    case F_GetReal: s = x->L->GetReal(NULL, vr, 1, rv); break;
    case F_GetInteger: s = x->L->GetInteger(NULL, vr, 1, iv); break;
    case F_GetBoolean: s = x->L->GetBoolean(NULL, vr, 1, iv); break;
    case F_SetReal: s = x->L->SetReal(NULL, vr, 1, rv); break;
    case F_SetInteger: s = x->L->SetInteger(NULL, vr, 1, iv); break;
    case F_GetFMUstate: s = x->L->GetFMUstate(NULL, &st); break;
    case F_SetFMUstate: s = x->L->SetFMUstate(NULL, x->foreign); break;
    case F_FreeFMUstate: s = x->L->FreeFMUstate(NULL, &st); break;
    case F_SerializedFMUstateSize: s = x->L->SerializedFMUstateSize(NULL, x->foreign, &sz); break;
    case F_DoStep: s = x->L->DoStep(NULL, 0.0, 0.1, 1); break;
    case F_CancelStep: s = x->L->CancelStep(NULL); break;
    case F_GetStatus: s = x->L->GetStatus(NULL, 0, &ss); break;
    case F_GetRealStatus: s = x->L->GetRealStatus(NULL, 2, rv); break;
    case F_EnterEventMode: s = x->L->EnterEventMode(NULL); break;
    case F_SetTime: s = x->L->SetTime(NULL, 0.0); break;
    case F_SetContinuousStates: s = x->L->SetContinuousStates(NULL, rv, 1); break;
    case F_GetDerivatives: s = x->L->GetDerivatives(NULL, rv, 1); break;
    case F_GetEventIndicators: s = x->L->GetEventIndicators(NULL, rv, 1); break;
    default: s = x->L->GetBooleanStatus(NULL, 3, iv); break;
    }
    post(x, NULL, fn, s, B_ERR, NULL);
}

/* ---------------------------------------------------------------- driving */

/* While stepping (either interface): save, serialize, restore or
 * deserialize an FMU state, or terminate; u in [0, 1) picks which. */
static void op_states_or_terminate(Ctx *x, Inst *in, double u) {
    if (u < 0.36) op_get_state(x, in, 0);
    else if (u < 0.54) op_serialize(x, in, 0);
    else if (u < 0.72) op_set_state(x, in, 0);
    else if (u < 0.86) op_deserialize(x, in, 0);
    else op_plain(x, in, F_Terminate);
}

/* The call that moves an instance on through its life (so that sequences
 * reach every state), with valid arguments. */
static void op_progress(Ctx *x, Inst *in) {
    Rng *r = &x->rng;
    double u = rng_unit(r);
    const Spec *sp = spec_of(x, in);
    switch (in->sh.state) {
    case ST_I:
        if (u < 0.4) op_setup(x, in, 0);
        else if (u < 0.85) op_plain(x, in, F_EnterInitializationMode);
        else op_set(x, in, 0, 0);
        break;
    case ST_IM:
        if (u < 0.25) op_set(x, in, sp->n_real_inputs ? 0 : 2, 0);
        else if (u < 0.35) op_set(x, in, 0, 0);
        else op_plain(x, in, F_ExitInitializationMode);
        break;
    case ST_SC:
        if (u < 0.62) op_do_step(x, in, 0);
        else if (u < 0.72) op_set(x, in, 0, 0);
        else if (u < 0.78) op_get(x, in, 0, 0);
        else op_states_or_terminate(x, in, (u - 0.78) / 0.22);
        break;
    case ST_SF: op_plain(x, in, F_Terminate); break;
    /* Model Exchange: the event iteration, then integration, events now and then. */
    case ST_EM:
        if (u < 0.30) op_new_discrete_states(x, in, 0);
        else if (u < 0.80) op_plain(x, in, F_EnterContinuousTimeMode);
        else if (u < 0.86) op_set(x, in, 0, 0);
        else op_states_or_terminate(x, in, (u - 0.86) / 0.14);
        break;
    case ST_CT: {
        fmi2Real v[MAXVEC];
        if (u < 0.55) me_euler_step(x, in);
        else if (u < 0.62) op_get_vector(x, in, F_GetEventIndicators, 0, v);
        else if (u < 0.66) op_get_vector(x, in, F_GetNominalsOfContinuousStates, 0, v);
        else if (u < 0.72) op_set(x, in, 0, 0);
        else if (u < 0.76) op_get(x, in, 0, 0);
        else if (u < 0.82) op_plain(x, in, F_EnterEventMode);
        else op_states_or_terminate(x, in, (u - 0.82) / 0.18);
        break;
    }
    case ST_T:
        if (u < 0.6) op_plain(x, in, F_Reset);
        else if (u < 0.8) op_get(x, in, (int)rng_below(r, 4), 0);
        else op_free(x, in);
        break;
    case ST_E:
        if (u < 0.8) op_plain(x, in, F_Reset);
        else op_free(x, in);
        break;
    default: op_free(x, in); break;
    }
}

/* Any function, on any instance, with arguments that are often wrong. */
static void op_random(Ctx *x, Inst *in) {
    Rng *r = &x->rng;
    int fn = (int)rng_below(r, F_COUNT + 2);
    if (fn < F_COUNT && FN[fn].interfaces == IF_ME && !x->L->me) fn = F_DoStep; /* a library without them */
    switch (fn) {
    case F_FreeInstance: op_free(x, in); break;
    case F_SetDebugLogging: op_debug_logging(x, in, 1); break;
    case F_SetupExperiment: op_setup(x, in, 1); break;
    case F_EnterInitializationMode:
    case F_ExitInitializationMode:
    case F_Terminate:
    case F_Reset: op_plain(x, in, fn); break;
    case F_GetReal: case F_GetInteger: case F_GetBoolean: case F_GetString: op_get(x, in, fn - F_GetReal, 1); break;
    case F_SetReal: case F_SetInteger: case F_SetBoolean: case F_SetString: op_set(x, in, fn - F_SetReal, 1); break;
    case F_GetFMUstate: op_get_state(x, in, 1); break;
    case F_SetFMUstate: op_set_state(x, in, 1); break;
    case F_FreeFMUstate: op_free_state(x, in, 1); break;
    case F_SerializedFMUstateSize:
    case F_SerializeFMUstate: op_serialize(x, in, 1); break;
    case F_DeSerializeFMUstate: op_deserialize(x, in, 1); break;
    case F_GetDirectionalDerivative:
    case F_SetRealInputDerivatives:
    case F_GetRealOutputDerivatives:
    case F_CancelStep: op_unsupported(x, in, fn); break;
    case F_DoStep: op_do_step(x, in, 1); break;
    case F_GetStatus: case F_GetRealStatus: case F_GetIntegerStatus: case F_GetBooleanStatus: case F_GetStringStatus:
        op_status(x, in, fn, 1);
        break;
    case F_EnterEventMode: case F_EnterContinuousTimeMode: op_plain(x, in, fn); break;
    case F_NewDiscreteStates: op_new_discrete_states(x, in, 1); break;
    case F_CompletedIntegratorStep: op_completed_step(x, in, 1); break;
    case F_SetTime: op_set_time(x, in, 1, spec_of(x, in)->step); break;
    case F_SetContinuousStates: {
        /* near the present states when they can be read, else arbitrary */
        fmi2Real xs[MAXVEC];
        for (int i = 0; i < MAXVEC; i++) xs[i] = 1.0;
        if (allowed(in, F_GetContinuousStates) && in->sh.state != ST_E) op_get_vector(x, in, F_GetContinuousStates, 0, xs);
        for (int i = 0; i < MAXVEC; i++) if (!isfinite(xs[i])) xs[i] = 1.0;
        op_set_states(x, in, 1, xs);
        break;
    }
    case F_GetDerivatives: case F_GetEventIndicators: case F_GetContinuousStates: case F_GetNominalsOfContinuousStates: {
        fmi2Real v[MAXVEC];
        op_get_vector(x, in, fn, 1, v);
        break;
    }
    default: op_do_step(x, in, 1); break; /* steps twice as often as the rest */
    }
}

/* After any error: reset, initialize with the defaults, one step; it must work. */
static void recover(Ctx *x, Inst *in) {
    if (in->sh.state == ST_F) return;
    op_plain(x, in, F_Reset);
    if (in->sh.state != ST_I) {
        fail(x, "after an error, fmi2Reset did not bring %s back (state %s)", in->name, STATE_NAME[in->sh.state]);
        return;
    }
    const Spec *sp = spec_of(x, in);
    pre(x, in, F_SetupExperiment);
    post(x, in, F_SetupExperiment, x->L->SetupExperiment(in->c, 0, 0.0, 0.0, 0, 0.0), B_OK, NULL);
    op_plain(x, in, F_EnterInitializationMode);
    op_plain(x, in, F_ExitInitializationMode);
    if (in->sh.state == ST_EM) {
        op_new_discrete_states(x, in, 0);
        if (in->sh.state == ST_EM) op_plain(x, in, F_EnterContinuousTimeMode);
        if (in->sh.state == ST_CT) me_euler_step(x, in);
        return;
    }
    if (in->sh.state != ST_SC) return;
    pre(x, in, F_DoStep);
    if (post(x, in, F_DoStep, x->L->DoStep(in->c, 0.0, sp->step, 1), MUST_OK, NULL) <= fmi2Warning)
        in->sh.time = sp->step;
}

static void end_sequence(Ctx *x) {
    /* Free every FMU state through an instance that may still call FreeFMUstate. */
    Inst *helper = NULL;
    for (int k = 0; k < MAXINST; k++)
        if (x->inst[k].live && ALLOWED(F_FreeFMUstate, x->inst[k].sh.state)) { helper = &x->inst[k]; break; }
    if (x->nsaved && !helper) {
        op_instantiate(x, 0);
        for (int k = 0; k < MAXINST; k++)
            if (x->inst[k].live && ALLOWED(F_FreeFMUstate, x->inst[k].sh.state)) { helper = &x->inst[k]; break; }
    }
    while (x->nsaved && helper) {
        Saved *sv = &x->saved[x->nsaved - 1];
        fmi2FMUstate slot = sv->s;
        pre(x, helper, F_FreeFMUstate);
        post(x, helper, F_FreeFMUstate, x->L->FreeFMUstate(helper->c, &slot), B_OK, NULL);
        if (slot) fail(x, "fmi2FreeFMUstate left the state pointer non-NULL");
        x->nsaved--;
    }
    if (x->nsaved) fail(x, "%d FMU states could not be freed (no instance left to free them with)", x->nsaved);
    x->nsaved = 0;
    for (int k = 0; k < MAXINST; k++) {
        Inst *in = live_inst(x, k);
        if (!in) continue;
        if (in->saw_error || rng_chance(&x->rng, 0.2)) recover(x, in);
        op_free(x, in);
    }
    for (int i = 0; i < x->nblob; i++) free(x->blob[i].bytes);
    x->nblob = 0;
}

static void run_sequence(Ctx *x) {
    Rng *r = &x->rng;
    rng_seed(r, x->cfg->seed, x->seq);
    x->call_no = 0;
    x->failed_this_seq = 0;
    name_counter = 0;
    if (x->cfg->trace) fprintf(stderr, "sequence %llu\n", (unsigned long long)x->seq);
    op_instantiate(x, rng_chance(r, 0.3));
    int length = 1 + (int)rng_below(r, 24) + (rng_chance(r, 0.3) ? (int)rng_below(r, 120) : 0);
    for (int i = 0; i < length; i++) {
        double u = rng_unit(r);
        Inst *in = pick_inst(x);
        if (!in || u < 0.06) op_instantiate(x, 1);
        else if (u < 0.08) op_null_component(x);
        else if (u < 0.085) {
            const char *p = x->L->GetTypesPlatform(), *v = x->L->GetVersion();
            if (!p || strcmp(p, "default") != 0 || !v || strcmp(v, "2.0") != 0)
                fail(x, "fmi2GetTypesPlatform/fmi2GetVersion say \"%s\"/\"%s\"", p ? p : "NULL", v ? v : "NULL");
        } else if (u < 0.55) op_progress(x, in);
        else op_random(x, in);
    }
    end_sequence(x);
}

void fuzz_worker(const FuzzConfig *cfg, Stats *st, uint64_t first, uint64_t stride, uint64_t count, double deadline) {
    static Ctx ctx;
    Ctx *x = &ctx;
    memset(x, 0, sizeof *x);
    x->cfg = cfg;
    x->L = cfg->lib;
    x->st = st;
    g = x;
    memset(long_name, 'a', sizeof long_name - 1);
    memcpy(long_name + sizeof long_name - 6, ".json", 6);
    uint64_t done = 0;
    for (uint64_t seq = first; count == 0 || done < count; seq += stride, done++) {
        if (deadline > 0 && (done & 7) == 0 && now_seconds() > deadline) break;
        st->seq_current = seq;
        x->seq = seq;
        run_sequence(x);
        st->sequences++;
    }
    st->finished = 1;
}
