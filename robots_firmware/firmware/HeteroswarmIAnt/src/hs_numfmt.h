/* hs_numfmt: exact decimal <-> float32 conversion and CRC-32 for the
 * heteroswarm iAnt firmware. Integer arithmetic only, so the AVR and a host
 * build give the same results; robots_firmware/protocol.py is the Python
 * twin (decimal_to_f32, format_f32, crc32_values).
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_NUMFMT_H
#define HS_NUMFMT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum hs_num_status {
  HS_NUM_OK = 0,
  HS_NUM_EMPTY,     /* no characters */
  HS_NUM_EXPONENT,  /* an 'e' or 'E': exponents are refused */
  HS_NUM_NAN,       /* "nan", "inf" and the like */
  HS_NUM_SYNTAX,    /* anything else that is not [+-]digits[.digits] */
  HS_NUM_DIGITS,    /* more than HS_NUM_MAX_SIG significant digits */
  HS_NUM_LONG,      /* more than HS_NUM_MAX_FIELD characters */
  HS_NUM_RANGE      /* an integer outside the allowed range */
};

#define HS_NUM_MAX_SIG 9
#define HS_NUM_MAX_FIELD 24
#define HS_NUM_MAX_DECIMALS 20
/* Longest text hs_format_f32 writes, without the terminating NUL. */
#define HS_NUM_FORMAT_MAX 24

/* Parse s[0..len) as a plain decimal ([+-]digits[.digits], at least one
 * digit, at most 9 significant digits, at most 24 characters) into the
 * nearest float32 (ties to even). -0 becomes +0. */
uint8_t hs_parse_f32(const char *s, uint8_t len, float *out);

/* Parse s[0..len) as an unsigned decimal integer in [0, max]. */
uint8_t hs_parse_u32(const char *s, uint8_t len, uint32_t max, uint32_t *out);

/* Parse s[0..len) as an unsigned decimal integer in [0, 2^64 - 1]: digits
 * only (no sign), at most HS_NUM_MAX_U64 of them, leading zeros counted. */
#define HS_NUM_MAX_U64 20
uint8_t hs_parse_u64(const char *s, uint8_t len, uint64_t *out);

/* Parse s[0..len) as a decimal integer in [min, max] with optional sign. */
uint8_t hs_parse_i32(const char *s, uint8_t len, int32_t min, int32_t max, int32_t *out);

/* Write f as its exact value rounded half-even to 9 significant digits and
 * at most 20 decimals, positional, trailing zeros trimmed ("0" for zero).
 * |f| >= 1e9 is written "ovf", NaN "nan", infinities "inf"/"-inf".
 * buf must hold HS_NUM_FORMAT_MAX + 1 bytes. Returns the length. */
uint8_t hs_format_f32(float f, char *buf);

/* The same for the exact value hi + lo of a float-float (hs_ff.h). */
uint8_t hs_format_ff(float hi, float lo, char *buf);

/* Write v in decimal; buf must hold 11 bytes. Returns the length. */
uint8_t hs_format_u32(uint32_t v, char *buf);

/* CRC-32 as zlib.crc32: start with crc = 0, feed blocks in order. */
uint32_t hs_crc32_update(uint32_t crc, const uint8_t *data, uint16_t len);

#ifdef __cplusplus
}
#endif

#endif /* HS_NUMFMT_H */
