/* hs_mem: how much RAM the stack has never reached since reset.
 * SPDX-License-Identifier: MIT
 */
#ifndef HS_MEM_H
#define HS_MEM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bytes above the static data that still hold the reset-time paint. */
uint16_t hs_ram_unused(void);

#ifdef __cplusplus
}
#endif

#endif /* HS_MEM_H */
