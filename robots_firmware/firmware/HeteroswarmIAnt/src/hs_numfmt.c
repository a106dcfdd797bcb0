/* hs_numfmt: exact decimal <-> float32 conversion and CRC-32.
 *
 * Arduino's Stream::parseFloat cannot read an exponent and loses precision
 * past about 9 digits (robots facts section 7), and avr-libc's printf has no
 * %f without printf_flt, so the firmware converts numbers itself. Both
 * directions are exact: a 192-bit integer (twelve 16-bit limbs, so the AVR
 * needs no 64-bit division) holds the scaled value, and rounding is
 * half-even on the exact remainder.
 * SPDX-License-Identifier: MIT
 */
#include "hs_numfmt.h"

#include <string.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "hs_parse_u64 copies 16-bit limbs into a uint64: little-endian only"
#endif

#define LIMBS 12 /* 16-bit limbs, least significant first: 192 bits */

typedef struct {
  uint16_t h[LIMBS];
} big_t;

static void big_set(big_t *x, uint32_t v) {
  memset(x, 0, sizeof *x);
  x->h[0] = (uint16_t)v;
  x->h[1] = (uint16_t)(v >> 16);
}

/* x *= m for a small m (the caller keeps the product below 2^128). */
static void big_mul_small(big_t *x, uint8_t m) {
  uint32_t c = 0;
  for (uint8_t i = 0; i < LIMBS; i++) {
    c += (uint32_t)x->h[i] * m;
    x->h[i] = (uint16_t)c;
    c >>= 16;
  }
}

/* x = floor(x / d) for d <= 255; returns the remainder. */
static uint8_t big_div_small(big_t *x, uint8_t d) {
  uint32_t r = 0;
  for (int8_t i = LIMBS - 1; i >= 0; i--) {
    r = (r << 16) | x->h[i];
    x->h[i] = (uint16_t)(r / d);
    r %= d;
  }
  return (uint8_t)r;
}

static uint8_t big_bitlen(const big_t *x) {
  for (int8_t i = LIMBS - 1; i >= 0; i--) {
    uint16_t v = x->h[i];
    if (v) {
      uint8_t n = 0;
      while (v) {
        v >>= 1;
        n++;
      }
      return (uint8_t)(i * 16 + n);
    }
  }
  return 0;
}

static uint8_t big_bit(const big_t *x, int16_t b) {
  if (b < 0 || b >= LIMBS * 16) return 0;
  return (x->h[b >> 4] >> (b & 15)) & 1;
}

/* Is any bit below position b set? */
static uint8_t big_any_below(const big_t *x, int16_t b) {
  if (b <= 0) return 0;
  if (b > LIMBS * 16) b = LIMBS * 16;
  uint8_t full = (uint8_t)(b >> 4);
  for (uint8_t i = 0; i < full; i++)
    if (x->h[i]) return 1;
  uint8_t rest = b & 15;
  if (rest && (x->h[full] & (uint16_t)((1u << rest) - 1))) return 1;
  return 0;
}

static void big_shl(big_t *x, uint8_t k) {
  while (k >= 16) {
    for (int8_t i = LIMBS - 1; i > 0; i--) x->h[i] = x->h[i - 1];
    x->h[0] = 0;
    k -= 16;
  }
  if (k) {
    for (int8_t i = LIMBS - 1; i > 0; i--)
      x->h[i] = (uint16_t)((x->h[i] << k) | (x->h[i - 1] >> (16 - k)));
    x->h[0] = (uint16_t)(x->h[0] << k);
  }
}

static void big_shr(big_t *x, uint8_t k) {
  while (k >= 16) {
    for (uint8_t i = 0; i < LIMBS - 1; i++) x->h[i] = x->h[i + 1];
    x->h[LIMBS - 1] = 0;
    k -= 16;
  }
  if (k) {
    for (uint8_t i = 0; i < LIMBS - 1; i++)
      x->h[i] = (uint16_t)((x->h[i] >> k) | (x->h[i + 1] << (16 - k)));
    x->h[LIMBS - 1] >>= k;
  }
}

