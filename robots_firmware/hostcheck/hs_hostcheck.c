/* hs_hostcheck: the firmware's portable C parts (hs_numfmt, hs_ff, hs_rng,
 * hs_decisions) built for the host, driven line by line from stdin, so the
 * tests can compare them with Python on many more values than a simulated
 * AVR could run. Floats travel as 8 hex digits of their IEEE-754 bits.
 * The host must do IEEE float32 + - * / sqrt with round-to-nearest and no
 * fused multiply-add (built with -ffp-contract=off), as the AVR does.
 *
 * Commands (one per line) and replies:
 *   fmt H            -> text         hs_format_f32
 *   fmtff H L        -> text         hs_format_ff
 *   parse TEXT       -> status H     hs_parse_f32 (status 0 = ok)
 *   crc BYTESHEX     -> 8 hex digits hs_crc32_update(0, ...)
 *   exp H L | log H L | sqrt H L | div H L H2 L2 -> H L
 *   cos J            -> H L          hs_ff_quarter_cos
 *   const I          -> H L          constant I (0 pi, 1 4pi, 2 pi/2, 3 ln2/32, 4+n 1/n!
 *                                    for n = 0..17, 22+m 2^(m/32) for m = 0..31)
 *   params ID H...   -> ok           the active parameter set
 *   u64 TEXT         -> status N     hs_parse_u64 (N = 0 unless status 0)
 *   seed TEXT        -> ok, or error status (hs_parse_u64, as the firmware's seed,<n>)
 *   normal           -> H L          hs_normal
 *   travel I | search | turn I T | lay N | fidelity N | follow N -> 0/1 or H L
 * SPDX-License-Identifier: MIT
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hs_decisions.h"
#include "hs_ff.h"
#include "hs_numfmt.h"
#include "hs_rng.h"

hs_ff hs_ff_constant(uint8_t i);

static float from_hex(const char *s) {
  uint32_t b = (uint32_t)strtoul(s, NULL, 16);
  float f;
  memcpy(&f, &b, 4);
  return f;
}

static void put_hex(float f) {
  uint32_t b;
  memcpy(&b, &f, 4);
  printf("%08x", (unsigned)b);
}

static void put_ff(hs_ff v) {
  put_hex(v.hi);
  putchar(' ');
  put_hex(v.lo);
  putchar('\n');
}

int main(void) {
  char line[1024];
  hs_params_t P;
  hs_pcg32_t rng;
  memset(&P, 0, sizeof P);
  hs_decision_seed(&rng, 0);
  while (fgets(line, sizeof line, stdin)) {
    char *nl = strchr(line, '\n');
    if (nl) *nl = 0;
    char *arg[20];
    int n = 0;
    for (char *t = strtok(line, " "); t && n < 20; t = strtok(NULL, " ")) arg[n++] = t;
    if (n == 0) continue;
    char buf[64];
    if (!strcmp(arg[0], "fmt")) {
      hs_format_f32(from_hex(arg[1]), buf);
      puts(buf);
    } else if (!strcmp(arg[0], "fmtff")) {
      hs_format_ff(from_hex(arg[1]), from_hex(arg[2]), buf);
      puts(buf);
    } else if (!strcmp(arg[0], "parse")) {
      float f = 0;
      const char *txt = n > 1 ? arg[1] : "";
      uint8_t st = hs_parse_f32(txt, (uint8_t)strlen(txt), &f);
      printf("%u ", st);
      put_hex(f);
      putchar('\n');
    } else if (!strcmp(arg[0], "u64")) {
      uint64_t v = 0;
      const char *txt = n > 1 ? arg[1] : "";
      uint8_t st = hs_parse_u64(txt, (uint8_t)strlen(txt), &v);
      printf("%u %llu\n", st, (unsigned long long)v);
    } else if (!strcmp(arg[0], "crc")) {
      uint8_t bytes[512];
      const char *hexs = n > 1 ? arg[1] : "";
      size_t len = strlen(hexs) / 2;
      for (size_t i = 0; i < len && i < sizeof bytes; i++) {
        char h[3] = {hexs[2 * i], hexs[2 * i + 1], 0};
        bytes[i] = (uint8_t)strtoul(h, NULL, 16);
      }
      printf("%08lx\n", (unsigned long)hs_crc32_update(0, bytes, (uint16_t)len));
    } else if (!strcmp(arg[0], "exp") || !strcmp(arg[0], "log") || !strcmp(arg[0], "sqrt")) {
      hs_ff a = {from_hex(arg[1]), from_hex(arg[2])};
      put_ff(arg[0][0] == 'e' ? hs_ff_exp(a) : arg[0][0] == 'l' ? hs_ff_log(a) : hs_ff_sqrt(a));
    } else if (!strcmp(arg[0], "div")) {
      hs_ff a = {from_hex(arg[1]), from_hex(arg[2])}, b = {from_hex(arg[3]), from_hex(arg[4])};
      put_ff(hs_ff_div(a, b));
    } else if (!strcmp(arg[0], "cos")) {
      put_ff(hs_ff_quarter_cos((uint32_t)strtoul(arg[1], NULL, 10)));
    } else if (!strcmp(arg[0], "const")) {
      put_ff(hs_ff_constant((uint8_t)atoi(arg[1])));
    } else if (!strcmp(arg[0], "params")) {
      memset(&P, 0, sizeof P);
      P.ruleset = (uint8_t)atoi(arg[1]);
      for (int i = 2; i < n && i - 2 < HS_MAX_PARAMS; i++) P.v[i - 2] = from_hex(arg[i]);
      puts("ok");
    } else if (!strcmp(arg[0], "seed")) {
      uint64_t v = 0;
      const char *txt = n > 1 ? arg[1] : "";
      uint8_t st = hs_parse_u64(txt, (uint8_t)strlen(txt), &v);
      if (st) {
        printf("error %u\n", st);
      } else {
        hs_decision_seed(&rng, v);
        puts("ok");
      }
    } else if (!strcmp(arg[0], "normal")) {
      put_ff(hs_normal(&rng));
    } else if (!strcmp(arg[0], "travel")) {
      printf("%u\n", hs_travel_giveup(&P, &rng, (uint8_t)atoi(arg[1])));
    } else if (!strcmp(arg[0], "search")) {
      printf("%u\n", hs_search_giveup(&P, &rng));
    } else if (!strcmp(arg[0], "turn")) {
      put_ff(hs_turn_angle(&P, &rng, (uint8_t)atoi(arg[1]), (uint32_t)strtoul(arg[2], NULL, 10)));
    } else if (!strcmp(arg[0], "lay")) {
      printf("%u\n", hs_lay_pheromone(&P, &rng, (int8_t)atoi(arg[1])));
    } else if (!strcmp(arg[0], "fidelity")) {
      printf("%u\n", hs_site_fidelity(&P, &rng, (int8_t)atoi(arg[1])));
    } else if (!strcmp(arg[0], "follow")) {
      printf("%u\n", hs_follow_pheromone(&P, &rng, (int8_t)atoi(arg[1])));
    } else {
      puts("?");
    }
    fflush(stdout);
  }
  return 0;
}
