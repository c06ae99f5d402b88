/*
 * ftc_rng.c -- numpy-compatible random numbers for the ftc-fmu native C FMUs.
 * See ftc_rng.h for the API and the design notes.
 *
 * A reimplementation in C99 of numpy.random's SeedSequence, PCG64,
 * next_double and random_standard_normal, with numpy's ziggurat tables
 * copied as data. Ported from NumPy 2.x; notices of the ported sources
 * (full texts in LICENSE-numpy.txt, shipped next to this file):
 *
 *   NumPy:        Copyright (c) 2005-2025, NumPy Developers.
 *                 BSD-3-Clause.
 *   numpy.random distributions.c, ziggurat_constants.h:
 *                 Copyright (c) 2019 Kevin Sheppard. NCSA / BSD-3-Clause.
 *   SeedSequence (bit_generator.pyx):
 *                 Copyright (c) 2015 Melissa E. O'Neill,
 *                 Copyright (c) 2019 NumPy Developers. MIT.
 *   PCG64 (pcg64.h, pcg64.c):
 *                 Copyright 2014 Melissa O'Neill <oneill@pcg-random.org>,
 *                 Copyright 2015 Robert Kern <robert.kern@gmail.com>.
 *                 Apache-2.0, relicensed MIT in May 2019.
 *
 * Permission notices: see LICENSE-numpy.txt; they must accompany every copy
 * or substantial portion of this file.
 */
#include "ftc_rng.h"
#include "ftc_normal.h"

#include <float.h>

/* Bit-identity with numpy needs double arithmetic in double precision. */
#if defined(FLT_EVAL_METHOD) && (FLT_EVAL_METHOD == 1 || FLT_EVAL_METHOD == 2) \
    && !defined(FTC_RNG_ALLOW_EXCESS_PRECISION)
#error "ftc_rng needs FLT_EVAL_METHOD == 0 (e.g. SSE2 doubles, not x87): build with -msse2 -mfpmath=sse"
#endif

/* No fused multiply-add: numpy's expressions are evaluated as written. The
 * one expression at risk is also split into two statements, which C99 forbids
 * compilers to contract; gcc in GNU mode ignores that rule and the pragma,
 * hence -ffp-contract=off (the default with -std=c99). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#if defined(_MSC_VER) || defined(FTC_RNG_NO_INT128) || !defined(__SIZEOF_INT128__)
#define FTC_RNG_LIMBS 1
#else
__extension__ typedef unsigned __int128 ftc_u128;
#endif

/* ------------------------------------------------------------------------ */
/* PCG64: 128-bit LCG, XSL-RR output (numpy/random/src/pcg64/pcg64.h)       */
/* ------------------------------------------------------------------------ */

#define FTC_PCG_MULT_HI UINT64_C(2549297995355413924)
#define FTC_PCG_MULT_LO UINT64_C(4865540595714422341)

static uint64_t ftc_rotr64(uint64_t value, unsigned int rot)
{
    return (value >> rot) | (value << ((64u - rot) & 63u));
}

#ifdef FTC_RNG_LIMBS

typedef struct ftc_u128 {
    uint64_t hi;
    uint64_t lo;
} ftc_u128;

static ftc_u128 ftc_u128_make(uint64_t hi, uint64_t lo)
{
    ftc_u128 r;
    r.hi = hi;
    r.lo = lo;
    return r;
}

static ftc_u128 ftc_u128_add(ftc_u128 a, ftc_u128 b)
{
    ftc_u128 r;
    r.lo = a.lo + b.lo;
    r.hi = a.hi + b.hi + (uint64_t)(r.lo < b.lo);
    return r;
}

/* Full 64 x 64 -> 128 product (numpy's _pcg_mult64 portable branch). */
static void ftc_mult64(uint64_t x, uint64_t y, uint64_t *z1, uint64_t *z0)
{
    uint64_t x0, x1, y0, y1, w0, w1, w2, t;
    *z0 = x * y;
    x0 = x & UINT64_C(0xFFFFFFFF);
    x1 = x >> 32;
    y0 = y & UINT64_C(0xFFFFFFFF);
    y1 = y >> 32;
    w0 = x0 * y0;
    t = x1 * y0 + (w0 >> 32);
    w1 = t & UINT64_C(0xFFFFFFFF);
    w2 = t >> 32;
    w1 += x0 * y1;
    *z1 = x1 * y1 + w2 + (w1 >> 32);
}

/* Product modulo 2**128. */
static ftc_u128 ftc_u128_mul(ftc_u128 a, ftc_u128 b)
{
    ftc_u128 r;
    uint64_t h1 = a.hi * b.lo + a.lo * b.hi;
    ftc_mult64(a.lo, b.lo, &r.hi, &r.lo);
    r.hi += h1;
    return r;
}

