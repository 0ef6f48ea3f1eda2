/* A simulated displacement sensor: a real libmodbus server (TCP or RTU) that answers like the
 * configured [sensor NAME] does, so a client sees the same registers, coil and discrete input
 * as on the real device. The reading comes from a callback (the simulated cell computes where
 * the head is). Faults can be injected at chosen register addresses, in the manner of
 * libmodbus's tests/unit-test.h.in: replies delayed beyond the timeout, exception responses,
 * the connection closed, no reply at all, a reading out of the stroke, the in-range input
 * cleared, a probe that never reaches the position the coil asks.
 *
 * The server runs on its own thread. Its register map spans address 0 up to the highest
 * address it serves; other addresses get "illegal data address" from libmodbus. The
 * measuring register is refreshed from the callback on every request that reads it. */
#ifndef HC_SENSOR_SERVER_H
#define HC_SENSOR_SERVER_H

#include <headcal/hc_error.h>
#include <headcal/hc_sensor.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_SENSOR_SERVER_FAULTS_MAX 16

/* The sensor reading in metres, as hc_sensor_decode() will give it (.m); NaN means "no
 * target": the in-range input reads 0 and the register carries the type's largest value
 * (NaN for float32). Called on the server thread. */
typedef double (*hc_sensor_server_read_fn)(void *user);
/* The probe-extend coil was written (extended = 0 or 1). Called on the server thread. */
typedef void (*hc_sensor_server_coil_fn)(void *user, int extended);

struct hc_sensor_server_cfg {
	struct hc_modbus_bus_cfg bus; /* tcp: host to bind and port (0: any free port); rtu:
				       * device and line settings (rs485, rts are not used) */
	struct hc_sensor_cfg sensor;  /* unit id, register, address, format, stroke, coil, input */
	hc_sensor_server_read_fn read;
	hc_sensor_server_coil_fn on_coil; /* may be NULL */
	void *user;
	int extra_registers; /* registers (of the sensor's kind) served beyond the sensor's, so
			      * that faults can sit at addresses of their own */
	int probe_travel_ms; /* the sensor's probe_state follows the coil this long after it was
			      * written (0: at once) */
};

enum hc_sensor_server_fault_kind {
	HC_SRV_FAULT_DELAY = 0,		/* reply after param ms (beyond the client's timeout) */
	HC_SRV_FAULT_EXCEPTION = 1,	/* reply with Modbus exception code param */
	HC_SRV_FAULT_CLOSE = 2,		/* close the TCP connection (rtu: no reply) */
	HC_SRV_FAULT_SILENT = 3,	/* swallow the request, never reply */
	HC_SRV_FAULT_OUT_OF_STROKE = 4, /* the register reads beyond the end of the stroke */
	HC_SRV_FAULT_INVALID = 5,	/* the in-range input reads 0 (the reading stays right) */
	HC_SRV_FAULT_PROBE_STUCK = 6,	/* the probe ignores a coil write (count: how many;
					 * 0: every one): probe_state stays where it was */
};

struct hc_sensor_server_fault {
	enum hc_sensor_server_fault_kind kind;
	int address; /* triggers on a request whose range covers this address (any table); -1:
		      * the sensor's measuring register */
	int param;   /* DELAY: ms; EXCEPTION: the code */
	int count;   /* fires this many times, then is gone; 0: until cleared */
};

struct hc_sensor_server;

/* Bind (tcp) or open the port (rtu) and start serving. NULL with err set. Init only. */
struct hc_sensor_server *hc_sensor_server_create(const struct hc_sensor_server_cfg *cfg,
						 struct hc_error *err);

/* Stop the thread and close everything. Accepts NULL. Init only. */
void hc_sensor_server_destroy(struct hc_sensor_server *srv);

/* The TCP port actually bound (useful with port 0), or 0 for rtu. Any thread. */
int hc_sensor_server_port(const struct hc_sensor_server *srv);

/* Add a fault. 0, -ENOSPC when the table is full, -EINVAL for a bad kind. Any thread. */
int hc_sensor_server_add_fault(struct hc_sensor_server *srv,
			       const struct hc_sensor_server_fault *fault);

/* Remove every fault. Any thread. */
void hc_sensor_server_clear_faults(struct hc_sensor_server *srv);

/* Requests received so far (answered or not). Any thread. */
unsigned long hc_sensor_server_requests(struct hc_sensor_server *srv);

/* The probe-extend coil's state: 0 or 1. Any thread. */
int hc_sensor_server_extended(struct hc_sensor_server *srv);

/* Where the probe is as probe_state reports it: 0 or 1. Any thread. */
int hc_sensor_server_probe_state(struct hc_sensor_server *srv);

/* Parse "kind:address:param:count" (kind: delay|exception|close|silent|stroke|invalid|stuck;
 * address may be "sensor"; param and count may be left out) into f. 0 or -EINVAL. Any
 * thread. */
int hc_sensor_server_parse_fault(const char *text, struct hc_sensor_server_fault *f);

#ifdef __cplusplus
}
#endif
#endif
