/* hs_decisions: see hs_decisions.h. Each function mirrors the numba function
 * of the same name in abm/kernels/decisions.py: the same formula in the same
 * order, the same draws (none where Python draws none).
 * SPDX-License-Identifier: MIT
 */
#include "hs_decisions.h"

#include <math.h>

#define FOUR_PI_F 12.5663706143591729f
#define PI_F 3.14159265358979324f

static float clip01(float p) {
  if (p < 0.0f) return 0.0f;
  if (p > 1.0f) return 1.0f;
  return p;
}

/* iant13's n/t + c, clipped to [0, 1]. */
static float linear_probability(int8_t n, float t, float c) {
  return clip01((float)n / t + c);
}

/* P(X <= k) for X ~ Poisson(lam); 0 for k < 0. */
static float poisson_cdf(int8_t k, float lam) {
  if (k < 0) return 0.0f;
  float term = 1.0f, total = 1.0f;
  for (int8_t i = 1; i <= k; i++) {
    term *= lam / (float)i;
    total += term;
  }
  return expf(-lam) * total;
}

uint8_t hs_travel_giveup(const hs_params_t *p, hs_pcg32_t *r, uint8_t informed) {
  if (p->ruleset == HS_RULESET_IANT13) {
    if (informed == HS_INFORMED_MEMORY) return 0;
    float rate = informed == HS_INFORMED_NONE ? p->v[HS_IANT13_walkDropRate]
                                              : p->v[HS_IANT13_trailDropRate];
    return hs_uniform(r) < rate;
  }
  if (informed != HS_INFORMED_NONE) return 0;
  return hs_uniform(r) < p->v[HS_CPFA7_travelGiveUpProbability];
}

uint8_t hs_search_giveup(const hs_params_t *p, hs_pcg32_t *r) {
  float rate = p->ruleset == HS_RULESET_IANT13 ? p->v[HS_IANT13_searchGiveupRate]
                                               : p->v[HS_CPFA7_searchGiveUpProbability];
  return hs_uniform(r) < rate;
}

uint8_t hs_turn_undefined(const hs_params_t *p, uint8_t informed, uint32_t t) {
  return p->ruleset == HS_RULESET_IANT13 && informed != HS_INFORMED_NONE && t == 0 &&
         p->v[HS_IANT13_dirTimePow] > 0.0f;
}

float hs_turn_sd(const hs_params_t *p, uint8_t informed, uint32_t t) {
  if (p->ruleset == HS_RULESET_IANT13) {
    float omega = p->v[HS_IANT13_dirDevConst];
    if (informed != HS_INFORMED_NONE)
      return p->v[HS_IANT13_dirDevCoeff] / powf((float)t, p->v[HS_IANT13_dirTimePow]) + omega;
    return omega;
  }
  float omega = p->v[HS_CPFA7_uninformedSearchCorrelation];
  if (informed != HS_INFORMED_NONE)
    return omega +
           (FOUR_PI_F - omega) * expf(-p->v[HS_CPFA7_informedSearchCorrelationDecayRate] * (float)t);
  return omega;
}

float hs_turn_angle(const hs_params_t *p, hs_pcg32_t *r, uint8_t informed, uint32_t t) {
  float d = hs_turn_sd(p, informed, t) * hs_normal(r);
  if (p->ruleset != HS_RULESET_IANT13) {
    if (d < -PI_F)
      d = -PI_F;
    else if (d > PI_F)
      d = PI_F;
  }
  return d;
}

static float lay_probability(const hs_params_t *p, int8_t n) {
  if (p->ruleset == HS_RULESET_IANT13)
    return linear_probability(n, p->v[HS_IANT13_densityThreshold], p->v[HS_IANT13_densityConstant]);
  return poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_pheromoneLayingRate]);
}

static float fidelity_probability(const hs_params_t *p, int8_t n) {
  if (p->ruleset == HS_RULESET_IANT13)
    return linear_probability(n, p->v[HS_IANT13_densityPatchThreshold],
                              p->v[HS_IANT13_densityPatchConstant]);
  return poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_siteFidelityRate]);
}

uint8_t hs_lay_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  return hs_uniform(r) < lay_probability(p, n);
}

uint8_t hs_site_fidelity(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  return hs_uniform(r) < fidelity_probability(p, n);
}

uint8_t hs_follow_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  float u = hs_uniform(r);
  if (p->ruleset == HS_RULESET_IANT13)
    return u > linear_probability(n, p->v[HS_IANT13_densityInfluenceThreshold],
                                  p->v[HS_IANT13_densityInfluenceConstant]);
  return u >= poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_siteFidelityRate]);
}
