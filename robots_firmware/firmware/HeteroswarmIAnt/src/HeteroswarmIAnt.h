/* HeteroswarmIAnt: the heteroswarm firmware library for the iAnt robot.
 * Include this from the sketch (firmware/iant_heteroswarm).
 * SPDX-License-Identifier: MIT
 */
#ifndef HETEROSWARM_IANT_H
#define HETEROSWARM_IANT_H

#include "hs_decisions.h"
#include "hs_ff.h"
#include "hs_hardware.h"
#include "hs_numfmt.h"
#include "hs_protocol.h"
#include "hs_rng.h"
#include "hs_store.h"

#endif
