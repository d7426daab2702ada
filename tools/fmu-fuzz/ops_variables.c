/* fmi2SetupExperiment, the calls without arguments that move an instance
 * through its states, and the getters and setters of all four types. */
#define _GNU_SOURCE
#include "ops.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- operations */

void op_setup(Ctx *x, Inst *in, int chaos) {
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

void op_plain(Ctx *x, Inst *in, int fn) {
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

void op_get(Ctx *x, Inst *in, int t, int chaos) {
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

void op_set(Ctx *x, Inst *in, int t, int chaos) {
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
