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

/* 2^(m/32) for m = 0..31 */
static const hs_ff EXP2_32[32] PROGMEM = {
    {1.00000000e+00f, 0.00000000e+00f}, {1.02189720e+00f, -4.81155986e-08f},
    {1.04427373e+00f, 4.83347016e-08f}, {1.06714046e+00f, -5.93375198e-08f},
    {1.09050775e+00f, -1.30775399e-08f}, {1.11438680e+00f, -5.43554002e-08f},
    {1.13878858e+00f, 5.38622231e-08f}, {1.16372490e+00f, -4.05144149e-08f},
    {1.18920708e+00f, 3.79763527e-08f}, {1.21524739e+00f, -3.26739489e-08f},
    {1.24185777e+00f, 4.49683810e-08f}, {1.26905096e+00f, 1.41933332e-09f},
    {1.29683959e+00f, -4.01899953e-08f}, {1.32523668e+00f, -3.49637332e-08f},
    {1.35425556e+00f, -1.01233493e-08f}, {1.38390994e+00f, -5.87557736e-08f},
    {1.41421354e+00f, 2.42032350e-08f}, {1.44518077e+00f, 3.32419994e-08f},
    {1.47682619e+00f, -4.50089885e-08f}, {1.50916445e+00f, -2.49593732e-08f},
    {1.54221082e+00f, 8.07090483e-09f}, {1.57598090e+00f, -5.66102543e-08f},
    {1.61049032e+00f, 9.83621717e-09f}, {1.64575553e+00f, -5.12497209e-08f},
    {1.68179286e+00f, -2.47553267e-08f}, {1.71861935e+00f, -4.84961760e-08f},
    {1.75625217e+00f, -9.23577037e-09f}, {1.79470909e+00f, -1.14150449e-08f},
    {1.83400810e+00f, -1.12392780e-08f}, {1.87416768e+00f, -4.66300563e-08f},
    {1.91520655e+00f, 9.84532811e-09f}, {1.95714414e+00f, -1.70218044e-08f},
};
static const hs_ff LN2_32 = {2.16608495e-02f, -5.95204441e-11f}; /* ln(2) / 32 */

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

hs_ff hs_ff_poly_inv_fact(float x, int8_t k) {
  /* Horner with the float-float 1/i! */
  hs_ff p = inv_fact(k);
  for (int8_t i = k - 1; i >= 0; i--) p = hs_ff_add(hs_ff_mul_f(p, x), inv_fact(i));
  return p;
}

hs_ff hs_ff_exp(hs_ff a) {
  if (a.hi < -87.0f) return hs_ff_from(0.0f);
  if (a.hi > 88.0f) return hs_ff_from(INFINITY);
  /* a = (32 k + m) ln2/32 + r, |r| <= ln2/64: exp(a) = 2^k 2^(m/32) exp(r) */
  float nf = floorf(a.hi * 46.1662413f + 0.5f); /* 32 / ln2 */
  int16_t n = (int16_t)nf;
  int16_t k = n >> 5; /* floor division: m = n - 32 k in [0, 32) */
  uint8_t m = (uint8_t)(n & 31);
  hs_ff r = hs_ff_sub(a, hs_ff_mul_f(LN2_32, nf));
  /* expm1(r) = r + r^2/2 + r^3 (1/3! + ... + r^4/7!): the last part is
   * below 2.2e-7, so plain float leaves < 1e-13 there; the first term left
   * out is < 1e-20 */
  float x = r.hi, tail = 1.98412701e-04f; /* 1/7! */
  tail = tail * x + 1.38888892e-03f;
  tail = tail * x + 8.33333377e-03f;
  tail = tail * x + 4.16666679e-02f;
  tail = tail * x + 1.66666672e-01f;
  hs_ff r2 = hs_ff_mul(r, r);
  r2.hi *= 0.5f;
  r2.lo *= 0.5f;
  hs_ff e = hs_ff_add(r, hs_ff_add(r2, hs_ff_from(tail * x * x * x)));
  hs_ff t;
  memcpy_P(&t, &EXP2_32[m], sizeof t);
  hs_ff y = hs_ff_add(t, hs_ff_mul(t, e));
  y.hi = ldexpf(y.hi, k);
  y.lo = ldexpf(y.lo, k);
  return y;
}

hs_ff hs_ff_log(hs_ff a) {
  /* Newton on exp: y1 = y0 + a exp(-y0) - 1, from the float estimate */
  float y0 = logf(a.hi);
  hs_ff t = hs_ff_sub(hs_ff_mul(a, hs_ff_exp(hs_ff_from(-y0))), hs_ff_from(1.0f));
  return hs_ff_add(hs_ff_from(y0), t);
}

hs_ff hs_ff_quarter_cos(uint32_t j) {
  /* beyond pi/4 use the complement: cos(pi/2 x) = sin(pi/2 (1 - x)) */
  uint8_t use_sin = j > (1UL << 21);
  if (use_sin) j = (1UL << 22) - j;
  float x = (float)j * 2.384185791015625e-7f; /* j / 2^22, exact */
  hs_ff th = hs_ff_mul_f(HALF_PI, x);
  hs_ff th2 = hs_ff_mul(th, th);
  /* |th| <= pi/4: Horner in y = th^2 on the Taylor series, coefficient m
   * with sign (-1)^m. Terms below 1e-4 are summed in plain float (error
   * < 1e-11), the rest in float-float; the first left out is below 1e-16. */
  float y = th2.hi;
  if (use_sin) { /* sin(th) = th sum_m (-1)^m y^m / (2m+1)! */
    float tail = 0.0f;
    for (int8_t m = 7; m >= 3; m--) tail = tail * y + signed_coef(2 * m + 1, m).hi;
    hs_ff p = hs_ff_from(tail);
    for (int8_t m = 2; m >= 0; m--) p = hs_ff_add(hs_ff_mul(p, th2), signed_coef(2 * m + 1, m));
    return hs_ff_mul(p, th);
  }
  float tail = 0.0f; /* cos(th) = sum_m (-1)^m y^m / (2m)! */
  for (int8_t m = 8; m >= 4; m--) tail = tail * y + signed_coef(2 * m, m).hi;
  hs_ff p = hs_ff_from(tail);
  for (int8_t m = 3; m >= 0; m--) p = hs_ff_add(hs_ff_mul(p, th2), signed_coef(2 * m, m));
  return p;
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
  if (i == 3) return LN2_32;
  if (i < 22) return inv_fact((int8_t)(i - 4));
  hs_ff t;
  memcpy_P(&t, &EXP2_32[i - 22], sizeof t);
  return t;
}
#endif