/* x += y */
static void big_add(big_t *x, const big_t *y) {
  uint32_t c = 0;
  for (uint8_t i = 0; i < LIMBS; i++) {
    c += (uint32_t)x->h[i] + y->h[i];
    x->h[i] = (uint16_t)c;
    c >>= 16;
  }
}

/* x -= y, for x >= y */
static void big_sub(big_t *x, const big_t *y) {
  uint32_t b = 0;
  for (uint8_t i = 0; i < LIMBS; i++) {
    uint32_t d = (uint32_t)x->h[i] - y->h[i] - b;
    x->h[i] = (uint16_t)d;
    b = (d >> 16) & 1;
  }
}

static uint32_t big_low32(const big_t *x) {
  return (uint32_t)x->h[0] | ((uint32_t)x->h[1] << 16);
}

static uint8_t bitlen32(uint32_t v) {
  uint8_t n = 0;
  while (v) {
    v >>= 1;
    n++;
  }
  return n;
}

static uint8_t is_digit(char c) { return c >= '0' && c <= '9'; }

uint8_t hs_parse_f32(const char *s, uint8_t len, float *out) {
  if (len == 0) return HS_NUM_EMPTY;
  if (len > HS_NUM_MAX_FIELD) return HS_NUM_LONG;
  uint8_t i = 0, neg = 0;
  if (s[0] == '+' || s[0] == '-') {
    neg = s[0] == '-';
    i = 1;
  }
  if (i < len && (s[i] == 'n' || s[i] == 'N' || s[i] == 'i' || s[i] == 'I')) return HS_NUM_NAN;
  uint32_t d = 0;
  uint8_t sig = 0, ndig = 0, dec = 0, point = 0;
  for (; i < len; i++) {
    char c = s[i];
    if (is_digit(c)) {
      ndig++;
      if (point) dec++;
      if (sig == 0 && c == '0') continue; /* leading zeros are not significant */
      if (++sig > HS_NUM_MAX_SIG) return HS_NUM_DIGITS;
      d = d * 10 + (uint8_t)(c - '0');
    } else if (c == '.' && !point) {
      point = 1;
    } else if ((c == 'e' || c == 'E') && ndig) {
      return HS_NUM_EXPONENT;
    } else {
      return HS_NUM_SYNTAX;
    }
  }
  if (ndig == 0) return HS_NUM_SYNTAX;
  if (d == 0) {
    *out = 0.0f;
    return HS_NUM_OK;
  }
  /* value = d / 10^dec. Scale d to [2^125, 2^126), divide by 10 dec times
   * (nested floors equal one floor), keep whether anything was dropped. */
  big_t x;
  big_set(&x, d);
  uint8_t shift = (uint8_t)(126 - bitlen32(d));
  big_shl(&x, shift);
  uint8_t sticky = 0;
  for (uint8_t k = 0; k < dec; k++)
    if (big_div_small(&x, 10)) sticky = 1;
  /* value = x * 2^-shift; x has at least 52 bits since dec <= 22. */
  int16_t lo = (int16_t)big_bitlen(&x) - 24;
  uint8_t round = big_bit(&x, lo - 1);
  if (big_any_below(&x, lo - 1)) sticky = 1;
  big_t m = x;
  big_shr(&m, (uint8_t)lo);
  uint32_t mant = big_low32(&m) & 0xFFFFFFUL;
  if (round && (sticky || (mant & 1))) {
    mant++;
    if (mant == (1UL << 24)) {
      mant >>= 1;
      lo++;
    }
  }
  int16_t biased = lo - shift + 23 + 127; /* value = mant * 2^(lo - shift) */
  if (biased <= 0 || biased >= 255) return HS_NUM_RANGE; /* unreachable for 24-char fields */
  uint32_t bits = ((uint32_t)neg << 31) | ((uint32_t)biased << 23) | (mant & 0x7FFFFFUL);
  memcpy(out, &bits, sizeof bits);
  return HS_NUM_OK;
}

