/* hs_rng: the portable PCG32 generator of abm/rng.py, draw for draw.
 * PCG32 (O'Neill 2014, XSH-RR 64/32, pcg32_srandom_r seeding); uniform =
 * (u32 >> 8) * 2^-24, exact in float32; normal = Box-Muller,
 * sqrt(-2 ln(1 - u1)) cos(2 pi u2) with the cosine taken after an exact
 * quarter-turn reduction on the integer bits of u2, exactly two 32-bit draws,
 * computed in float-float (hs_ff.h) to agree with the float64 kernel.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_RNG_H
#define HS_RNG_H

#include <stdint.h>

#include "hs_ff.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint64_t state;
  uint64_t inc;
} hs_pcg32_t;

/* pcg32_srandom_r(initstate, initseq), as abm.rng.pcg32_seed. */
void hs_pcg32_seed(hs_pcg32_t *r, uint64_t initstate, uint64_t initseq);
/* A robot's decision stream, as abm.rng.decision_stream(seed): the whole
 * 64-bit seed is PCG32's initstate. */
void hs_decision_seed(hs_pcg32_t *r, uint64_t seed);
uint32_t hs_pcg32_next(hs_pcg32_t *r);
/* A float in [0, 1), a multiple of 2^-24 (one draw). */
float hs_uniform(hs_pcg32_t *r);
/* A standard normal (two draws), as a float-float. */
hs_ff hs_normal(hs_pcg32_t *r);

#ifdef __cplusplus
}
#endif

#endif /* HS_RNG_H */