static ftc_u128 ftc_load(uint64_t hi, uint64_t lo) { return ftc_u128_make(hi, lo); }
static uint64_t ftc_hi(ftc_u128 v) { return v.hi; }
static uint64_t ftc_lo(ftc_u128 v) { return v.lo; }
static ftc_u128 ftc_step(ftc_u128 state, ftc_u128 inc)
{
    return ftc_u128_add(ftc_u128_mul(state, ftc_u128_make(FTC_PCG_MULT_HI, FTC_PCG_MULT_LO)), inc);
}
static ftc_u128 ftc_add(ftc_u128 a, ftc_u128 b) { return ftc_u128_add(a, b); }

#else /* unsigned __int128 */

static ftc_u128 ftc_load(uint64_t hi, uint64_t lo) { return ((ftc_u128)hi << 64) | lo; }
static uint64_t ftc_hi(ftc_u128 v) { return (uint64_t)(v >> 64); }
static uint64_t ftc_lo(ftc_u128 v) { return (uint64_t)v; }
static ftc_u128 ftc_step(ftc_u128 state, ftc_u128 inc)
{
    return state * ftc_load(FTC_PCG_MULT_HI, FTC_PCG_MULT_LO) + inc;
}
static ftc_u128 ftc_add(ftc_u128 a, ftc_u128 b) { return a + b; }

#endif

static void ftc_store_state(ftc_rng *rng, ftc_u128 state)
{
    rng->state_hi = ftc_hi(state);
    rng->state_lo = ftc_lo(state);
}

/* numpy's pcg_setseq_128_srandom_r via pcg64_set_seed. */
static void ftc_pcg_srandom(ftc_rng *rng, uint64_t initstate_hi, uint64_t initstate_lo,
                            uint64_t initseq_hi, uint64_t initseq_lo)
{
    ftc_u128 state, inc;
    /* inc = (initseq << 1) | 1 */
    rng->inc_hi = (initseq_hi << 1) | (initseq_lo >> 63);
    rng->inc_lo = (initseq_lo << 1) | 1u;
    inc = ftc_load(rng->inc_hi, rng->inc_lo);
    state = ftc_step(ftc_load(0, 0), inc);
    state = ftc_add(state, ftc_load(initstate_hi, initstate_lo));
    state = ftc_step(state, inc);
    ftc_store_state(rng, state);
    rng->has_uint32 = 0;
    rng->uinteger = 0;
}

uint64_t ftc_rng_next_uint64(ftc_rng *rng)
{
    ftc_u128 state = ftc_step(ftc_load(rng->state_hi, rng->state_lo),
                              ftc_load(rng->inc_hi, rng->inc_lo));
    uint64_t hi = ftc_hi(state);
    uint64_t lo = ftc_lo(state);
    rng->state_hi = hi;
    rng->state_lo = lo;
    return ftc_rotr64(hi ^ lo, (unsigned int)(hi >> 58));
}

uint32_t ftc_rng_next_uint32(ftc_rng *rng)
{
    uint64_t next;
    if (rng->has_uint32) {
        rng->has_uint32 = 0;
        return rng->uinteger;
    }
    next = ftc_rng_next_uint64(rng);
    rng->has_uint32 = 1;
    rng->uinteger = (uint32_t)(next >> 32);
    return (uint32_t)(next & UINT64_C(0xFFFFFFFF));
}

void ftc_rng_set_state(ftc_rng *rng, uint64_t state_hi, uint64_t state_lo, uint64_t inc_hi,
                       uint64_t inc_lo, uint32_t has_uint32, uint32_t uinteger)
{
    rng->state_hi = state_hi;
    rng->state_lo = state_lo;
    rng->inc_hi = inc_hi;
    rng->inc_lo = inc_lo;
    rng->has_uint32 = has_uint32;
    rng->uinteger = uinteger;
}

/* ------------------------------------------------------------------------ */
/* SeedSequence with the default pool of 4 words (bit_generator.pyx)        */
/* ------------------------------------------------------------------------ */

#define FTC_SS_POOL 4
#define FTC_SS_INIT_A UINT32_C(0x43b0d7e5)
#define FTC_SS_MULT_A UINT32_C(0x931e8875)
#define FTC_SS_INIT_B UINT32_C(0x8b51f9dd)
#define FTC_SS_MULT_B UINT32_C(0x58f38ded)
#define FTC_SS_MIX_MULT_L UINT32_C(0xca01f9dd)
#define FTC_SS_MIX_MULT_R UINT32_C(0x4973f715)
#define FTC_SS_XSHIFT 16

static uint32_t ftc_hashmix(uint32_t value, uint32_t *hash_const)
{
    value ^= *hash_const;
    *hash_const = (uint32_t)(*hash_const * FTC_SS_MULT_A);
    value = (uint32_t)(value * *hash_const);
    value ^= value >> FTC_SS_XSHIFT;
    return value;
}

