/* hs_rng: PCG32 and its uniform and normal draws (see hs_rng.h).
 * SPDX-License-Identifier: MIT
 */
#include "hs_rng.h"

#include "hs_generated_schema.h"

#define PCG_MULT 6364136223846793005ULL

uint32_t hs_pcg32_next(hs_pcg32_t *r) {
  uint64_t old = r->state;
  r->state = old * PCG_MULT + r->inc;
  uint32_t xs = (uint32_t)(((old >> 18) ^ old) >> 27);
  uint8_t rot = (uint8_t)(old >> 59);
  return (xs >> rot) | (xs << ((32 - rot) & 31));
}

void hs_pcg32_seed(hs_pcg32_t *r, uint64_t initstate, uint64_t initseq) {
  r->state = 0;
  r->inc = (initseq << 1) | 1u;
  hs_pcg32_next(r);
  r->state += initstate;
  hs_pcg32_next(r);
}

void hs_decision_seed(hs_pcg32_t *r, uint64_t seed) {
  hs_pcg32_seed(r, seed, HS_DECISION_STREAM);
}

float hs_uniform(hs_pcg32_t *r) {
  /* a 24-bit integer times a power of two: exact in float32 */
  return (float)(hs_pcg32_next(r) >> 8) * 5.9604644775390625e-8f;
}

hs_ff hs_normal(hs_pcg32_t *r) {
  float u1 = 1.0f - hs_uniform(r); /* in (0, 1], exact */
  uint32_t k = hs_pcg32_next(r) >> 8;
  uint8_t q = (uint8_t)(k >> 22);
  uint32_t j = k & 0x3FFFFFUL;
  /* cos(a + q pi/2) for a = (pi/2) j/2^22: cos a, -sin a, -cos a, sin a,
   * with sin a = cos((pi/2) (2^22 - j)/2^22) */
  hs_ff v = hs_ff_quarter_cos((q & 1) ? (1UL << 22) - j : j);
  if (q == 1 || q == 2) {
    v.hi = -v.hi;
    v.lo = -v.lo;
  }
  hs_ff rad = hs_ff_sqrt(hs_ff_mul_f(hs_ff_log(hs_ff_from(u1)), -2.0f));
  return hs_ff_mul(rad, v);
}
