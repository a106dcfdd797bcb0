/*
 * hs_simavr_pty: run AVR firmware in simavr with its USART0 on a pty.
 *
 * A test tool of the heteroswarm project (robots_firmware/): the host talks
 * to the simulated Arduino through the pty with pyserial, as it would talk
 * to a real board on a serial port.
 *
 * Copyright (C) 2024 the heteroswarm authors
 *
 * This program is free software: you can redistribute it and/or modify it
 * under the terms of the GNU General Public License as published by the Free
 * Software Foundation, either version 3 of the License, or (at your option)
 * any later version. It links libsimavr, which is GPL-3.0-or-later; see
 * LICENSE in this directory. The rest of heteroswarm is MIT-licensed and
 * does not link this program.
 *
 * This program is distributed in the hope that it will be useful, but
 * WITHOUT ANY WARRANTY; without even the implied warranty of MERCHANTABILITY
 * or FITNESS FOR A PARTICULAR PURPOSE. See the GNU General Public License
 * for more details. You should have received a copy of the GNU General
 * Public License along with this program. If not, see
 * <https://www.gnu.org/licenses/>.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 *
 * Usage:
 *   hs_simavr_pty --mcu atmega328p --elf fw.elf --link PATH
 *                 [--freq 16000000] [--eeprom FILE] [--pins FILE] [--rt]
 *                 [--max-seconds N]
 *
 * --link PATH     a symlink to the pty slave is made at PATH (also printed
 *                 on stdout as "pty <slave>" once the AVR runs).
 * --eeprom FILE   EEPROM image: loaded at start if it exists, written back
 *                 (atomically) on exit and on every reset: a power cycle is
 *                 "stop the harness, start it again with the same FILE".
 * --pins FILE     log every change of an output pin level as a line
 *                 "<cycle> <port letter> <bit> <level>" (ports A to L that
 *                 the MCU has), for tests of the hardware layer.
 * --rt            keep simulated time at or behind wall time (otherwise it
 *                 runs as fast as the host allows, except while the AVR sleeps
 *                 with nothing to do, when the harness waits for input).
 * --max-seconds N exit after N seconds of wall time (a safety net).
 *
 * Signals: SIGUSR1 resets the AVR (a warm reset: EEPROM kept, like the reset
 * button); SIGTERM/SIGINT save the EEPROM and exit 0. The harness also exits
 * when its parent dies. Exit status 1: bad arguments or setup; 2: the AVR
 * crashed.
 *
 * Written for this project against simavr's public API (sim_avr.h,
 * avr_uart.h, avr_eeprom.h); the UART flow control follows the XON/XOFF
 * convention documented in avr_uart.h.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "avr_eeprom.h"
#include "avr_ioport.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_time.h"

#define QSIZE 65536

typedef struct {
  uint8_t buf[QSIZE];
  size_t head, tail; /* bytes in [head, tail) modulo QSIZE */
} queue_t;

static size_t q_len(const queue_t *q) { return (q->tail - q->head) & (QSIZE - 1); }
static int q_put(queue_t *q, uint8_t b) {
  if (q_len(q) == QSIZE - 1) return 0;
  q->buf[q->tail] = b;
  q->tail = (q->tail + 1) & (QSIZE - 1);
  return 1;
}
static uint8_t q_get(queue_t *q) {
  uint8_t b = q->buf[q->head];
  q->head = (q->head + 1) & (QSIZE - 1);
  return b;
}

static avr_t *avr;
static int master = -1, slave = -1;
static queue_t to_avr, from_avr;
static int xon;
static avr_irq_t *uart_in;
static const char *eeprom_path;
static const char *link_path;
static volatile sig_atomic_t want_reset, want_exit;
static int realtime;
static avr_cycle_count_t last_activity; /* cycle of the last byte read, fed or sent */
static struct timespec t_start;
static FILE *pins_log;
static avr_cycle_count_t last_service; /* cycle of the last service() */
static int service_now;                /* set by on_sleep: service after this step */
/* Service the pty every 100 us of simulated time (a byte at 57600 baud takes
 * 174 us): often enough for the link, rarely enough that the syscalls do not
 * dominate while the AVR sleeps in short steps. */
#define SERVICE_CYCLES 1600

static void on_signal(int sig) {
  if (sig == SIGUSR1)
    want_reset = 1;
  else
    want_exit = 1;
}

static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  q_put(&from_avr, (uint8_t)value); /* dropped only if 64 KiB go unread */
  last_activity = avr->cycle;
}

static void uart_xon_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  xon = 1;
}

static void uart_xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  xon = 0;
}

