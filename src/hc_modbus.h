/* The Modbus client side: one thread per configured bus (libmodbus TCP or RTU) that takes
 * requests from a queue, talks to the sensors, and hands results back through a completion
 * queue whose eventfd the daemon's poll loop watches.
 *
 *   m = hc_modbus_create(&cfg.sensors, &err);         init
 *   poll on hc_modbus_fd(m) with the loop's other fds
 *   hc_modbus_submit(m, &(struct hc_modbus_request){.sensor = i, .op = HC_MODBUS_SAMPLE});
 *   when the fd is readable: while (hc_modbus_result(m, &res) > 0) handle(&res);
 *   hc_modbus_destroy(m);                             teardown
 *
 * Requests on one bus run in order; buses run in parallel. Each transaction is retried
 * (bus retries) after a timeout or I/O error; a broken connection is reopened, waiting a
 * backoff that doubles up to its maximum while the device stays away. Every error message
 * names the sensor and the bus. Nothing here may be called from the real-time thread: submit
 * and result take a mutex. */
#ifndef HC_MODBUS_H
#define HC_MODBUS_H

#include <stdint.h>
#include <time.h>

#include <headcal/hc_error.h>
#include <headcal/hc_sensor.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_MODBUS_QUEUE_DEPTH 32 /* requests waiting per bus */

enum hc_modbus_op {
	HC_MODBUS_SAMPLE = 0,  /* read `samples` readings, check stroke, in-range and spread */
	HC_MODBUS_EXTEND = 1,  /* set the probe-extend coil, read probe_state back (when the
				* sensor has one) until it reads 1, then wait extend_settle_ms */
	HC_MODBUS_RETRACT = 2, /* clear the coil, read probe_state back until it reads 0, then
				* wait extend_settle_ms */
};

/* What went wrong, for the caller's decision (retry later, stop the cycle, ...). */
enum hc_sensor_fault {
	HC_SENSOR_OK = 0,
	HC_SENSOR_E_CONNECT,   /* cannot open the TCP connection or the serial port */
	HC_SENSOR_E_TIMEOUT,   /* no (complete) reply within the response timeout, after retries */
	HC_SENSOR_E_EXCEPTION, /* the device answered with a Modbus exception (see .exception) */
	HC_SENSOR_E_PROTOCOL,  /* bad CRC, bad data, wrong unit id or connection lost mid-reply */
	HC_SENSOR_E_INVALID,   /* the value is NaN/infinite (float "no reading") */
	HC_SENSOR_E_STROKE,    /* the reading is outside the sensor's stroke */
	HC_SENSOR_E_NOT_IN_RANGE, /* the in-range discrete input says the reading is not valid */
	HC_SENSOR_E_SPREAD,	  /* max - min of the readings exceeds spread_limit_m */
	HC_SENSOR_E_PROBE,	  /* probe_state did not follow the coil within probe_timeout_ms */
};

struct hc_modbus_request {
	int sensor; /* index into the config's sensor[] */
	enum hc_modbus_op op;
	int samples;  /* HC_MODBUS_SAMPLE: readings, 0 = the sensor's configured count */
	uint64_t tag; /* returned unchanged in the result */
};

struct hc_modbus_result {
	uint64_t tag;
	int sensor;
	enum hc_modbus_op op;
	int status; /* 0 or a negative errno (libmodbus codes included) */
	enum hc_sensor_fault fault;
	int exception;			/* Modbus exception code (1..11) when fault is EXCEPTION */
	int transactions;		/* Modbus requests sent for this, retries included */
	struct hc_sensor_sample sample; /* HC_MODBUS_SAMPLE (filled as far as readings go) */
	struct timespec t_start, t_end; /* CLOCK_MONOTONIC: when the bus took it up and finished */
	char msg[HC_ERROR_MSG_MAX];	/* status < 0: one line naming sensor, bus and cause */
};

/* Counters of one bus (any thread; a consistent snapshot under the bus lock). */
struct hc_modbus_bus_stats {
	uint64_t requests, transactions, retries, timeouts, exceptions, connects, connect_failures;
	int connected;
	int backoff_ms; /* current reconnect wait */
};

struct hc_modbus;

/* Copy cfg, open the eventfd and start one thread per bus (connections open on first use).
 * NULL with err set on failure. Init only. */
struct hc_modbus *hc_modbus_create(const struct hc_sensors_cfg *cfg, struct hc_error *err);

/* Stop the threads (a transaction in progress ends within its timeout; no retry follows),
 * close the buses. Requests not yet taken up are dropped. Accepts NULL. Init only. */
void hc_modbus_destroy(struct hc_modbus *m);

/* The completion eventfd: readable while results wait. Any thread. */
int hc_modbus_fd(const struct hc_modbus *m);

/* Queue a request for the sensor's bus. 0; -EINVAL for a bad sensor or op; -ENOTSUP for
 * EXTEND/RETRACT on a sensor without extend_coil; -EAGAIN when the bus queue is full. Any
 * thread except the real-time one. */
int hc_modbus_submit(struct hc_modbus *m, const struct hc_modbus_request *req);

/* Take one finished result. 1 when res was filled, 0 when none waits. Any thread except the
 * real-time one. */
int hc_modbus_result(struct hc_modbus *m, struct hc_modbus_result *res);

/* Block up to timeout_ms (-1: forever) for one result. 1, 0 on timeout, or a negative errno.
 * For command-line tools and tests; the daemon polls the fd instead. */
int hc_modbus_wait(struct hc_modbus *m, struct hc_modbus_result *res, int timeout_ms);

/* The configuration the object runs with. Any thread. */
const struct hc_sensors_cfg *hc_modbus_cfg(const struct hc_modbus *m);

/* Counters of bus index bus. 0 or -EINVAL. Any thread. */
int hc_modbus_bus_stats(struct hc_modbus *m, int bus, struct hc_modbus_bus_stats *out);

/* Our name for a Modbus exception code: "illegal data address" for 2, ...; "unknown
 * exception" outside 1..11. Any thread. */
const char *hc_modbus_exception_name(int code);

/* The Modbus exception code carried by a libmodbus errno (EMBXILADD -> 2), or 0. */
int hc_modbus_errno_exception(int errnum);

const char *hc_sensor_fault_name(enum hc_sensor_fault fault);
const char *hc_modbus_op_name(enum hc_modbus_op op);

#ifdef __cplusplus
}
#endif
#endif
