/* hs_rng: the portable PCG32 generator of abm/rng.py, draw for draw.
 * PCG32 (O'Neill 2014, XSH-RR 64/32, pcg32_srandom_r seeding); uniform =
 * (u32 >> 8) * 2^-24, exact in float32; normal = Box-Muller with the cosine
 * taken after an exact quarter-turn reduction, exactly two 32-bit draws.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_RNG_H
#define HS_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint64_t state;
  uint64_t inc;
} hs_pcg32_t;

/* pcg32_srandom_r(initstate, initseq), as abm.rng.pcg32_seed. */
void hs_pcg32_seed(hs_pcg32_t *r, uint64_t initstate, uint64_t initseq);
/* A robot's decision stream, as abm.rng.decision_stream(seed32). */
void hs_decision_seed(hs_pcg32_t *r, uint32_t seed32);
uint32_t hs_pcg32_next(hs_pcg32_t *r);
/* A float in [0, 1), a multiple of 2^-24 (one draw). */
float hs_uniform(hs_pcg32_t *r);
/* A standard normal (two draws). */
float hs_normal(hs_pcg32_t *r);

#ifdef __cplusplus
}
#endif

#endif /* HS_RNG_H */
