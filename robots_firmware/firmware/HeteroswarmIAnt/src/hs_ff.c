/* hs_ff: see hs_ff.h.
 * SPDX-License-Identifier: MIT
 */
#include "hs_ff.h"

#include <math.h>
#include <string.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#else
#define PROGMEM
#define memcpy_P memcpy
#endif

/* Constants as hi + lo pairs of float32 (hi the nearest float, lo the
 * nearest float to the rest); tests/test_firmware_numerics.py checks them
 * against exact values. */
const hs_ff hs_ff_pi = {3.14159274e+00f, -8.74227766e-08f};
const hs_ff hs_ff_four_pi = {1.25663710e+01f, -3.49691106e-07f};
static const hs_ff HALF_PI = {1.57079637e+00f, -4.37113883e-08f};
static const hs_ff LN2 = {6.93147182e-01f, -1.90465421e-09f};
/* 1/n! for n = 0..17 */
static const hs_ff INV_FACT[18] PROGMEM = {
    {1.0f, 0.0f},
    {1.0f, 0.0f},
    {5.00000000e-01f, 0.0f},
    {1.66666672e-01f, -4.96705388e-09f},
    {4.16666679e-02f, -1.24176347e-09f},
    {8.33333377e-03f, -4.34617203e-10f},
    {1.38888892e-03f, -3.36310944e-11f},
    {1.98412701e-04f, -2.72559687e-12f},
    {2.48015876e-05f, -3.40699609e-13f},
    {2.75573188e-06f, 3.79357122e-14f},
    {2.75573200e-07f, -7.57511221e-15f},
    {2.50521079e-08f, 4.41762304e-16f},
    {2.08767559e-09f, 1.10828391e-16f},
    {1.60590444e-10f, -5.35252651e-18f},
    {1.14707454e-11f, 2.37220769e-19f},
    {7.64716361e-13f, 1.22007105e-20f},
    {4.77947726e-14f, 7.62544404e-22f},
    {2.81145736e-15f, -1.04620847e-22f},
};

/* 1 / n! */
static hs_ff inv_fact(int8_t n) {
  hs_ff c;
  memcpy_P(&c, &INV_FACT[n], sizeof c);
  return c;
}

/* (-1)^m / n! */
static hs_ff signed_coef(int8_t n, int8_t m) {
  hs_ff c = inv_fact(n);
  if (m & 1) {
    c.hi = -c.hi;
    c.lo = -c.lo;
  }
  return c;
}

/* s + e = a + b exactly (Knuth). */
static hs_ff two_sum(float a, float b) {
  hs_ff r;
  float s = a + b;
  float bb = s - a;
  r.hi = s;
  r.lo = (a - (s - bb)) + (b - bb);
  return r;
}

/* s + e = a + b exactly, given |a| >= |b| (Dekker). */
static hs_ff fast_two_sum(float a, float b) {
  hs_ff r;
  float s = a + b;
  r.hi = s;
  r.lo = b - (s - a);
  return r;
}

/* hi + lo = a with 12-bit halves (Veltkamp: 4097 = 2^12 + 1). */
static void split(float a, float *hi, float *lo) {
  float t = 4097.0f * a;
  *hi = t - (t - a);
  *lo = a - *hi;
}

/* p + e = a * b exactly (Dekker). */
static hs_ff two_prod(float a, float b) {
  float ah, al, bh, bl;
  hs_ff r;
  float p = a * b;
  split(a, &ah, &al);
  split(b, &bh, &bl);
  r.hi = p;
  r.lo = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
  return r;
}

hs_ff hs_ff_from(float a) {
  hs_ff r = {a, 0.0f};
  return r;
}

hs_ff hs_ff_add(hs_ff a, hs_ff b) {
  hs_ff s = two_sum(a.hi, b.hi);
  hs_ff t = two_sum(a.lo, b.lo);
  s.lo += t.hi;
  s = fast_two_sum(s.hi, s.lo);
  s.lo += t.lo;
  return fast_two_sum(s.hi, s.lo);
}

hs_ff hs_ff_sub(hs_ff a, hs_ff b) {
  b.hi = -b.hi;
  b.lo = -b.lo;
  return hs_ff_add(a, b);
}

hs_ff hs_ff_mul(hs_ff a, hs_ff b) {
  hs_ff p = two_prod(a.hi, b.hi);
  p.lo += a.hi * b.lo + a.lo * b.hi;
  return fast_two_sum(p.hi, p.lo);
}

hs_ff hs_ff_mul_f(hs_ff a, float b) {
  hs_ff p = two_prod(a.hi, b);
  p.lo += a.lo * b;
  return fast_two_sum(p.hi, p.lo);
}

hs_ff hs_ff_div(hs_ff a, hs_ff b) {
  float q1 = a.hi / b.hi;
  hs_ff r = hs_ff_sub(a, hs_ff_mul_f(b, q1));
  float q2 = r.hi / b.hi;
  r = hs_ff_sub(r, hs_ff_mul_f(b, q2));
  float q3 = r.hi / b.hi;
  hs_ff q = fast_two_sum(q1, q2);
  return hs_ff_add(q, hs_ff_from(q3));
}

