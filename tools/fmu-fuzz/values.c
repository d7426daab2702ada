/* Values for the setters: in and out of the declared ranges, non-finite,
 * extreme; value reference lists with unknown or mistyped entries, and the
 * first reason a call must refuse them. */
#define _GNU_SOURCE
#include "ops.h"

#include <limits.h>
#include <math.h>
#include <string.h>

/* ---------------------------------------------------------------- value generators */

int is_settable(const Var *v, int state) {
    if (v->causality == 'i') return 1;
    if (v->causality == 'p' && v->variability == 't') return 1;
    if (v->causality == 'p' && v->variability == 'f') return state == ST_I || state == ST_IM;
    return 0;
}

const char *causality_name(char c) {
    switch (c) {
    case 'p': return "parameter";
    case 'c': return "calculatedParameter";
    case 'i': return "input";
    case 'o': return "output";
    case 'l': return "local";
    default: return "independent";
    }
}

int is_maxstep(const Spec *sp, const Var *v) { return sp->maxstep_vr >= 0 && (int)v->vr == sp->maxstep_vr; }

/* A Real for variable v; *bad: the runtime must refuse it (non-finite, or
 * a parameter outside [min, max]); *wild: far from the start value. */
double gen_real(Ctx *x, const Spec *sp, const Var *v, int chaos, int *bad, int *wild) {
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

int gen_int(Ctx *x, const Var *v, int chaos, int *bad) {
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

const char *const GARBAGE_FILES[] = {
    "no_such_table.json", "", "../../../../../../etc/hostname", "/", "nested/dir/none.json",
    "resources/../../../../../../proc/self/cmdline",
};
char long_name[LONG_NAME_SIZE];
const char NOT_UTF8[] = "\xff\xfe\xfd.json";

/* ---------------------------------------------------------------- value reference lists */

/* n value references of type t (0..3), maybe with an unknown or a
 * mistyped one, or NULL arrays. */
void gen_vrs(Ctx *x, const Spec *sp, int t, int chaos, VrList *l) {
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

const char *const TYPE_NAME[4] = {"Real", "Integer", "Boolean", "String"};

/* The first reason a getter must fail on these value references. */
void get_culprit(const Spec *sp, int t, VrList *l) {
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

void values_init(void) {
    memset(long_name, 'a', sizeof long_name - 1);
    memcpy(long_name + sizeof long_name - 6, ".json", 6);
}
