/* hs_store: see hs_store.h.
 * SPDX-License-Identifier: MIT
 */
#include "hs_store.h"

#include <avr/eeprom.h>
#include <avr/pgmspace.h>
#include <math.h>
#include <string.h>

#include "hs_generated_params.h"
#include "hs_numfmt.h"

/* The generated header's rule set must be one the schema knows. */
#if HS_PARAMS_RULESET_ID == HS_RULESET_IANT13
_Static_assert(HS_PARAMS_COUNT == HS_IANT13_COUNT, "header and schema disagree");
#elif HS_PARAMS_RULESET_ID == HS_RULESET_CPFA7
_Static_assert(HS_PARAMS_COUNT == HS_CPFA7_COUNT, "header and schema disagree");
#else
#error "unknown HS_PARAMS_RULESET_ID"
#endif
_Static_assert(HS_PARAMS_VERSION == HS_FORMAT_VERSION, "header and schema versions differ");
_Static_assert(sizeof(float) == 4, "the record stores IEEE-754 float32");

uint8_t hs_ruleset_size(uint8_t id) {
  if (id == HS_RULESET_IANT13) return HS_IANT13_COUNT;
  if (id == HS_RULESET_CPFA7) return HS_CPFA7_COUNT;
  return 0;
}

uint8_t hs_ruleset_for_count(uint8_t count) {
  if (count == HS_IANT13_COUNT) return HS_RULESET_IANT13;
  if (count == HS_CPFA7_COUNT) return HS_RULESET_CPFA7;
  return 0xFF;
}

const char *hs_ruleset_name_P(uint8_t id) {
  return id == HS_RULESET_IANT13 ? hs_iant13_name : hs_cpfa7_name;
}

const char *hs_param_name_P(uint8_t id, uint8_t i) {
  const char *s = id == HS_RULESET_IANT13 ? hs_iant13_names : hs_cpfa7_names;
  while (i--) s += strlen_P(s) + 1;
  return s;
}

float hs_param_low(uint8_t id, uint8_t i) {
  return pgm_read_float(id == HS_RULESET_IANT13 ? &hs_iant13_low[i] : &hs_cpfa7_low[i]);
}

float hs_param_high(uint8_t id, uint8_t i) {
  return pgm_read_float(id == HS_RULESET_IANT13 ? &hs_iant13_high[i] : &hs_cpfa7_high[i]);
}

uint8_t hs_param_ok(uint8_t id, uint8_t i, float v) {
  /* written so that NaN fails both comparisons and is refused */
  return v >= hs_param_low(id, i) && v <= hs_param_high(id, i);
}

void hs_store_defaults(hs_params_t *p) {
  memset(p, 0, sizeof *p);
  /* the header's named constants, in schema order */
  const float d[HS_PARAMS_COUNT] = HS_PARAMS_VALUES;
  p->ruleset = HS_PARAMS_RULESET_ID;
  memcpy(p->v, d, sizeof d);
}

uint32_t hs_params_crc(const hs_params_t *p) {
  /* AVR floats are little-endian IEEE-754 single: the bytes are the layout */
  return hs_crc32_update(0, (const uint8_t *)p->v, (uint16_t)(4u * hs_ruleset_size(p->ruleset)));
}

uint8_t hs_defaults_crc_ok(void) {
  hs_params_t d;
  hs_store_defaults(&d);
  return hs_params_crc(&d) == HS_PARAMS_CRC32;
}

uint8_t hs_store_load(hs_params_t *p) {
  uint8_t head[4];
  eeprom_read_block(head, (const void *)HS_EEPROM_ADDR, 4);
  if (head[0] != 'H' || head[1] != 'S' || head[2] != HS_FORMAT_VERSION) return 0;
  uint8_t n = hs_ruleset_size(head[3]);
  if (!n) return 0;
  hs_params_t cand;
  memset(&cand, 0, sizeof cand);
  cand.ruleset = head[3];
  eeprom_read_block(cand.v, (const void *)(HS_EEPROM_ADDR + 4), 4u * n);
  uint32_t crc;
  eeprom_read_block(&crc, (const void *)(HS_EEPROM_ADDR + 4 + 4u * n), 4);
  if (crc != hs_params_crc(&cand)) return 0;
  for (uint8_t i = 0; i < n; i++)
    if (!hs_param_ok(cand.ruleset, i, cand.v[i])) return 0;
  *p = cand;
  return 1;
}

void hs_store_save(const hs_params_t *p) {
  uint8_t n = hs_ruleset_size(p->ruleset);
  uint8_t head[4] = {'H', 'S', HS_FORMAT_VERSION, p->ruleset};
  uint32_t crc = hs_params_crc(p);
  /* invalidate first, so a reset half-way leaves no record that looks valid */
  eeprom_update_byte((uint8_t *)HS_EEPROM_ADDR, 0xFF);
  eeprom_update_block(p->v, (void *)(HS_EEPROM_ADDR + 4), 4u * n);
  eeprom_update_block(&crc, (void *)(HS_EEPROM_ADDR + 4 + 4u * n), 4);
  eeprom_update_block(head + 1, (void *)(HS_EEPROM_ADDR + 1), 3);
  eeprom_update_byte((uint8_t *)HS_EEPROM_ADDR, head[0]);
}

void hs_store_erase(void) { eeprom_update_byte((uint8_t *)HS_EEPROM_ADDR, 0xFF); }
