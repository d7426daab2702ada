/* The fuzz oracle's side of the driver: the shadow of every instance (the
 * state the standard puts it in, its time, what the sequence changed), the
 * per-sequence context, and the call protocol every operation follows:
 *
 *     pre(x, in, F_...);
 *     post(x, in, F_..., the call's status, the statuses allowed, culprit);
 *
 * `post` is where a call is judged: the status against the allowed set,
 * the logger messages against the status and the categories switched on,
 * an Error's message against the function's name and the culprit, then the
 * Error / Fatal transition of the shadow state. The operations (ops.h)
 * decide the allowed set from the state table (`allowed`, `illegal`) and
 * from what the sequence did to the instance (`block_may_fail`). */
#ifndef FMUFUZZ_ORACLE_H
#define FMUFUZZ_ORACLE_H

#include "fuzz.h"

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
extern const char *const CATEGORY[5]; /* indexed by fmi2Status */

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


/* Points the logger at the worker's context (messages that arrive outside
 * a call are counted there). */
void oracle_attach(Ctx *x);
/* The logger every instance is made with: records each message in its
 * instance, so that `post` can check them. */
void record_message(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                    fmi2String message, ...);
/* Counts one oracle violation and reports it (the first ones, or all with --trace). */
void fail(Ctx *x, const char *fmt, ...);
const Spec *spec_of(Ctx *x, const Inst *in);

/* ---- the call protocol ---- */
void pre(Ctx *x, Inst *in, int fn);
/* Judges a call on `in` (NULL: a call with a NULL component) that returned
 * `status` against `expect` (a set of B_* bits); `culprit`, for a call that
 * must fail, must appear in its error message. Returns status. */
int post(Ctx *x, Inst *in, int fn, int status, unsigned expect, const char *culprit);
/* Whether `fn` is allowed on `in` now (its state and its interface). */
int allowed(Inst *in, int fn);
/* The culprit text of a call that `allowed` refuses, as the runtime words it. */
const char *illegal(Inst *in, int fn, char *buf, size_t n);

/* ---- the shadow ---- */
void shadow_fresh(Shadow *s, const Spec *sp);
int strings_dirty(const Shadow *s);
/* Whether the sequence changed the instance so that the block's own checks may refuse a legal call. */
int block_may_fail(const Shadow *s);
/* What the Model Exchange calls that evaluate the model may return. */
unsigned me_eval_expect(const Inst *in);
int string_index(const Spec *sp, unsigned vr);
Inst *live_inst(Ctx *x, int k);
Inst *pick_inst(Ctx *x);

#endif