uint8_t hs_parse_u32(const char *s, uint8_t len, uint32_t max, uint32_t *out) {
  if (len == 0) return HS_NUM_EMPTY;
  if (len > HS_NUM_MAX_FIELD) return HS_NUM_LONG;
  uint32_t v = 0;
  for (uint8_t i = 0; i < len; i++) {
    char c = s[i];
    if (!is_digit(c)) {
      if ((c == 'e' || c == 'E') && i) return HS_NUM_EXPONENT;
      return HS_NUM_SYNTAX;
    }
    uint8_t dg = (uint8_t)(c - '0');
    if (v > 429496729UL || (v == 429496729UL && dg > 5)) return HS_NUM_RANGE;
    v = v * 10 + dg;
  }
  if (v > max) return HS_NUM_RANGE;
  *out = v;
  return HS_NUM_OK;
}

uint8_t hs_parse_u64(const char *s, uint8_t len, uint64_t *out) {
  if (len == 0) return HS_NUM_EMPTY;
  /* the characters first, so "1e30" is an exponent, not too many digits */
  for (uint8_t i = 0; i < len; i++) {
    if (!is_digit(s[i])) return ((s[i] == 'e' || s[i] == 'E') && i) ? HS_NUM_EXPONENT : HS_NUM_SYNTAX;
  }
  if (len > HS_NUM_MAX_U64) return HS_NUM_DIGITS;
  /* in the 192-bit integer (no 64-bit arithmetic: less flash on the AVR);
   * 20 digits stay below 2^67, so limb 4 (bits 64-79) says out of range */
  big_t x, d;
  big_set(&x, 0);
  for (uint8_t i = 0; i < len; i++) {
    big_mul_small(&x, 10);
    big_set(&d, (uint8_t)(s[i] - '0'));
    big_add(&x, &d);
  }
  if (x.h[4]) return HS_NUM_RANGE;
  /* limbs least significant first, each little-endian: the uint64's bytes
   * (no 64-bit shifts pulled in) */
  memcpy(out, x.h, sizeof *out);
  return HS_NUM_OK;
}

uint8_t hs_parse_i32(const char *s, uint8_t len, int32_t min, int32_t max, int32_t *out) {
  if (len == 0) return HS_NUM_EMPTY;
  uint8_t neg = 0;
  if (s[0] == '-' || s[0] == '+') {
    neg = s[0] == '-';
    s++;
    len--;
  }
  uint32_t mag;
  uint8_t st = hs_parse_u32(s, len, 2147483648UL, &mag);
  if (st) return st;
  int32_t v;
  if (neg)
    v = (mag == 2147483648UL) ? (int32_t)(-2147483647L - 1) : -(int32_t)mag;
  else if (mag > 2147483647UL)
    return HS_NUM_RANGE;
  else
    v = (int32_t)mag;
  if (v < min || v > max) return HS_NUM_RANGE;
  *out = v;
  return HS_NUM_OK;
}

uint8_t hs_format_u32(uint32_t v, char *buf) {
  char tmp[10];
  uint8_t n = 0;
  do {
    tmp[n++] = (char)('0' + v % 10);
    v /= 10;
  } while (v);
  for (uint8_t i = 0; i < n; i++) buf[i] = tmp[n - 1 - i];
  buf[n] = 0;
  return n;
}

static uint8_t copy_str(char *buf, const char *s) {
  uint8_t n = (uint8_t)strlen(s);
  memcpy(buf, s, n + 1);
  return n;
}

/* Split a finite float into sign, integer mantissa and binary exponent. */
static void unpack(float f, uint8_t *neg, uint32_t *mant, int16_t *e2) {
  uint32_t bits;
  memcpy(&bits, &f, sizeof bits);
  *neg = (uint8_t)(bits >> 31);
  uint8_t ex = (uint8_t)(bits >> 23);
  *mant = bits & 0x7FFFFFUL;
  if (ex == 0) {
    *e2 = -149;
  } else {
    *mant |= 1UL << 23;
    *e2 = (int16_t)ex - 150;
  }
}

/* Most bits kept between the parts of a float-float: lo is at most 2^-64
 * of hi beyond this, too little to move a 9-digit rounding. */
#define FF_MAX_SHIFT 64

