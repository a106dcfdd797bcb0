/* hs_ff: "float-float" arithmetic: a value is the unevaluated sum hi + lo of
 * two float32 (Dekker 1971; Knuth TAOCP vol. 2, 4.2.2; the double-double
 * algorithms of Hida, Li and Bailey's QD library, here on floats), about 44
 * significant bits from IEEE float32 operations alone.
 *
 * Why: the AVR's float is 32-bit and its libm is accurate to a few units in
 * the last place, which is not enough for a turning angle of up to 4 pi x
 * 5.8 rad to agree with the float64 kernel within 1e-5 rad, nor for a yes/no
 * draw to fall on the same side of its probability. These routines rely on
 * + - * / and sqrt being correctly rounded, which avr-libc's are (the tests
 * check the results against the kernel on the simulated AVR); the libm
 * functions only give starting values that Newton steps or series refine.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_FF_H
#define HS_FF_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  float hi; /* the float nearest to the value */
  float lo; /* the rest, |lo| <= ulp(hi) / 2 */
} hs_ff;

hs_ff hs_ff_from(float a);
hs_ff hs_ff_add(hs_ff a, hs_ff b);
hs_ff hs_ff_sub(hs_ff a, hs_ff b);
hs_ff hs_ff_mul(hs_ff a, hs_ff b);
hs_ff hs_ff_mul_f(hs_ff a, float b);
hs_ff hs_ff_div(hs_ff a, hs_ff b);
/* sqrt(a) for a >= 0 */
hs_ff hs_ff_sqrt(hs_ff a);
/* exp(a); 0 below about -87 (float32 underflow) */
hs_ff hs_ff_exp(hs_ff a);
/* log(a) for a > 0 */
hs_ff hs_ff_log(hs_ff a);
/* sum_{i=0..k} x^i / i! for 0 <= k <= 17 (the Poisson sums) */
hs_ff hs_ff_poly_inv_fact(float x, int8_t k);
/* cos((pi / 2) j / 2^22) for 0 <= j <= 2^22 */
hs_ff hs_ff_quarter_cos(uint32_t j);
/* The sign of a - b: -1, 0 or 1 (exact). */
int8_t hs_ff_cmp(hs_ff a, hs_ff b);
/* Is the float u below the value a (exactly)? */
uint8_t hs_ff_f_lt(float u, hs_ff a);

extern const hs_ff hs_ff_pi;      /* pi */
extern const hs_ff hs_ff_four_pi; /* 4 pi */

#ifdef __cplusplus
}
#endif

#endif /* HS_FF_H */
