/* pyco part glue: numpy's default_rng(seed).standard_normal() in portable C99.
 *
 * SeedSequence(seed) -> PCG64 (128-bit LCG with XSL-RR output) -> the 256-strip ziggurat,
 * the three steps of numpy.random.default_rng, so that the observer FMU draws the same
 * noise as the Python observer, bit for bit (see pyco/export/rng.py).  128-bit arithmetic
 * on two 64-bit words: no compiler extension.
 */
#ifndef PYCO_RNG_H
#define PYCO_RNG_H

#include <math.h>
#include <stdint.h>
#include "ziggurat.h"

typedef struct {
    uint64_t hi, lo;
} U128;

typedef struct {
    U128 state, inc;
} Pcg64;

static U128 u128_add(U128 a, U128 b) {
    U128 r;
    r.lo = a.lo + b.lo;
    r.hi = a.hi + b.hi + (r.lo < a.lo ? 1u : 0u);
    return r;
}

/* the high 64 bits of the 128-bit product a b */
static uint64_t mul_hi64(uint64_t a, uint64_t b) {
    const uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
    return p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

static U128 u128_mul(U128 a, U128 b) {
    U128 r;
    r.lo = a.lo * b.lo;
    r.hi = mul_hi64(a.lo, b.lo) + a.lo * b.hi + a.hi * b.lo;
    return r;
}

static void pcg64_step(Pcg64 *g) {
    static const U128 mult = {UINT64_C(2549297995355413924), UINT64_C(4865540595714422341)};
    g->state = u128_add(u128_mul(g->state, mult), g->inc);
}

static uint64_t pcg64_next(Pcg64 *g) {
    uint64_t v;
    unsigned rot;
    pcg64_step(g);
    v = g->state.hi ^ g->state.lo;
    rot = (unsigned)(g->state.hi >> 58);
    return (v >> rot) | (v << ((64u - rot) & 63u));
}

static double pcg64_double(Pcg64 *g) {
    return (double)(pcg64_next(g) >> 11) * (1.0 / 9007199254740992.0);
}

/* numpy's SeedSequence(seed).generate_state(4, uint64) for a seed < 2^64 */
static void seed_sequence(uint64_t seed, uint64_t out[4]) {
    uint32_t entropy[2], pool[4], hash = 0x43b0d7e5u, words[8], hb = 0x8b51f9ddu;
    unsigned n = 0, i, j;
    do {
        entropy[n++] = (uint32_t)(seed & 0xffffffffu);
        seed >>= 32;
    } while (seed != 0 && n < 2);
#define PYCO_HASHMIX(v, out_) do { uint32_t v_ = (v) ^ hash; hash *= 0x931e8875u; \
        v_ *= hash; v_ ^= v_ >> 16; (out_) = v_; } while (0)
#define PYCO_MIX(x, y) ((((0xca01f9ddu * (x)) - (0x4973f715u * (y))) \
        ^ (((0xca01f9ddu * (x)) - (0x4973f715u * (y))) >> 16)))
    for (i = 0; i < 4; i++) PYCO_HASHMIX(i < n ? entropy[i] : 0u, pool[i]);
    for (i = 0; i < 4; i++) {
        for (j = 0; j < 4; j++) {
            if (i != j) {
                uint32_t h;
                PYCO_HASHMIX(pool[i], h);
                pool[j] = (uint32_t)PYCO_MIX(pool[j], h);
            }
        }
    }
#undef PYCO_HASHMIX
#undef PYCO_MIX
    for (i = 0; i < 8; i++) {
        uint32_t d = pool[i % 4] ^ hb;
        hb *= 0x58f38dedu;
        d *= hb;
        d ^= d >> 16;
        words[i] = d;
    }
    for (i = 0; i < 4; i++) out[i] = (uint64_t)words[2 * i] | ((uint64_t)words[2 * i + 1] << 32);
}

/* numpy.random.default_rng(seed)'s PCG64 */
static void pcg64_seed(Pcg64 *g, uint64_t seed) {
    uint64_t v[4];
    U128 initstate, initseq;
    seed_sequence(seed, v);
    initstate.hi = v[0];
    initstate.lo = v[1];
    initseq.hi = v[2];
    initseq.lo = v[3];
    g->inc.hi = (initseq.hi << 1) | (initseq.lo >> 63);
    g->inc.lo = (initseq.lo << 1) | 1u;
    g->state.hi = 0;
    g->state.lo = 0;
    pcg64_step(g);
    g->state = u128_add(g->state, initstate);
    pcg64_step(g);
}

/* numpy's Generator.standard_normal(): the ziggurat of 256 strips */
static double pcg64_normal(Pcg64 *g) {
    static const double r = 3.6541528853610088, inv_r = 0.27366123732975828;
    for (;;) {
        uint64_t bits = pcg64_next(g);
        const unsigned idx = (unsigned)(bits & 0xffu);
        uint64_t rabs;
        int negative;
        double x;
        bits >>= 8;
        negative = (int)(bits & 1u);
        rabs = (bits >> 1) & UINT64_C(0x000fffffffffffff);
        x = (double)rabs * zig_wi[idx];
        if (negative) x = -x;
        if (rabs < zig_ki[idx]) return x;
        if (idx == 0) {
            for (;;) {
                const double xx = -inv_r * log1p(-pcg64_double(g));
                const double yy = -log1p(-pcg64_double(g));
                if (yy + yy > xx * xx) return ((rabs >> 8) & 1u) ? -(r + xx) : r + xx;
            }
        }
        if ((zig_fi[idx - 1] - zig_fi[idx]) * pcg64_double(g) + zig_fi[idx] < exp(-0.5 * x * x)) {
            return x;
        }
    }
}

#endif
