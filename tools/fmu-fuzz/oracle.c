/* The fuzz oracle: the logger that records what each instance is told,
 * the judgement of every call (post) and the shadow predicates; see oracle.h. */
#define _GNU_SOURCE
#include "oracle.h"

#include <stdarg.h>
#include <string.h>

static Ctx *g; /* the logger's way back to the context (one worker = one thread) */

const char *const CATEGORY[5] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                 "logStatusFatal"};

void oracle_attach(Ctx *x) { g = x; }

/* ---------------------------------------------------------------- logger */

void record_message(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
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

void fail(Ctx *x, const char *fmt, ...) {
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

const Spec *spec_of(Ctx *x, const Inst *in) { return &x->cfg->specs[in->spi]; }

/* ---------------------------------------------------------------- the call protocol */

void pre(Ctx *x, Inst *in, int fn) {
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
int post(Ctx *x, Inst *in, int fn, int status, unsigned expect, const char *culprit) {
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
const char *illegal(Inst *in, int fn, char *buf, size_t n) {
    if (!(FN[fn].interfaces & in->iface))
        snprintf(buf, n, "not a function of this instance's interface (it was instantiated as %s)",
                 in->iface == IF_ME ? "fmi2ModelExchange" : "fmi2CoSimulation");
    else snprintf(buf, n, "illegal call in state %s", STATE_NAME[in->sh.state]);
    return buf;
}

int allowed(Inst *in, int fn) { return ALLOWED(fn, in->sh.state) && (FN[fn].interfaces & in->iface); }

/* ---------------------------------------------------------------- shadow helpers */

void shadow_fresh(Shadow *s, const Spec *sp) {
    memset(s, 0, sizeof *s);
    s->state = ST_I;
    s->time_known = 1;
    s->maxstep = sp->maxstep_vr >= 0 ? sp->vars[sp->maxstep_vr].start_r : 0.0;
}

int strings_dirty(const Shadow *s) {
    for (int i = 0; i < MAXSTR; i++)
        if (s->sdirty[i]) return 1;
    return 0;
}

/* Outcomes that depend on the block (validation, tables, physics). */
int block_may_fail(const Shadow *s) { return s->params_dirty || s->wild || strings_dirty(s); }

int string_index(const Spec *sp, unsigned vr) {
    int k = 0;
    for (int i = 0; i < sp->n_by_type[3]; i++, k++)
        if (sp->by_type[3][i] == vr) return k < MAXSTR ? k : MAXSTR - 1;
    return 0;
}

Inst *live_inst(Ctx *x, int k) { return x->inst[k].live ? &x->inst[k] : NULL; }

Inst *pick_inst(Ctx *x) {
    int live[MAXINST], n = 0;
    for (int k = 0; k < MAXINST; k++)
        if (x->inst[k].live) live[n++] = k;
    return n ? &x->inst[live[rng_below(&x->rng, (unsigned)n)]] : NULL;
}


/* Outcomes of the calls that evaluate the model: they may fail only where
 * a step may (block_may_fail), since a legal sequence keeps states and time
 * where the block's equations hold. */
unsigned me_eval_expect(const Inst *in) { return block_may_fail(&in->sh) ? MAY_FAIL : MUST_OK; }
