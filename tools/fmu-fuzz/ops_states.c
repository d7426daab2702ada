/* FMU states: get, set, free, serialize and deserialize (bytes truncated,
 * corrupted, foreign), with the serialized layout checked. */
#define _GNU_SOURCE
#include "ops.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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

void op_get_state(Ctx *x, Inst *in, int chaos) {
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

void op_serialize(Ctx *x, Inst *in, int chaos) {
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

void op_set_state(Ctx *x, Inst *in, int chaos) {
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

void op_free_state(Ctx *x, Inst *in, int chaos) {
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

void op_deserialize(Ctx *x, Inst *in, int chaos) {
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
