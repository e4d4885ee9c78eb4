/* SplitMix64, statement for statement as plant_fmu/splitmix.py (its constants come from there, through
 * plant_generated.h): unsigned 64-bit arithmetic wraps modulo 2^64 as the Python masks. */
#ifndef PLANT_SPLITMIX_H
#define PLANT_SPLITMIX_H

#include <math.h>
#include <stdint.h>

#include "generated/plant_generated.h"

static inline uint64_t plant_splitmix_mix(uint64_t z)
{
    z = (z ^ (z >> 30)) * PLANT_SPLITMIX_MIX1;
    z = (z ^ (z >> 27)) * PLANT_SPLITMIX_MIX2;
    return z ^ (z >> 31);
}

/* splitmix.word_at: the n-th 64-bit output of the generator seeded with `state` */
static inline uint64_t plant_splitmix_word_at(uint64_t state, uint64_t n)
{
    return plant_splitmix_mix(state + (n + 1) * PLANT_SPLITMIX_GAMMA);
}

/* splitmix.uniform_at: that output as a double on [0, 1) */
static inline double plant_splitmix_uniform_at(uint64_t state, uint64_t n)
{
    return (double)(plant_splitmix_word_at(state, n) >> 11) * PLANT_SPLITMIX_UNIT;
}

/* splitmix.standard_normal_at: Box-Muller from the outputs 2n and 2n + 1 */
static inline double plant_splitmix_normal_at(uint64_t state, uint64_t n)
{
    const double u1 = plant_splitmix_uniform_at(state, 2 * n);
    const double u2 = plant_splitmix_uniform_at(state, 2 * n + 1);
    return sqrt(-2.0 * log(1.0 - u1)) * cos(PLANT_TAU * u2);
}

#endif
