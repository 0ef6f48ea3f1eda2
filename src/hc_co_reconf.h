/* The CANopen reconfiguration thread: configures again the encoders that rebooted after
 * start-up. A node that loses power comes back with its makers' defaults (heartbeat off or
 * slow, the TPDO on an event timer); the acquisition thread sees its boot-up and marks it
 * (hc_canopen_reconf_pending, hc_canopen.h) but does no SDO itself. This thread, not real-time,
 * runs start-up's transfers for it on a CAN endpoint and a master of its own
 * (hc_canopen_reconfigure), in pre-operational, then starts it; a node that does not take the
 * configuration, or that is another device than at start-up (1018h), is tried again every
 * HC_CO_RECONF_RETRY_MS. It does not log: each attempt's
 * outcome is queued for the caller's event loop (hc_co_reconf_fd, hc_co_reconf_result). */
#ifndef HC_CO_RECONF_H
#define HC_CO_RECONF_H

#include <stdint.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_can_cfg.h>
#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_CO_RECONF_RETRY_MS 1000 /* a failed attempt is repeated after this */

struct hc_co_reconf_result {
	int encoder;		    /* index in the [can] config and the master */
	uint32_t boot;		    /* which boot-up after start-up it answered (1, 2, ...) */
	int rc;			    /* 0: configured and started; else negative errno */
	int64_t took_ns;	    /* from the attempt's start to its end */
	char msg[HC_ERROR_MSG_MAX]; /* rc < 0: what failed, as start-up says it */
	struct hc_co_identity id;   /* what the node says it is now (rc == 0) */
};

struct hc_co_reconf;

/* For the encoders of cfg that the master configures (configure = yes) and that the
 * acquisition master rt watches: opens its own endpoint (o: the acquisition's options) with
 * filters for their SDO answers. NULL on error (err says why); NULL with err->code 0 when no
 * encoder is configured by the master (nothing to do). Init only. */
struct hc_co_reconf *hc_co_reconf_create(const struct hc_can_cfg *cfg, const struct hc_can_opts *o,
					 struct hc_canopen *rt, struct hc_error *err);
/* Start the thread. 0 or negative errno. Init only. */
int hc_co_reconf_start(struct hc_co_reconf *r, struct hc_error *err);
/* Stop the thread and wait for it: the attempt in progress gives up at its next SDO wait (its
 * cancel fd is polled beside the CAN fd), so this returns within milliseconds. Any thread but
 * its own. */
void hc_co_reconf_stop(struct hc_co_reconf *r);
/* Accepts NULL; stops first. */
void hc_co_reconf_destroy(struct hc_co_reconf *r);

/* An eventfd readable while outcomes wait (hc_co_reconf_result empties it). Any thread. */
int hc_co_reconf_fd(const struct hc_co_reconf *r);
/* The oldest waiting outcome: 1 with *out filled, 0 when none. Outcomes beyond the queue's 16
 * are dropped, the oldest first. Any thread. */
int hc_co_reconf_result(struct hc_co_reconf *r, struct hc_co_reconf_result *out);

#ifdef __cplusplus
}
#endif
#endif
