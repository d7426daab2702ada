/* Status queries, the functions the FMUs do not support, debug logging,
 * fmi2Instantiate with good and bad arguments, fmi2FreeInstance, and calls
 * with a NULL component. */
#define _GNU_SOURCE
#include "ops.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- status queries, unsupported functions, logging ---- */

void op_status(Ctx *x, Inst *in, int fn, int chaos) {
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

void op_unsupported(Ctx *x, Inst *in, int fn) {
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

void op_debug_logging(Ctx *x, Inst *in, int chaos) {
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

void instance_names_restart(void) { name_counter = 0; }

void op_instantiate(Ctx *x, int chaos) {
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
    in->cb.logger = cbkind == 1 ? NULL : record_message;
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

void op_free(Ctx *x, Inst *in) {
    pre(x, in, F_FreeInstance);
    x->L->FreeInstance(in->c);
    in->in_call = 0;
    if (x->cfg->trace) fprintf(stderr, "  #%d fmi2FreeInstance             %-14s %s\n", x->call_no, spec_of(x, in)->id, in->name);
    if (in->nmsg) fail(x, "fmi2FreeInstance logged: %s", in->msg[0].text);
    if (x->stray_messages) fail(x, "fmi2FreeInstance: a message arrived for another instance");
    in->live = 0;
    in->magic = 0;
}

void op_null_component(Ctx *x) {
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
