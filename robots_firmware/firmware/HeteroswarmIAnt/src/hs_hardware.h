/* hs_hardware: the iAnt's motors and sensors on their real pins (robots
 * facts section 1): a SparkFun Ardumoto (PWM D3 right, D11 left; direction
 * D12 right, D13 left), an HMC6352 compass on I2C at 0x21 and an SRF05
 * ultrasound ranger (trigger D17, echo D16). Every sensor read has a timeout,
 * so the firmware answers even where the hardware is absent (as in simavr):
 * the compass then reports failure and the ranger reads its maximum range.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_HARDWARE_H
#define HS_HARDWARE_H

#include <Arduino.h>

class HsHardware {
 public:
  static const uint8_t kPwmRight = 3;
  static const uint8_t kPwmLeft = 11;
  static const uint8_t kDirRight = 12;
  static const uint8_t kDirLeft = 13;
  static const uint8_t kUltrasoundTrigger = 17;
  static const uint8_t kUltrasoundEcho = 16;
  static const uint8_t kCompassAddress = 0x21; /* 7-bit; 0x42 as an 8-bit write address */
  static const uint8_t kPwmDrive = 255;
  static const uint8_t kPwmRotate = 140;
  /* open-loop ground speed of the iAnt (cm/s) */
  static constexpr float kTravelVelocity = 16.3f;
  static constexpr float kUltrasoundMaxCm = 300.0f;
  static constexpr float kCollisionCm = 30.0f;

  void begin();
  /* Differential drive: rot > 0 turns left, rot < 0 right, else fwd > 0
   * forward, fwd < 0 backward; both 0 stop. */
  void motors(int rot, int fwd);
  void stop();
  /* Heading in degrees [0, 360); false when the compass does not answer. */
  bool compass(float *deg);
  /* Range in cm, capped at kUltrasoundMaxCm (also when no echo comes). */
  float ultrasound();
  /* Timed straight drive with compass drift correction and obstacle
   * avoidance; false if it gave up avoiding an obstacle. */
  bool drive(float cm);
  /* Rotate to an absolute compass heading (tolerance 1 degree, 10 passes);
   * false without a compass or when it did not converge. */
  bool align(float deg);

 private:
  void setSides(bool rightForward, uint8_t rightPwm, bool leftForward, uint8_t leftPwm);
};

#endif /* HS_HARDWARE_H */
