/* iant_heteroswarm: the heteroswarm firmware for the iAnt robot.
 *
 * The robot's link to its iPod is SoftwareSerial on D4 (RX) and D5 (TX) at
 * 57600 baud; build with -DHS_LINK_SOFTSERIAL for that (Uno only: a Mega
 * cannot receive on D4). Without it the link is the hardware Serial (USART0,
 * the USB port), which simavr's UART model covers: that is the build the
 * tests run.
 * SPDX-License-Identifier: MIT
 */
#include <Arduino.h>
#include <HeteroswarmIAnt.h>

#if defined(HS_LINK_SOFTSERIAL)
#include <SoftwareSerial.h>
static SoftwareSerial robotLink(4, 5);
#define HS_LINK robotLink
#define HS_LINK_NAME "softserial"
#else
#define HS_LINK Serial
#define HS_LINK_NAME "serial"
#endif

#if defined(__AVR_ATmega2560__)
#define HS_BOARD "mega2560"
#elif defined(__AVR_ATmega328P__)
#define HS_BOARD "uno"
#else
#define HS_BOARD "avr"
#endif

static HsHardware hardware;
static HsProtocol protocol(HS_LINK, hardware, HS_BOARD, HS_LINK_NAME);

void setup() {
  HS_LINK.begin(HS_BAUD);
  hardware.begin();
  protocol.begin();
}

void loop() { protocol.poll(); }
