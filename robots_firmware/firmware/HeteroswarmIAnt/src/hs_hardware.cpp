/* hs_hardware: see hs_hardware.h. The control constants follow the 2015
 * iAnt firmware as described in the robots facts (section 1 and 2): PWM 255
 * to drive and 140 to rotate, the inner side slowed by 25 PWM per degree of
 * heading error with a 1 degree dead band, a 50 ms pause before each ping,
 * obstacle avoidance below 1.5 x 30 cm. The code is our own.
 * SPDX-License-Identifier: MIT
 */
#include "hs_hardware.h"

#include <Wire.h>

namespace {
const uint32_t kWireTimeoutUs = 3000;   /* a bus with no compass gives up quickly */
const uint32_t kEchoTimeoutUs = 30000;  /* beyond 300 cm round trip (17.4 ms) */
const uint16_t kCompassSettleMs = 6;    /* HMC6352 needs 6 ms after 'A' */
const uint8_t kAvoidMaxTries = 5;
const uint32_t kRotateGuardMs = 8000;   /* the most one turn may take */

float wrap180(float d) {
  while (d > 180.0f) d -= 360.0f;
  while (d <= -180.0f) d += 360.0f;
  return d;
}
}  // namespace

void HsHardware::begin() {
  pinMode(kPwmRight, OUTPUT);
  pinMode(kPwmLeft, OUTPUT);
  pinMode(kDirRight, OUTPUT);
  pinMode(kDirLeft, OUTPUT);
  pinMode(kUltrasoundTrigger, OUTPUT);
  pinMode(kUltrasoundEcho, INPUT);
  digitalWrite(kUltrasoundTrigger, LOW);
  stop();
  Wire.begin();
  Wire.setWireTimeout(kWireTimeoutUs, true);
}

void HsHardware::setSides(bool rightForward, uint8_t rightPwm, bool leftForward, uint8_t leftPwm) {
  digitalWrite(kDirRight, rightForward ? HIGH : LOW);
  digitalWrite(kDirLeft, leftForward ? HIGH : LOW);
  analogWrite(kPwmRight, rightPwm);
  analogWrite(kPwmLeft, leftPwm);
}

void HsHardware::motors(int rot, int fwd) {
  if (rot > 0)
    setSides(true, kPwmRotate, false, kPwmRotate); /* left turn: right forward */
  else if (rot < 0)
    setSides(false, kPwmRotate, true, kPwmRotate);
  else if (fwd > 0)
    setSides(true, kPwmDrive, true, kPwmDrive);
  else if (fwd < 0)
    setSides(false, kPwmDrive, false, kPwmDrive);
  else
    stop();
}

void HsHardware::stop() {
  analogWrite(kPwmRight, 0);
  analogWrite(kPwmLeft, 0);
}

bool HsHardware::compass(float *deg) {
  int raw = -1;
  for (uint8_t i = 0; i < 2; i++) { /* two readings, keep the second */
    if (i) delay(4);
    Wire.beginTransmission(kCompassAddress);
    Wire.write('A');
    if (Wire.endTransmission() != 0) return false;
    delay(kCompassSettleMs);
    if (Wire.requestFrom(kCompassAddress, (uint8_t)2) != 2) return false;
    int hi = Wire.read();
    int lo = Wire.read();
    if (hi < 0 || lo < 0) return false;
    raw = (hi << 8) | lo; /* tenths of a degree */
  }
  if (raw < 0 || raw >= 3600) return false;
  *deg = raw / 10.0f;
  return true;
}

float HsHardware::ultrasound() {
  delay(50);
  digitalWrite(kUltrasoundTrigger, HIGH);
  delayMicroseconds(10);
  digitalWrite(kUltrasoundTrigger, LOW);
  unsigned long us = pulseIn(kUltrasoundEcho, HIGH, kEchoTimeoutUs);
  if (us == 0) return kUltrasoundMaxCm; /* no echo: nothing in range */
  float cm = (us / 2.0f) / 29.0f;
  return cm > kUltrasoundMaxCm ? kUltrasoundMaxCm : cm;
}

bool HsHardware::align(float target) {
  float heading;
  for (uint8_t pass = 0; pass < 10; pass++) {
    if (!compass(&heading)) {
      stop();
      return false;
    }
    float err = wrap180(target - heading);
    if (err > -1.0f && err < 1.0f) {
      stop();
      return true;
    }
    /* compass headings grow clockwise: a positive error needs a right turn */
    motors(err > 0 ? -1 : 1, 0);
    uint32_t start = millis();
    while (millis() - start < kRotateGuardMs) {
      if (!compass(&heading)) break;
      float now = wrap180(target - heading);
      if ((now > -1.0f && now < 1.0f) || (now > 0) != (err > 0)) break;
    }
    stop();
  }
  return false;
}

bool HsHardware::drive(float cm) {
  float goal;
  bool haveCompass = compass(&goal);
  uint8_t tries = 0;
  uint32_t ms = (uint32_t)(cm / kTravelVelocity * 1000.0f);
  uint32_t start = millis();
  motors(0, 1);
  while (millis() - start < ms) {
    if (ultrasound() < 1.5f * kCollisionCm) {
      if (++tries > kAvoidMaxTries) {
        stop();
        return false;
      }
      /* turn right until clear, drive 30 cm, face the goal, restart */
      motors(-1, 0);
      uint32_t t0 = millis();
      while (ultrasound() < 1.5f * kCollisionCm && millis() - t0 < kRotateGuardMs) {
      }
      motors(0, 1);
      delay((uint32_t)(kCollisionCm / kTravelVelocity * 1000.0f));
      if (haveCompass) align(goal);
      motors(0, 1);
      start = millis();
      continue;
    }
    float heading;
    if (haveCompass && compass(&heading)) {
      float err = wrap180(goal - heading);
      if (err > 1.0f || err < -1.0f) {
        float cut = 25.0f * (err < 0 ? -err : err);
        uint8_t inner = cut >= kPwmDrive ? 0 : (uint8_t)(kPwmDrive - cut);
        /* drifted left (err > 0): slow the right side to turn back right */
        if (err > 0)
          setSides(true, inner, true, kPwmDrive);
        else
          setSides(true, kPwmDrive, true, inner);
      } else {
        setSides(true, kPwmDrive, true, kPwmDrive);
      }
    }
  }
  stop();
  return true;
}
