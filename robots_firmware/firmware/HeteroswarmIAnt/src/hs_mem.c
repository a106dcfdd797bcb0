/* hs_mem: paint the free RAM at reset, count what is still painted.
 * SPDX-License-Identifier: MIT
 */
#include "hs_mem.h"

#include <avr/io.h>

#define PAINT 0xC5

extern uint8_t _end;   /* end of .bss (linker) */
extern uint8_t __stack; /* top of RAM (linker) */

/* Runs in .init1, before the stack is set up: no calls, registers only. */
void hs_paint_ram(void) __attribute__((naked, used, section(".init1")));
void hs_paint_ram(void) {
  __asm__ volatile(
      "ldi r30, lo8(_end)\n\t"
      "ldi r31, hi8(_end)\n\t"
      "ldi r24, %0\n\t"
      "ldi r25, hi8(__stack)\n\t"
      "1: st Z+, r24\n\t"
      "cpi r30, lo8(__stack)\n\t"
      "cpc r31, r25\n\t"
      "brlo 1b\n\t"
      "breq 1b\n\t" ::"M"(PAINT)
      : "r24", "r25", "r30", "r31", "memory");
}

uint16_t hs_ram_unused(void) {
  const volatile uint8_t *p = &_end;
  uint16_t n = 0;
  while (p <= &__stack && *p == PAINT) {
    p++;
    n++;
  }
  return n;
}
