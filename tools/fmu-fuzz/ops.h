/* The operation families: each generates one FMI call (its arguments
 * right, or with `chaos` often wrong), says what the oracle must accept
 * from it, makes it through pre/post (oracle.h) and moves the instance's
 * shadow on. fuzz.c drives them. */
#ifndef FMUFUZZ_OPS_H
#define FMUFUZZ_OPS_H

#include "oracle.h"

#define MAXVEC 64 /* room for the longest state or indicator vector, and wrong lengths beyond it */

/* ---- values.c: values and value references, and why a call must refuse them ---- */
typedef struct {
    fmi2ValueReference vr[8];
    size_t n;
    int null_vr, null_val;
    char culprit[300];
    int bad; /* the call must fail, with `culprit` in the message */
} VrList;

/* String values the runtime must survive: missing, empty, outside the resources, a directory. */
extern const char *const GARBAGE_FILES[6];
#define LONG_NAME_SIZE 1200
/* A file name of LONG_NAME_SIZE - 1 characters (values_init fills it). */
extern char long_name[LONG_NAME_SIZE];
/* Not UTF-8; compared by address, so that a trace never prints it. */
extern const char NOT_UTF8[];
extern const char *const TYPE_NAME[4];
void values_init(void);
int is_settable(const Var *v, int state);
const char *causality_name(char c);
int is_maxstep(const Spec *sp, const Var *v);
double gen_real(Ctx *x, const Spec *sp, const Var *v, int chaos, int *bad, int *wild);
int gen_int(Ctx *x, const Var *v, int chaos, int *bad);
void gen_vrs(Ctx *x, const Spec *sp, int t, int chaos, VrList *l);
void get_culprit(const Spec *sp, int t, VrList *l);

/* ---- ops_variables.c: setup, the state-changing calls without arguments, get and set ---- */
void op_setup(Ctx *x, Inst *in, int chaos);
void op_plain(Ctx *x, Inst *in, int fn);
void op_get(Ctx *x, Inst *in, int t, int chaos);
void op_set(Ctx *x, Inst *in, int t, int chaos);

/* ---- ops_states.c: FMU states, saved and serialized ---- */
void op_get_state(Ctx *x, Inst *in, int chaos);
void op_serialize(Ctx *x, Inst *in, int chaos);
void op_set_state(Ctx *x, Inst *in, int chaos);
void op_free_state(Ctx *x, Inst *in, int chaos);
void op_deserialize(Ctx *x, Inst *in, int chaos);

/* ---- ops_step.c: the Co-Simulation step and the Model Exchange calls ---- */
void op_do_step(Ctx *x, Inst *in, int chaos);
int op_get_vector(Ctx *x, Inst *in, int fn, int chaos, fmi2Real *out);
void op_set_time(Ctx *x, Inst *in, int chaos, double h);
void op_set_states(Ctx *x, Inst *in, int chaos, fmi2Real *xs);
void op_new_discrete_states(Ctx *x, Inst *in, int chaos);
void op_completed_step(Ctx *x, Inst *in, int chaos);
void me_euler_step(Ctx *x, Inst *in);

/* ---- ops_instances.c: status queries, unsupported functions, logging, instances ---- */
/* Sequences name their instances s<sequence>.i<n>; n starts again with every sequence. */
void instance_names_restart(void);
void op_status(Ctx *x, Inst *in, int fn, int chaos);
void op_unsupported(Ctx *x, Inst *in, int fn);
void op_debug_logging(Ctx *x, Inst *in, int chaos);
void op_instantiate(Ctx *x, int chaos);
void op_free(Ctx *x, Inst *in);
void op_null_component(Ctx *x);

#endif