static void pin_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  uintptr_t id = (uintptr_t)param; /* port letter << 8 | bit */
  (void)irq;
  fprintf(pins_log, "%llu %c %u %u\n", (unsigned long long)avr->cycle, (char)(id >> 8),
          (unsigned)(id & 0xFF), (unsigned)(value & 1));
}

static void trace_pins(void) {
  for (char port = 'A'; port <= 'L'; port++) {
    for (unsigned bit = 0; bit < 8; bit++) {
      avr_irq_t *irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), (int)bit);
      if (irq) avr_irq_register_notify(irq, pin_hook, (void *)(uintptr_t)((port << 8) | bit));
    }
  }
}

static double wall_seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)(t.tv_sec - t_start.tv_sec) + (t.tv_nsec - t_start.tv_nsec) / 1e9;
}

static void eeprom_io(int save) {
  if (!eeprom_path) return;
  avr_eeprom_desc_t d = {.ee = NULL, .offset = 0, .size = (uint16_t)(avr->e2end + 1)};
  if (save) {
    /* simavr 1.6 returns -1 here even on success; the pointer is what counts */
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
    if (!d.ee) {
      fprintf(stderr, "hs_simavr_pty: cannot read the EEPROM\n");
      return;
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp%d", eeprom_path, (int)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) return;
    size_t n = fwrite(d.ee, 1, d.size, f);
    if (fclose(f) == 0 && n == d.size)
      rename(tmp, eeprom_path);
    else
      unlink(tmp);
  } else {
    FILE *f = fopen(eeprom_path, "rb");
    if (!f) return; /* no image yet: the simulator's erased EEPROM */
    static uint8_t img[65536];
    size_t n = fread(img, 1, d.size, f);
    fclose(f);
    if (n == 0) return;
    d.ee = img;
    d.size = (uint16_t)n;
    avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d);
  }
}

/* Move bytes between the pty and the queues; feed the UART while it has room. */
static void service(void) {
  uint8_t buf[512];
  last_service = avr->cycle;
  for (;;) {
    ssize_t r = read(master, buf, sizeof buf);
    if (r <= 0) break;
    for (ssize_t i = 0; i < r; i++) q_put(&to_avr, buf[i]);
    last_activity = avr->cycle;
  }
  if (xon && q_len(&to_avr)) last_activity = avr->cycle; /* the UART is busy from here */
  while (xon && q_len(&to_avr)) avr_raise_irq(uart_in, q_get(&to_avr));
  while (q_len(&from_avr)) {
    size_t n = 0;
    while (n < sizeof buf && q_len(&from_avr)) buf[n++] = q_get(&from_avr);
    ssize_t w = write(master, buf, n);
    if (w < (ssize_t)n) { /* pty full: put the rest back in front */
      size_t done = w > 0 ? (size_t)w : 0;
      for (size_t i = n; i > done; i--) {
        from_avr.head = (from_avr.head - 1) & (QSIZE - 1);
        from_avr.buf[from_avr.head] = buf[i - 1];
      }
      break;
    }
  }
}

/* Called by simavr while the AVR sleeps for how_long cycles (simulated time
 * moves on by that much whatever we do here). With --rt, wait that long in
 * wall time. Otherwise, when the link has been quiet for 20 ms of simulated
 * time and nothing is queued, the firmware is idle waiting for a command:
 * wait for input for up to 5 ms of wall time, so an idle firmware costs
 * almost no CPU; simulated time then runs slower than wall time while
 * nothing happens, which the firmware cannot tell. */
static void on_sleep(avr_t *a, avr_cycle_count_t how_long) {
  uint64_t usec = avr_cycles_to_usec(a, how_long);
  int quiet = a->cycle - last_activity > avr_usec_to_cycles(a, 20000) && !q_len(&to_avr) &&
              !q_len(&from_avr);
  if (!want_exit && !want_reset && (realtime || quiet)) {
    if (!realtime) usec = 5000;
    struct pollfd p = {.fd = master, .events = POLLIN};
    struct timespec ts = {(time_t)(usec / 1000000), (long)(usec % 1000000) * 1000};
    ppoll(&p, 1, &ts, NULL);
    service_now = 1; /* input that woke us goes in as soon as this sleep ends */
  } else if (a->cycle - last_service >= SERVICE_CYCLES) {
    service_now = 1;
  }
  /* Not service() here: simavr adds how_long to the clock after this returns,
   * so a byte fed now would be due at once with the next few, faster than
   * any UART, and overrun the firmware's receive buffer. */
}

static void usage(void) {
  fprintf(stderr,
          "usage: hs_simavr_pty --mcu MCU --elf FILE --link PATH [--freq HZ] [--eeprom FILE] "
          "[--pins FILE] [--rt] [--max-seconds N]\n");
  exit(1);
}

