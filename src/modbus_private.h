/* Inside struct hc_modbus (src/modbus.c): not part of the API, shown here so the bench
 * and tests can name the layout's costs. One mutex guards every queue and counter; the bus
 * threads hold it only to take a request or hand back a result, never across I/O. */
#ifndef HC_MODBUS_PRIVATE_H
#define HC_MODBUS_PRIVATE_H

#include <pthread.h>
#include <time.h>

#include <modbus/modbus.h>

#include "hc_modbus.h"

struct hc_modbus_bus {
	struct hc_modbus *owner;
	int index;
	struct hc_modbus_bus_cfg cfg; /* copied at create time */
	pthread_t thread;
	int started;
	pthread_cond_t cond; /* a request arrived, or stop */
	struct hc_modbus_request queue[HC_MODBUS_QUEUE_DEPTH];
	int head, count;
	/* the rest is the bus thread's own, except stats (under owner->lock) */
	modbus_t *ctx;
	int connected;
	int backoff_ms;
	struct timespec next_connect; /* CLOCK_MONOTONIC: no connect attempt before this */
	char endpoint[300];	      /* "tcp 10.0.0.5:502" or "rtu /dev/ttyUSB0" for messages */
	struct hc_modbus_bus_stats stats;
};

struct hc_modbus {
	struct hc_sensors_cfg cfg;
	int efd; /* eventfd: nonzero while done_count > 0 */
	pthread_mutex_t lock;
	int stop;
	struct hc_modbus_result *done; /* completion ring */
	int done_head, done_count, done_cap;
	int outstanding; /* submitted, result not yet taken; <= done_cap so the ring never fills */
	/* each sensor's sample transactions named for messages, once at create time: a reading
	 * formats nothing unless it fails */
	char what_regs[HC_SENSOR_MAX][64], what_in_range[HC_SENSOR_MAX][48];
	struct hc_modbus_bus bus[HC_MODBUS_BUS_MAX];
};

#endif
