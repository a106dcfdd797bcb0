/* hs_protocol: the line protocol of the heteroswarm iAnt firmware over any
 * Arduino Stream (the README, section "The serial protocol", has the command table).
 * One command per line (ended by \n, \r or \r\n); every non-empty line gets
 * exactly one reply line (println, so \r\n), except motors and delay, which
 * answer nothing, as on the 2015 robot.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_PROTOCOL_H
#define HS_PROTOCOL_H

#include <Arduino.h>

#include "hs_decisions.h"
#include "hs_generated_schema.h"
#include "hs_hardware.h"
#include "hs_rng.h"

class HsProtocol {
 public:
  HsProtocol(Stream &io, HsHardware &hw, const char *board, const char *link)
      : io_(io), hw_(hw), board_(board), link_(link) {}
  /* Load the parameters (EEPROM or defaults), seed 0, announce "ready". */
  void begin();
  /* Read what has arrived and run each complete line; then, with nothing
   * left to read, sleep (idle mode) until the next interrupt. */
  void poll();

 private:
  static const uint8_t kMaxFields = 16;
  Stream &io_;
  HsHardware &hw_;
  const char *board_;
  const char *link_;
  char line_[HS_MAX_LINE + 1];
  uint16_t len_ = 0;
  bool overflow_ = false;
  bool garbage_ = false;
  uint8_t nfields_ = 0;   /* fields in the line, counted past kMaxFields */
  const char *field_[kMaxFields];
  uint8_t flen_[kMaxFields];
  hs_params_t params_;
  uint8_t source_ = 0;
  hs_pcg32_t rng_;

  /* One command: its name, the argument count wantArgs checks before the
   * handler runs (kAnyArgs: the handler checks), and the handler. */
  static const int8_t kAnyArgs = -1;
  typedef void (HsProtocol::*Handler)();
  struct Command {
    char name[11]; /* the longest names, "parameters", "ultrasound", fit */
    int8_t args;
    Handler run;
  };
  static const Command kCommands[];

  void run();
  void split();
  bool is(const char *name_P) const;
  bool wantArgs(uint8_t n);
  void error(const __FlashStringHelper *reason);
  void replyBool(const __FlashStringHelper *name, uint8_t v);
  void printFloat(float f);
  bool argInformed(uint8_t i, uint8_t *out);
  bool argNeighbours(uint8_t i, int8_t *out);
  bool argFloat(uint8_t i, float *out);
  bool argU32(uint8_t i, uint32_t max, uint32_t *out);
  bool argI32(uint8_t i, int32_t min, int32_t max, int32_t *out);
  void setParameters();
  void getParameters();
  void status();
  void cmdReady();
  void cmdVersion();
  void cmdParameters();
  void cmdDefaults();
  void cmdSeed();
  void cmdTravel();
  void cmdSearch();
  void cmdTurn();
  void cmdLay();
  void cmdFidelity();
  void cmdFollow();
  void cmdDrive();
  void cmdAlign();
  void cmdMotors();
  void cmdDelay();
  void cmdCompass();
  void cmdUltrasound();
  void cmdMem();
};

#endif /* HS_PROTOCOL_H */
