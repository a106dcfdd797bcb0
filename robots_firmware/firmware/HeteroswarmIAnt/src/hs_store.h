/* hs_store: the active parameter set, its validation against the schema's
 * bounds, and its EEPROM record.
 *
 * EEPROM record at address HS_EEPROM_ADDR (0), HS_RECORD_SIZE(n) bytes:
 *   0  'H'  1  'S'  2  layout version (HS_FORMAT_VERSION)  3  rule-set id
 *   4  the n values, little-endian IEEE-754 float32, schema order
 *   4 + 4n  CRC-32 (zlib) of those 4n value bytes, little-endian
 * n follows from the rule-set id. A record that fails any check (magic,
 * version, id, CRC, bounds) is ignored and the compiled-in defaults are used.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_STORE_H
#define HS_STORE_H

#include <stdint.h>

#include "hs_decisions.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_EEPROM_ADDR 0
#define HS_RECORD_SIZE(n) (4u + 4u * (n) + 4u)

enum hs_source { HS_SOURCE_DEFAULT = 0, HS_SOURCE_EEPROM, HS_SOURCE_SERIAL };

/* Values of a rule set; 0 for an unknown id. */
uint8_t hs_ruleset_size(uint8_t id);
/* Rule-set id for a value count, or 0xFF when none has that many. */
uint8_t hs_ruleset_for_count(uint8_t count);
/* PROGMEM strings: the rule set's name, and parameter i's name. */
const char *hs_ruleset_name_P(uint8_t id);
const char *hs_param_name_P(uint8_t id, uint8_t i);
float hs_param_low(uint8_t id, uint8_t i);
float hs_param_high(uint8_t id, uint8_t i);
/* Is v inside parameter i's float32 bounds (NaN never is)? */
uint8_t hs_param_ok(uint8_t id, uint8_t i, float v);

/* The compiled-in defaults (hs_generated_params.h). */
void hs_store_defaults(hs_params_t *p);
/* CRC-32 of p's values as little-endian float32 (the header's HS_PARAMS_CRC32). */
uint32_t hs_params_crc(const hs_params_t *p);
/* Does the CRC of the compiled-in defaults equal HS_PARAMS_CRC32? */
uint8_t hs_defaults_crc_ok(void);
/* Load the EEPROM record into p if it is valid; returns 1 if it was. */
uint8_t hs_store_load(hs_params_t *p);
/* Write p's record (only the bytes that differ are written). */
void hs_store_save(const hs_params_t *p);
/* Invalidate the record, so the next boot uses the defaults. */
void hs_store_erase(void);

#ifdef __cplusplus
}
#endif

#endif /* HS_STORE_H */