int main(int argc, char **argv) {
  const char *mcu = NULL, *elf = NULL, *pins_path = NULL;
  unsigned long freq = 16000000UL;
  double max_seconds = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--mcu") && i + 1 < argc)
      mcu = argv[++i];
    else if (!strcmp(argv[i], "--elf") && i + 1 < argc)
      elf = argv[++i];
    else if (!strcmp(argv[i], "--link") && i + 1 < argc)
      link_path = argv[++i];
    else if (!strcmp(argv[i], "--freq") && i + 1 < argc)
      freq = strtoul(argv[++i], NULL, 10);
    else if (!strcmp(argv[i], "--eeprom") && i + 1 < argc)
      eeprom_path = argv[++i];
    else if (!strcmp(argv[i], "--pins") && i + 1 < argc)
      pins_path = argv[++i];
    else if (!strcmp(argv[i], "--max-seconds") && i + 1 < argc)
      max_seconds = atof(argv[++i]);
    else if (!strcmp(argv[i], "--rt"))
      realtime = 1;
    else
      usage();
  }
  if (!mcu || !elf || !link_path) usage();
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  clock_gettime(CLOCK_MONOTONIC, &t_start);

  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(elf, &fw) != 0) {
    fprintf(stderr, "hs_simavr_pty: cannot read %s\n", elf);
    return 1;
  }
  snprintf(fw.mmcu, sizeof fw.mmcu, "%s", mcu);
  fw.frequency = (uint32_t)freq;
  avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) {
    fprintf(stderr, "hs_simavr_pty: unknown MCU %s\n", mcu);
    return 1;
  }
  avr_init(avr);
  avr->log = LOG_ERROR;
  avr_load_firmware(avr, &fw);
  avr->sleep = on_sleep;
  eeprom_io(0);
  if (pins_path) {
    pins_log = fopen(pins_path, "w");
    if (!pins_log) {
      fprintf(stderr, "hs_simavr_pty: cannot write %s\n", pins_path);
      return 1;
    }
    setvbuf(pins_log, NULL, _IOLBF, 0);
    trace_pins();
  }

  char slave_name[256];
  if (openpty(&master, &slave, slave_name, NULL, NULL) < 0) {
    perror("hs_simavr_pty: openpty");
    return 1;
  }
  struct termios tio;
  /* raw on the slave side, or its line discipline would echo our output back */
  tcgetattr(slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  /* slave stays open here too, so the master never sees EIO between clients */

  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_t *out = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT);
  avr_irq_t *on = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON);
  avr_irq_t *off = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF);
  if (!uart_in || !out || !on || !off) {
    fprintf(stderr, "hs_simavr_pty: %s has no UART0\n", mcu);
    return 1;
  }
  avr_irq_register_notify(out, uart_out_hook, NULL);
  avr_irq_register_notify(on, uart_xon_hook, NULL);
  avr_irq_register_notify(off, uart_xoff_hook, NULL);

  unlink(link_path);
  if (symlink(slave_name, link_path) != 0) {
    fprintf(stderr, "hs_simavr_pty: cannot link %s: %s\n", link_path, strerror(errno));
    return 1;
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGUSR1, &sa, NULL);
  signal(SIGPIPE, SIG_IGN);
  printf("pty %s\n", slave_name);
  fflush(stdout);

  int status = 0;
  for (unsigned long i = 0;; i++) {
    int st = avr_run(avr);
    if (st == cpu_Done) break;
    if (st == cpu_Crashed) {
      fprintf(stderr, "hs_simavr_pty: the AVR crashed at pc 0x%x\n", (unsigned)avr->pc);
      status = 2;
      break;
    }
    if (service_now || ((i & 255) == 0 && avr->cycle - last_service >= SERVICE_CYCLES)) {
      service_now = 0;
      service();
    }
    if ((i & 4095) == 0) {
      if (want_reset) {
        want_reset = 0;
        eeprom_io(1);
        avr_reset(avr);
        xon = 0;
      }
      if (want_exit) break;
      if ((i & 0xFFFF) == 0 && max_seconds > 0 && wall_seconds() > max_seconds) {
        fprintf(stderr, "hs_simavr_pty: --max-seconds reached\n");
        break;
      }
      if (realtime) {
        double ahead = (double)avr->cycle / freq - wall_seconds();
        if (ahead > 0.001) {
          struct timespec z = {(time_t)ahead, (long)((ahead - (time_t)ahead) * 1e9)};
          nanosleep(&z, NULL);
        }
      }
    }
  }
  service();
  eeprom_io(1);
  if (pins_log) fclose(pins_log);
  unlink(link_path);
  return status;
}