uint8_t hs_format_ff(float hi, float lo, char *buf) {
  uint32_t bits;
  memcpy(&bits, &hi, sizeof bits);
  if (((bits >> 23) & 0xFF) == 0xFF) return copy_str(buf, (bits & 0x7FFFFFUL) ? "nan" : ((bits >> 31) ? "-inf" : "inf"));
  uint8_t neg, lneg;
  uint32_t mh, ml;
  int16_t eh, el;
  unpack(hi, &neg, &mh, &eh);
  unpack(lo, &lneg, &ml, &el);
  if (mh == 0) { /* hi == 0 means the value is 0 */
    return copy_str(buf, "0");
  }
  /* value = (mh 2^s -+ ml) 2^e2 with e2 = el, s = eh - el; or mh 2^eh */
  big_t m;
  big_set(&m, mh);
  int16_t e2 = eh;
  if (ml != 0) {
    int16_t s = eh - el;
    if (s > FF_MAX_SHIFT) { /* keep only the direction of lo */
      ml = 1;
      s = FF_MAX_SHIFT;
    }
    big_shl(&m, (uint8_t)s);
    e2 = eh - s;
    big_t l;
    big_set(&l, ml);
    if (lneg == neg) {
      big_add(&m, &l);
    } else {
      big_sub(&m, &l);
    }
  }
  /* Find p (decimals) with floor(value * 10^p) in [1e8, 1e9): then the
   * value's decimal exponent is 8 - p exactly. */
  int16_t l2 = (int16_t)big_bitlen(&m) - 1 + e2; /* floor(log2 value) */
  int16_t p = 8 - (int16_t)(((int32_t)l2 * 1233) >> 12); /* 1233/4096 ~ log10(2) */
  if (p > HS_NUM_MAX_DECIMALS) p = HS_NUM_MAX_DECIMALS;
  uint32_t n;
  uint8_t round, sticky;
  for (;;) {
    if (p < 0) return copy_str(buf, "ovf");
    big_t x = m;
    for (int16_t k = 0; k < p; k++) big_mul_small(&x, 10);
    round = sticky = 0;
    if (e2 >= 0) {
      if (big_bitlen(&x) + e2 > 31) { /* too big for this p */
        p--;
        continue;
      }
      big_shl(&x, (uint8_t)e2);
    } else {
      int16_t k = -e2;
      round = big_bit(&x, k - 1);
      sticky = big_any_below(&x, k - 1);
      if (k >= LIMBS * 16)
        big_set(&x, 0);
      else
        big_shr(&x, (uint8_t)k);
    }
    if (big_bitlen(&x) > 30 || big_low32(&x) >= 1000000000UL) {
      p--;
      continue;
    }
    n = big_low32(&x);
    if (n < 100000000UL && p < HS_NUM_MAX_DECIMALS) {
      p++;
      continue;
    }
    break;
  }
  if (round && (sticky || (n & 1))) n++;
  char dig[11];
  uint8_t nd = hs_format_u32(n, dig);
  uint8_t o = 0;
  if (neg && n) buf[o++] = '-';
  if (p == 0) {
    memcpy(buf + o, dig, nd);
    o += nd;
  } else {
    if (nd <= p) {
      buf[o++] = '0';
      buf[o++] = '.';
      for (int16_t z = 0; z < p - nd; z++) buf[o++] = '0';
      memcpy(buf + o, dig, nd);
      o += nd;
    } else {
      memcpy(buf + o, dig, nd - p);
      o += nd - p;
      buf[o++] = '.';
      memcpy(buf + o, dig + nd - p, p);
      o += p;
    }
    while (buf[o - 1] == '0') o--; /* trim the fraction's trailing zeros */
    if (buf[o - 1] == '.') o--;
  }
  buf[o] = 0;
  return o;
}

uint8_t hs_format_f32(float f, char *buf) { return hs_format_ff(f, 0.0f, buf); }

uint32_t hs_crc32_update(uint32_t crc, const uint8_t *data, uint16_t len) {
  crc = ~crc;
  while (len--) {
    crc ^= *data++;
    for (uint8_t k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320UL & (0UL - (crc & 1)));
  }
  return ~crc;
}
