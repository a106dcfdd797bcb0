/* hs_protocol: see hs_protocol.h and the README, section "The serial protocol".
 * SPDX-License-Identifier: MIT
 */
#include "hs_protocol.h"

#include <avr/interrupt.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <string.h>

#include "hs_mem.h"
#include "hs_numfmt.h"
#include "hs_store.h"

namespace {
const uint32_t kMaxT = 16777216UL;   /* search steps: exact in float32 */
const uint32_t kMaxDelayMs = 60000UL;
}  // namespace

void HsProtocol::begin() {
  if (hs_store_load(&params_)) {
    source_ = HS_SOURCE_EEPROM;
  } else {
    hs_store_defaults(&params_);
    source_ = HS_SOURCE_DEFAULT;
  }
  hs_decision_seed(&rng_, 0);
  io_.println(F("ready"));
}

void HsProtocol::poll() {
  while (io_.available() > 0) {
    int c = io_.read();
    if (c < 0) break;
    if (c == '\n' || c == '\r') {
      if (!overflow_ && len_ > 0) {
        line_[len_] = 0;
        run();
      }
      len_ = 0;
      overflow_ = garbage_ = false;
      continue;
    }
    if (overflow_) continue; /* already answered; skip to the line's end */
    if (len_ >= HS_MAX_LINE) {
      overflow_ = true;
      error(F("line too long"));
      continue;
    }
    if (c < 0x20 || c > 0x7E) {
      garbage_ = true;
      c = '?';
    }
    line_[len_++] = (char)c;
  }
  /* Nothing waiting: sleep until the next interrupt (a received byte, the
   * millis() timer). Checked with interrupts off, so a byte arriving between
   * the check and the sleep still wakes it (sei takes effect after sleep). */
  set_sleep_mode(SLEEP_MODE_IDLE);
  cli();
  if (io_.available() <= 0) {
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
  sei();
}

void HsProtocol::split() {
  nfields_ = 0;
  uint16_t start = 0;
  for (uint16_t i = 0; i <= len_; i++) {
    if (i == len_ || line_[i] == ',') {
      if (nfields_ < kMaxFields) {
        field_[nfields_] = line_ + start;
        flen_[nfields_] = (uint8_t)((i - start) > 255 ? 255 : (i - start));
      }
      if (nfields_ < 255) nfields_++;
      start = i + 1;
    }
  }
}

bool HsProtocol::is(const char *name_P) const {
  return flen_[0] == strlen_P(name_P) && strncmp_P(field_[0], name_P, flen_[0]) == 0;
}

void HsProtocol::error(const __FlashStringHelper *reason) {
  io_.print(F("error,"));
  io_.println(reason);
}

bool HsProtocol::wantArgs(uint8_t n) {
  if (nfields_ == n + 1) return true;
  io_.print(F("error,"));
  io_.write((const uint8_t *)field_[0], flen_[0]);
  io_.print(F(" takes "));
  io_.print(n);
  io_.println(n == 1 ? F(" argument") : F(" arguments"));
  return false;
}

void HsProtocol::printFloat(float f) {
  char buf[HS_NUM_FORMAT_MAX + 1];
  hs_format_f32(f, buf);
  io_.print(buf);
}

void HsProtocol::replyBool(const __FlashStringHelper *name, uint8_t v) {
  io_.print(name);
  io_.println(v ? F(",1") : F(",0"));
}

static const __FlashStringHelper *numReason(uint8_t st) {
  switch (st) {
    case HS_NUM_EMPTY: return F("empty");
    case HS_NUM_EXPONENT: return F("exponent not allowed");
    case HS_NUM_NAN: return F("not a number");
    case HS_NUM_DIGITS: return F("too many digits");
    case HS_NUM_LONG: return F("too long");
    case HS_NUM_RANGE: return F("out of range");
    default: return F("bad number");
  }
}

static void argError(Stream &io, uint8_t i, const __FlashStringHelper *reason) {
  io.print(F("error,argument "));
  io.print(i);
  io.print(F(": "));
  io.println(reason);
}

bool HsProtocol::argFloat(uint8_t i, float *out) {
  uint8_t st = hs_parse_f32(field_[i], flen_[i], out);
  if (st) argError(io_, i, numReason(st));
  return st == HS_NUM_OK;
}

bool HsProtocol::argU32(uint8_t i, uint32_t max, uint32_t *out) {
  uint8_t st = hs_parse_u32(field_[i], flen_[i], max, out);
  if (st) argError(io_, i, numReason(st));
  return st == HS_NUM_OK;
}

bool HsProtocol::argI32(uint8_t i, int32_t min, int32_t max, int32_t *out) {
  uint8_t st = hs_parse_i32(field_[i], flen_[i], min, max, out);
  if (st) argError(io_, i, numReason(st));
  return st == HS_NUM_OK;
}

bool HsProtocol::argInformed(uint8_t i, uint8_t *out) {
  uint32_t v;
  if (!argU32(i, HS_INFORMED_MEMORY, &v)) return false;
  *out = (uint8_t)v;
  return true;
}

bool HsProtocol::argNeighbours(uint8_t i, int8_t *out) {
  int32_t v;
  if (!argI32(i, -1, 8, &v)) return false;
  *out = (int8_t)v;
  return true;
}

void HsProtocol::setParameters() {
  uint8_t count = nfields_ - 1;
  uint8_t id = hs_ruleset_for_count(count);
  if (id == 0xFF) {
    io_.print(F("error,bad field count "));
    io_.print(count);
    io_.print(F(" (want "));
    io_.print(HS_CPFA7_COUNT);
    io_.print(F(" or "));
    io_.print(HS_IANT13_COUNT);
    io_.println(F(")"));
    return;
  }
  hs_params_t cand;
  memset(&cand, 0, sizeof cand);
  cand.ruleset = id;
  for (uint8_t i = 0; i < count; i++) {
    float v;
    uint8_t st = hs_parse_f32(field_[i + 1], flen_[i + 1], &v);
    bool ok = st == HS_NUM_OK && hs_param_ok(id, i, v);
    if (!ok) {
      io_.print(F("error,field "));
      io_.print(i + 1);
      io_.print(F(" ("));
      io_.print((const __FlashStringHelper *)hs_param_name_P(id, i));
      io_.print(F("): "));
      if (st) {
        io_.println(numReason(st));
      } else {
        io_.print(F("out of bounds ["));
        printFloat(hs_param_low(id, i));
        io_.print(' ');
        printFloat(hs_param_high(id, i));
        io_.println(']');
      }
      return; /* the active set is untouched */
    }
    cand.v[i] = v;
  }
  params_ = cand;
  source_ = HS_SOURCE_SERIAL;
  hs_store_save(&params_);
  io_.println(F("ok"));
}

void HsProtocol::getParameters() {
  io_.print(F("parameters,"));
  io_.print((const __FlashStringHelper *)hs_ruleset_name_P(params_.ruleset));
  uint8_t n = hs_ruleset_size(params_.ruleset);
  for (uint8_t i = 0; i < n; i++) {
    io_.print(',');
    printFloat(params_.v[i]);
  }
  io_.println();
}

void HsProtocol::status() {
  io_.print(F("status,"));
  io_.print((const __FlashStringHelper *)hs_ruleset_name_P(params_.ruleset));
  io_.print(source_ == HS_SOURCE_EEPROM ? F(",eeprom,")
                                        : (source_ == HS_SOURCE_SERIAL ? F(",serial,") : F(",default,")));
  uint32_t crc = hs_params_crc(&params_);
  for (int8_t s = 28; s >= 0; s -= 4) io_.print((uint8_t)((crc >> s) & 0xF), HEX);
  io_.println();
}

/* The command table, in flash: name, the argument count checked before the
 * handler runs (kAnyArgs: the handler checks), handler. */
const HsProtocol::Command HsProtocol::kCommands[] PROGMEM = {
    {"ready", 0, &HsProtocol::cmdReady},
    {"version", 0, &HsProtocol::cmdVersion},
    {"status", 0, &HsProtocol::status},
    {"parameters", kAnyArgs, &HsProtocol::cmdParameters},
    {"defaults", 0, &HsProtocol::cmdDefaults},
    {"seed", 1, &HsProtocol::cmdSeed},
    {"travel", 1, &HsProtocol::cmdTravel},
    {"search", 0, &HsProtocol::cmdSearch},
    {"turn", 2, &HsProtocol::cmdTurn},
    {"lay", 1, &HsProtocol::cmdLay},
    {"fidelity", 1, &HsProtocol::cmdFidelity},
    {"follow", 1, &HsProtocol::cmdFollow},
    {"drive", 1, &HsProtocol::cmdDrive},
    {"align", 1, &HsProtocol::cmdAlign},
    {"motors", 3, &HsProtocol::cmdMotors},
    {"delay", 1, &HsProtocol::cmdDelay},
    {"compass", 0, &HsProtocol::cmdCompass},
    {"ultrasound", 0, &HsProtocol::cmdUltrasound},
    {"mem", 0, &HsProtocol::cmdMem},
};

void HsProtocol::run() {
  if (garbage_) {
    error(F("bad byte in line"));
    return;
  }
  split();
  if (nfields_ > kMaxFields) {
    error(F("too many fields"));
    return;
  }
  for (uint8_t i = 0; i < sizeof kCommands / sizeof kCommands[0]; i++) {
    const Command *c = &kCommands[i];
    if (!is(c->name)) continue;
    /* only what is needed comes out of flash: the stack stays small */
    int8_t args = (int8_t)pgm_read_byte(&c->args);
    Handler handler;
    memcpy_P(&handler, &c->run, sizeof handler);
    if (args == kAnyArgs || wantArgs((uint8_t)args)) (this->*handler)();
    return;
  }
  error(F("unknown command"));
}

void HsProtocol::cmdReady() { io_.println(F("ready")); }

void HsProtocol::cmdVersion() {
  io_.print(F("version,heteroswarm-iant,"));
  io_.print(HS_FORMAT_VERSION);
  io_.print(',');
  io_.print(board_);
  io_.print(',');
  io_.println(link_);
}

void HsProtocol::cmdParameters() {
  if (nfields_ == 1)
    getParameters();
  else
    setParameters();
}

void HsProtocol::cmdDefaults() {
  hs_store_erase();
  hs_store_defaults(&params_);
  source_ = HS_SOURCE_DEFAULT;
  io_.println(F("ok"));
}

void HsProtocol::cmdSeed() {
  uint64_t s;
  uint8_t st = hs_parse_u64(field_[1], flen_[1], &s);
  if (st) {
    argError(io_, 1, numReason(st));
    return; /* the stream is untouched */
  }
  hs_decision_seed(&rng_, s);
  /* echo the digits without leading zeros: that is s in decimal, and Print
   * has no 64-bit number (a 64-bit division would cost flash) */
  const char *d = field_[1];
  uint8_t n = flen_[1];
  while (n > 1 && *d == '0') {
    d++;
    n--;
  }
  io_.print(F("seed,"));
  io_.write((const uint8_t *)d, n);
  io_.println();
}

void HsProtocol::cmdTravel() {
  uint8_t inf;
  if (argInformed(1, &inf)) replyBool(F("travel"), hs_travel_giveup(&params_, &rng_, inf));
}

void HsProtocol::cmdSearch() { replyBool(F("search"), hs_search_giveup(&params_, &rng_)); }

void HsProtocol::cmdTurn() {
  uint8_t inf;
  uint32_t t;
  if (!argInformed(1, &inf) || !argU32(2, kMaxT, &t)) return;
  if (hs_turn_undefined(&params_, inf, t)) {
    error(F("argument 2: an informed iant13 walk starts at t = 1"));
    return;
  }
  hs_ff d = hs_turn_angle(&params_, &rng_, inf, t);
  char buf[HS_NUM_FORMAT_MAX + 1];
  hs_format_ff(d.hi, d.lo, buf);
  io_.print(F("turn,"));
  io_.println(buf);
}

void HsProtocol::cmdLay() {
  int8_t n;
  if (argNeighbours(1, &n)) replyBool(F("lay"), hs_lay_pheromone(&params_, &rng_, n));
}

void HsProtocol::cmdFidelity() {
  int8_t n;
  if (argNeighbours(1, &n)) replyBool(F("fidelity"), hs_site_fidelity(&params_, &rng_, n));
}

void HsProtocol::cmdFollow() {
  int8_t n;
  if (argNeighbours(1, &n)) replyBool(F("follow"), hs_follow_pheromone(&params_, &rng_, n));
}

void HsProtocol::cmdDrive() {
  float cm;
  if (!argFloat(1, &cm)) return;
  if (!(cm >= 0.0f && cm <= 10000.0f)) {
    argError(io_, 1, F("out of range"));
    return;
  }
  if (hw_.drive(cm))
    io_.println(F("drive"));
  else
    error(F("drive blocked"));
}

void HsProtocol::cmdAlign() {
  float deg;
  if (!argFloat(1, &deg)) return;
  if (!(deg >= 0.0f && deg <= 360.0f)) {
    argError(io_, 1, F("out of range"));
    return;
  }
  if (hw_.align(deg))
    io_.println(F("align"));
  else
    error(F("align failed"));
}

void HsProtocol::cmdMotors() {
  int32_t rot, fwd;
  uint32_t ms;
  if (!argI32(1, -255, 255, &rot) || !argI32(2, -255, 255, &fwd) || !argU32(3, kMaxDelayMs, &ms)) return;
  hw_.motors((int)rot, (int)fwd);
  if (ms) {
    delay(ms);
    hw_.stop();
  }
}

void HsProtocol::cmdDelay() {
  uint32_t ms;
  if (argU32(1, kMaxDelayMs, &ms)) delay(ms);
}

void HsProtocol::cmdCompass() {
  float deg;
  if (hw_.compass(&deg)) {
    io_.print(F("compass,"));
    io_.println(deg, 2);
  } else {
    error(F("compass not responding"));
  }
}

void HsProtocol::cmdUltrasound() {
  io_.print(F("ultrasound,"));
  io_.println(hw_.ultrasound(), 2);
}

void HsProtocol::cmdMem() {
  io_.print(F("mem,"));
  io_.println(hs_ram_unused());
}
