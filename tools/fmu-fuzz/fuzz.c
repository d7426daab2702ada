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
 * failure is replayed with `--from N --count 1 --trace`.
 *
 * This file drives the sequences; the oracle is oracle.c (the judgement of
 * each call) and the operation families are ops_*.c (the calls, see ops.h).
 */
#define _GNU_SOURCE
#include "ops.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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
    instance_names_restart();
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
    oracle_attach(x);
    values_init();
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