static uint32_t ftc_mix(uint32_t x, uint32_t y)
{
    uint32_t result = (uint32_t)((uint32_t)(FTC_SS_MIX_MULT_L * x) - (uint32_t)(FTC_SS_MIX_MULT_R * y));
    result ^= result >> FTC_SS_XSHIFT;
    return result;
}

/* numpy's _coerce_to_uint32_array of a sequence of non-negative integers,
 * read lazily: each integer gives its 32-bit words, lowest first, and at
 * least one word (0 -> [0]); so 5 -> [5] but 2**32 + 5 -> [5, 1]. */
typedef struct ftc_words {
    const uint64_t *entropy;
    size_t n;
    size_t i;
    int pending;
    uint32_t high;
} ftc_words;

static int ftc_next_word(ftc_words *w, uint32_t *word)
{
    uint64_t v;
    if (w->pending) {
        w->pending = 0;
        *word = w->high;
        return 1;
    }
    if (w->i >= w->n)
        return 0;
    v = w->entropy[w->i++];
    *word = (uint32_t)(v & UINT64_C(0xFFFFFFFF));
    if (v >> 32) {
        w->pending = 1;
        w->high = (uint32_t)(v >> 32);
    }
    return 1;
}

void ftc_rng_seed_sequence(ftc_rng *rng, const uint64_t *entropy, size_t n)
{
    uint32_t pool[FTC_SS_POOL];
    uint32_t hash_const = FTC_SS_INIT_A;
    uint32_t word, state32[2 * FTC_SS_POOL];
    uint64_t state64[FTC_SS_POOL];
    ftc_words words;
    int i, i_src, i_dst;

    words.entropy = entropy;
    words.n = entropy != NULL ? n : 0;
    words.i = 0;
    words.pending = 0;
    words.high = 0;

    /* mix_entropy: the first pool-size words, or hashes of 0 past the end. */
    for (i = 0; i < FTC_SS_POOL; i++) {
        if (!ftc_next_word(&words, &word))
            word = 0;
        pool[i] = ftc_hashmix(word, &hash_const);
    }
    /* Mix all bits together so late bits can affect earlier bits. */
    for (i_src = 0; i_src < FTC_SS_POOL; i_src++)
        for (i_dst = 0; i_dst < FTC_SS_POOL; i_dst++)
            if (i_src != i_dst)
                pool[i_dst] = ftc_mix(pool[i_dst], ftc_hashmix(pool[i_src], &hash_const));
    /* Remaining entropy words, each mixed into every pool word. */
    while (ftc_next_word(&words, &word))
        for (i_dst = 0; i_dst < FTC_SS_POOL; i_dst++)
            pool[i_dst] = ftc_mix(pool[i_dst], ftc_hashmix(word, &hash_const));

    /* generate_state(4, np.uint64): 8 words cycling over the pool, paired
     * little-endian (low word first) into 4 uint64. */
    hash_const = FTC_SS_INIT_B;
    for (i = 0; i < 2 * FTC_SS_POOL; i++) {
        uint32_t data_val = pool[i % FTC_SS_POOL];
        data_val ^= hash_const;
        hash_const = (uint32_t)(hash_const * FTC_SS_MULT_B);
        data_val = (uint32_t)(data_val * hash_const);
        data_val ^= data_val >> FTC_SS_XSHIFT;
        state32[i] = data_val;
    }
    for (i = 0; i < FTC_SS_POOL; i++)
        state64[i] = (uint64_t)state32[2 * i] | ((uint64_t)state32[2 * i + 1] << 32);

    /* PCG64.__init__: pcg64_set_seed(seed = val[0:2], inc = val[2:4]),
     * [0] the high and [1] the low half of each 128-bit value. */
    ftc_pcg_srandom(rng, state64[0], state64[1], state64[2], state64[3]);
}

void ftc_rng_seed(ftc_rng *rng, uint64_t seed)
{
    ftc_rng_seed_sequence(rng, &seed, 1);
}

/* ------------------------------------------------------------------------ */
/* Generator.random()                                                       */
/* ------------------------------------------------------------------------ */

double ftc_rng_random(ftc_rng *rng)
{
    return (double)(ftc_rng_next_uint64(rng) >> 11) * (1.0 / 9007199254740992.0);
}

/* ------------------------------------------------------------------------ */
/* Generator.standard_normal(): numpy's ziggurat (ftc_normal.h)             */
/* ------------------------------------------------------------------------ */

static uint64_t ftc_rng_next_word(void *rng)
{
    return ftc_rng_next_uint64((ftc_rng *)rng);
}

double ftc_rng_standard_normal(ftc_rng *rng)
{
    return ftc_normal_from_uint64(ftc_rng_next_word, rng);
}
