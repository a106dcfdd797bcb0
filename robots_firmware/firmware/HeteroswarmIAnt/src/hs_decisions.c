/* hs_decisions: see hs_decisions.h. Each function mirrors the numba function
 * of the same name in abm/foraging/kernels/decisions.py: the same formula, the same
 * draws (none where Python draws none), the probability clipped to [0, 1] the
 * same way, in float-float instead of float64.
 * SPDX-License-Identifier: MIT
 */
#include "hs_decisions.h"

static hs_ff clip01(hs_ff p) {
  if (p.hi < 0.0f || (p.hi == 0.0f && p.lo < 0.0f)) return hs_ff_from(0.0f);
  if (p.hi > 1.0f || (p.hi == 1.0f && p.lo > 0.0f)) return hs_ff_from(1.0f);
  return p;
}

/* iant13's n/t + c, clipped to [0, 1]. */
static hs_ff linear_probability(int8_t n, float t, float c) {
  return clip01(hs_ff_add(hs_ff_div(hs_ff_from((float)n), hs_ff_from(t)), hs_ff_from(c)));
}

/* P(X <= k) for X ~ Poisson(lam); 0 for k < 0. The kernel sums the terms
 * lam^i / i! one by one; here Horner with 1/i! constants: the same value. */
static hs_ff poisson_cdf(int8_t k, float lam) {
  if (k < 0) return hs_ff_from(0.0f);
  return hs_ff_mul(hs_ff_exp(hs_ff_from(-lam)), hs_ff_poly_inv_fact(lam, k));
}

/* u > a, exactly (|a.lo| <= ulp(a.hi) / 2). */
static uint8_t f_gt(float u, hs_ff a) { return u > a.hi || (u == a.hi && a.lo < 0.0f); }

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

hs_ff hs_turn_sd(const hs_params_t *p, uint8_t informed, uint32_t t) {
  float tf = (float)t; /* exact: t <= 2^24 */
  if (p->ruleset == HS_RULESET_IANT13) {
    hs_ff omega = hs_ff_from(p->v[HS_IANT13_dirDevConst]);
    if (informed == HS_INFORMED_NONE) return omega;
    float delta = p->v[HS_IANT13_dirTimePow];
    /* gamma / t^delta + omega, t^delta = exp(delta ln t); 0^0 = 1 */
    hs_ff pw = (delta == 0.0f) ? hs_ff_from(1.0f)
                               : hs_ff_exp(hs_ff_mul_f(hs_ff_log(hs_ff_from(tf)), delta));
    return hs_ff_add(hs_ff_div(hs_ff_from(p->v[HS_IANT13_dirDevCoeff]), pw), omega);
  }
  float omega = p->v[HS_CPFA7_uninformedSearchCorrelation];
  if (informed == HS_INFORMED_NONE) return hs_ff_from(omega);
  /* omega + (4 pi - omega) exp(-lambda t) */
  hs_ff lt = hs_ff_mul_f(hs_ff_from(p->v[HS_CPFA7_informedSearchCorrelationDecayRate]), tf);
  lt.hi = -lt.hi;
  lt.lo = -lt.lo;
  hs_ff span = hs_ff_sub(hs_ff_four_pi, hs_ff_from(omega));
  return hs_ff_add(hs_ff_from(omega), hs_ff_mul(span, hs_ff_exp(lt)));
}

hs_ff hs_turn_angle(const hs_params_t *p, hs_pcg32_t *r, uint8_t informed, uint32_t t) {
  hs_ff d = hs_ff_mul(hs_turn_sd(p, informed, t), hs_normal(r));
  if (p->ruleset != HS_RULESET_IANT13) {
    hs_ff neg_pi = {-hs_ff_pi.hi, -hs_ff_pi.lo};
    if (hs_ff_cmp(d, neg_pi) < 0)
      d = neg_pi;
    else if (hs_ff_cmp(d, hs_ff_pi) > 0)
      d = hs_ff_pi;
  }
  return d;
}

static hs_ff lay_probability(const hs_params_t *p, int8_t n) {
  if (p->ruleset == HS_RULESET_IANT13)
    return linear_probability(n, p->v[HS_IANT13_densityThreshold], p->v[HS_IANT13_densityConstant]);
  return poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_pheromoneLayingRate]);
}

static hs_ff fidelity_probability(const hs_params_t *p, int8_t n) {
  if (p->ruleset == HS_RULESET_IANT13)
    return linear_probability(n, p->v[HS_IANT13_densityPatchThreshold],
                              p->v[HS_IANT13_densityPatchConstant]);
  return poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_siteFidelityRate]);
}

uint8_t hs_lay_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  float u = hs_uniform(r);
  return hs_ff_f_lt(u, lay_probability(p, n));
}

uint8_t hs_site_fidelity(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  float u = hs_uniform(r);
  return hs_ff_f_lt(u, fidelity_probability(p, n));
}

uint8_t hs_follow_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n) {
  float u = hs_uniform(r);
  if (p->ruleset == HS_RULESET_IANT13)
    return f_gt(u, linear_probability(n, p->v[HS_IANT13_densityInfluenceThreshold],
                                      p->v[HS_IANT13_densityInfluenceConstant]));
  return !hs_ff_f_lt(u, poisson_cdf((int8_t)(n + 1), p->v[HS_CPFA7_siteFidelityRate]));
}
