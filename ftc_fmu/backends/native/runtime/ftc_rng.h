/*
 * ftc_rng.h -- numpy-compatible random numbers for the ftc-fmu native C FMUs.
 *
 * A C99 port of the pieces of numpy.random that the Python blocks use:
 * SeedSequence, the PCG64 bit generator (XSL-RR 128/64), Generator.random()
 * and Generator.standard_normal() (256-layer ziggurat). Given the same seed,
 * every function below returns bit for bit what numpy returns.
 *
 * Ported from numpy (numpy/random/bit_generator.pyx, numpy/random/_pcg64.pyx,
 * numpy/random/src/pcg64/pcg64.{h,c},
 * numpy/random/src/distributions/distributions.c, ziggurat_constants.h):
 *   Copyright (c) 2005-2025, NumPy Developers. BSD-3-Clause licence, see
 *   LICENSE-numpy.txt next to this file.
 *   numpy.random distributions and ziggurat tables: Copyright (c) 2019
 *   Kevin Sheppard, NCSA / BSD-3-Clause licence, see LICENSE-numpy.txt.
 *   SeedSequence: Copyright (c) 2015 Melissa E. O'Neill,
 *   Copyright (c) 2019 NumPy Developers. MIT licence, see LICENSE-numpy.txt.
 *   PCG64: Copyright 2014 Melissa O'Neill <oneill@pcg-random.org>,
 *   Copyright 2015 Robert Kern <robert.kern@gmail.com>. Apache-2.0 licence,
 *   relicensed MIT in May 2019, see LICENSE-numpy.txt.
 *
 * Design:
 *   - No global state. Everything lives in a caller-owned ftc_rng, a plain
 *     struct of fixed-width integers (40 bytes, no padding, no pointers): it
 *     may be copied with memcpy (FMU get/set state) and serialized as bytes
 *     (native byte order). Its layout does not depend on whether 128-bit
 *     integers are used, so a state saved by one build restores in another of
 *     the same byte order.
 *   - Not thread-safe, and needs not be: one ftc_rng per FMU instance; two
 *     threads must not use the same ftc_rng at the same time.
 *   - 128-bit arithmetic uses unsigned __int128 where the compiler has it,
 *     else (MSVC, or when FTC_RNG_NO_INT128 is defined) 64-bit limbs. Both
 *     give identical draws.
 *   - Floating point: the code is written so that C99 semantics give numpy's
 *     bits (double evaluated in double, no FMA contraction). Build with
 *     SSE2-class double arithmetic (FLT_EVAL_METHOD == 0; x87 excess
 *     precision is rejected at compile time) and without -ffast-math; with
 *     gcc in GNU mode (-std=gnu99, the default) pass -ffp-contract=off.
 *     standard_normal's rare slow branches need exp() and log1p(): they are
 *     ftc_libm's (ftc_normal.h), as in the Python blocks, not the platform's.
 */
#ifndef FTC_RNG_H
#define FTC_RNG_H

#include <stddef.h>
#include <stdint.h>

#ifndef FTC_RNG_API
#define FTC_RNG_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* State of numpy's PCG64 bit generator. The fields are exactly numpy's
 * PCG64().state: state = state_hi * 2**64 + state_lo,
 * inc = inc_hi * 2**64 + inc_lo (always odd), has_uint32, uinteger. */
typedef struct ftc_rng {
    uint64_t state_hi;   /* 128-bit LCG state, high and low 64 bits       */
    uint64_t state_lo;
    uint64_t inc_hi;     /* 128-bit LCG increment (odd), high and low bits */
    uint64_t inc_lo;
    uint32_t has_uint32; /* 1 if uinteger holds the buffered upper half    */
    uint32_t uinteger;   /* of the last 64-bit output (next_uint32 only)   */
} ftc_rng;

/* rng = numpy.random.default_rng(seed), for any seed in [0, 2**64 - 1]
 * (the ftc-fmu blocks use [0, 2**63 - 1]). Same as
 * ftc_rng_seed_sequence(rng, &seed, 1). */
FTC_RNG_API void ftc_rng_seed(ftc_rng *rng, uint64_t seed);

/* rng = numpy.random.default_rng([entropy[0], ..., entropy[n - 1]]), i.e. a
 * PCG64 seeded by SeedSequence(list of the n integers). n == 0 is
 * default_rng([]) (entropy may then be NULL). As in numpy, each integer becomes one 32-bit word if it is
 * below 2**32 (0 included) and two words (low, high) otherwise, so
 * [x] == x for every x, but [a, b] is not a * 2**32 + b. */
FTC_RNG_API void ftc_rng_seed_sequence(ftc_rng *rng, const uint64_t *entropy,
                                       size_t n);

/* Set the state as numpy's bit_generator.state = {"state": {"state": s,
 * "inc": i}, "has_uint32": h, "uinteger": u} does: the values are taken as
 * they are (inc is not made odd). */
FTC_RNG_API void ftc_rng_set_state(ftc_rng *rng, uint64_t state_hi,
                                   uint64_t state_lo, uint64_t inc_hi,
                                   uint64_t inc_lo, uint32_t has_uint32,
                                   uint32_t uinteger);

/* Next 64-bit output == rng.bit_generator.random_raw(). Does not touch the
 * 32-bit buffer (has_uint32/uinteger), as in numpy. */
FTC_RNG_API uint64_t ftc_rng_next_uint64(ftc_rng *rng);

/* Next 32-bit output, numpy's pcg64_next32: the low half of a fresh 64-bit
 * output, then its buffered high half. Generator.random(dtype=np.float32)
 * is (ftc_rng_next_uint32(rng) >> 8) * 2**-24. */
FTC_RNG_API uint32_t ftc_rng_next_uint32(ftc_rng *rng);

/* == rng.random(): (next_uint64 >> 11) * 2**-53, in [0, 1). */
FTC_RNG_API double ftc_rng_random(ftc_rng *rng);

/* == rng.standard_normal(): numpy's 256-layer ziggurat (mean 0, standard
 * deviation 1). Uses one 64-bit output 99.3 % of the time, more otherwise. */
FTC_RNG_API double ftc_rng_standard_normal(ftc_rng *rng);

#ifdef __cplusplus
}
#endif

#endif /* FTC_RNG_H */