hs_ff hs_ff_sqrt(hs_ff a) {
  if (!(a.hi > 0.0f)) return hs_ff_from(0.0f);
  float s = sqrtf(a.hi);
  /* one Newton step on the float estimate: s + (a - s^2) / (2 s) */
  hs_ff e = hs_ff_sub(a, two_prod(s, s));
  return fast_two_sum(s, e.hi / (2.0f * s));
}

hs_ff hs_ff_exp(hs_ff a) {
  if (a.hi < -87.0f) return hs_ff_from(0.0f);
  if (a.hi > 88.0f) return hs_ff_from(INFINITY);
  /* a = k ln2 + r, |r| <= ln2 / 2; exp(r) = (1 + expm1(r / 256))^256 */
  float k = floorf(a.hi * 1.44269504f + 0.5f);
  hs_ff r = hs_ff_sub(a, hs_ff_mul_f(LN2, k));
  r.hi *= 0.00390625f;
  r.lo *= 0.00390625f;
  /* expm1(r) = r (1 + r/2! + ... + r^6/7!), |r| < 1.4e-3 */
  hs_ff p = inv_fact(7);
  for (int8_t n = 6; n >= 1; n--) p = hs_ff_add(hs_ff_mul(p, r), inv_fact(n));
  hs_ff e = hs_ff_mul(p, r);
  /* (1 + e)^2 = 1 + (2e + e^2): square on expm1 to keep its precision */
  for (uint8_t i = 0; i < 8; i++) e = hs_ff_add(hs_ff_mul_f(e, 2.0f), hs_ff_mul(e, e));
  hs_ff y = hs_ff_add(hs_ff_from(1.0f), e);
  y.hi = ldexpf(y.hi, (int)k);
  y.lo = ldexpf(y.lo, (int)k);
  return y;
}

hs_ff hs_ff_log(hs_ff a) {
  /* Newton on exp: y1 = y0 + a exp(-y0) - 1, from the float estimate */
  float y0 = logf(a.hi);
  hs_ff t = hs_ff_sub(hs_ff_mul(a, hs_ff_exp(hs_ff_from(-y0))), hs_ff_from(1.0f));
  return hs_ff_add(hs_ff_from(y0), t);
}

void hs_ff_quarter_cos_sin(uint32_t j, hs_ff *c, hs_ff *s) {
  /* beyond pi/4 use the complement: cos(pi/2 - x) = sin(x) */
  uint8_t swap = j > (1UL << 21);
  if (swap) j = (1UL << 22) - j;
  float x = (float)j * 2.384185791015625e-7f; /* j / 2^22, exact */
  hs_ff th = hs_ff_mul_f(HALF_PI, x);
  hs_ff th2 = hs_ff_mul(th, th);
  /* |th| <= pi/4: Horner in th^2 on the Taylor series; the first term
   * left out (th^17 / 17!) is below 1e-16. Coefficient m has sign (-1)^m. */
  hs_ff ps = signed_coef(15, 7); /* sin(th) / th = sum (-1)^m th^2m / (2m+1)! */
  for (int8_t m = 6; m >= 0; m--) ps = hs_ff_add(hs_ff_mul(ps, th2), signed_coef(2 * m + 1, m));
  hs_ff pc = signed_coef(16, 8); /* cos(th) = sum (-1)^m th^2m / (2m)! */
  for (int8_t m = 7; m >= 0; m--) pc = hs_ff_add(hs_ff_mul(pc, th2), signed_coef(2 * m, m));
  hs_ff sn = hs_ff_mul(ps, th);
  if (swap) {
    *c = sn;
    *s = pc;
  } else {
    *c = pc;
    *s = sn;
  }
}

int8_t hs_ff_cmp(hs_ff a, hs_ff b) {
  hs_ff d = hs_ff_sub(a, b);
  if (d.hi > 0.0f || (d.hi == 0.0f && d.lo > 0.0f)) return 1;
  if (d.hi < 0.0f || (d.hi == 0.0f && d.lo < 0.0f)) return -1;
  return 0;
}

uint8_t hs_ff_f_lt(float u, hs_ff a) {
  /* |a.lo| <= ulp(a.hi)/2, so only u == a.hi needs a.lo */
  return u < a.hi || (u == a.hi && a.lo > 0.0f);
}

#ifdef HS_HOST_TEST
/* The constants, for tests/test_firmware_numerics.py (host build only). */
hs_ff hs_ff_constant(uint8_t i) {
  if (i == 0) return hs_ff_pi;
  if (i == 1) return hs_ff_four_pi;
  if (i == 2) return HALF_PI;
  if (i == 3) return LN2;
  return inv_fact((int8_t)(i - 4));
}
#endif
