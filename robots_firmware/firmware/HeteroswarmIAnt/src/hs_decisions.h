/* hs_decisions: the controller's decision functions of
 * abm/foraging/kernels/decisions.py, in float32, consuming exactly the same draws.
 * informed: 0 none, 1 pheromone, 2 memory; n: neighbour count 0..8, or -1
 * when no tag was found. The caller validates the inputs first.
 * The real-valued steps are computed in float-float (hs_ff.h), so that the
 * yes/no answers fall on the same side of the probability as the kernel's
 * float64 and the angles agree to about 1e-9 relative.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_DECISIONS_H
#define HS_DECISIONS_H

#include <stdint.h>

#include "hs_ff.h"
#include "hs_generated_schema.h"
#include "hs_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_INFORMED_NONE 0
#define HS_INFORMED_PHEROMONE 1
#define HS_INFORMED_MEMORY 2

/* A parameter set: rule-set id and its values in schema order. */
typedef struct {
  uint8_t ruleset;
  float v[HS_MAX_PARAMS];
} hs_params_t;

uint8_t hs_travel_giveup(const hs_params_t *p, hs_pcg32_t *r, uint8_t informed);
uint8_t hs_search_giveup(const hs_params_t *p, hs_pcg32_t *r);
/* Would hs_turn_angle divide by zero (iant13, informed, t = 0, delta > 0)? */
uint8_t hs_turn_undefined(const hs_params_t *p, uint8_t informed, uint32_t t);
/* The SD (rad) of the next turn for search-step counter t. */
hs_ff hs_turn_sd(const hs_params_t *p, uint8_t informed, uint32_t t);
/* The next turn of the correlated random walk (rad); one normal. */
hs_ff hs_turn_angle(const hs_params_t *p, hs_pcg32_t *r, uint8_t informed, uint32_t t);
uint8_t hs_lay_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n);
uint8_t hs_site_fidelity(const hs_params_t *p, hs_pcg32_t *r, int8_t n);
uint8_t hs_follow_pheromone(const hs_params_t *p, hs_pcg32_t *r, int8_t n);

#ifdef __cplusplus
}
#endif

#endif /* HS_DECISIONS_H */
