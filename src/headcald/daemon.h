/* headcald: the runner that executes the measurement cycle's actions against the field I/O
 * (CAN encoders through the acquisition thread, Modbus sensors, LCM), in one poll loop over a
 * fixed set of fds: the acquisition eventfd, the cycle timerfd, a periodic timerfd (live
 * state, watchdog), a signalfd, lcm_get_fileno() and the Modbus completion eventfd. LCM
 * messages are encoded into the slots of a preallocated ring and sent by a publisher thread;
 * nothing on the real-time thread touches LCM. */
#ifndef HCD_DAEMON_H
#define HCD_DAEMON_H

#include <headcal/hc_config.h>
#include <headcal/hc_error.h>

struct hc_config;
struct hcd;

/* Create the daemon from a loaded config: buses up, encoders started, LCM joined. NULL with
 * err. Init only. */
struct hcd *hcd_create(const struct hc_config *cfg, struct hc_error *err);
/* Run the poll loop until SIGTERM/SIGINT (after a safe abort). 0, or a negative errno on a
 * fatal error. */
int hcd_run(struct hcd *d);
/* Accepts NULL. */
void hcd_destroy(struct hcd *d);

#endif
