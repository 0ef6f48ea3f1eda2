/* Displacement sensors read over Modbus: how a sensor's registers become metres along a base
 * axis, and the per-bus and per-sensor settings read from the config ([modbus NAME] and
 * [sensor NAME] sections).
 *
 * The decoding is a pure function shared by the bus client (src/modbus.c) and the
 * simulated sensor (src/sim/sensor_server.c), so the simulated cell goes through the same code as
 * a real device. Decoding and statistics are real-time safe (no allocation, no locks, no
 * errno); the config functions are init only. */
#ifndef HC_SENSOR_H
#define HC_SENSOR_H

#include <stdint.h>
#include <stdio.h>

#include <headcal/hc_error.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_robot.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_MODBUS_BUS_MAX     8	   /* [modbus NAME] sections */
#define HC_SENSOR_MAX	      16   /* [sensor NAME] sections */
#define HC_SENSOR_SAMPLES_MAX 1000 /* readings per sample request */
#define HC_SENSOR_NAME_MAX    32

enum hc_reg_kind { HC_REG_HOLDING = 0, HC_REG_INPUT = 1 };

/* Where a probe's position is read back: a discrete input or a coil (function 2 or 1). */
enum hc_probe_state_kind { HC_PROBE_STATE_INPUT = 0, HC_PROBE_STATE_COIL = 1 };

enum hc_reg_type {
	HC_REG_INT16 = 0,
	HC_REG_UINT16 = 1,
	HC_REG_INT32 = 2,
	HC_REG_UINT32 = 3,
	HC_REG_FLOAT32 = 4,
};

/* Order of the four bytes A (most significant) .. D of a 32-bit value over two registers.
 * Modbus sends each register big-endian; devices differ in which register comes first.
 * ABCD ("big"): high word at the lower address. CDAB ("little"): low word first. BADC and
 * DCBA also swap the bytes inside each register (some gateways do). 16-bit types ignore it. */
enum hc_word_order {
	HC_ORDER_ABCD = 0,
	HC_ORDER_CDAB = 1,
	HC_ORDER_BADC = 2,
	HC_ORDER_DCBA = 3,
};

/* How one sensor's register(s) map to metres. */
struct hc_sensor_format {
	enum hc_reg_type type;
	enum hc_word_order order;
	double scale;  /* metres per count (per unit for float32); may be negative */
	double offset; /* metres added after scaling */
};

/* One decoded reading. */
struct hc_sensor_reading {
	double raw;	 /* the register value as a number (count, or the float) */
	double device_m; /* raw * scale: the device's own reading, checked against the stroke */
	double m;	 /* device_m + offset: the sensor reading, metres */
	double axis_m;	 /* direction * m: the reading along the base axis, metres */
};

/* Registers a type spans: 1 or 2. Real-time safe. */
int hc_reg_type_words(enum hc_reg_type type);

/* Registers -> raw value (no scale). NaN or infinity only for float32. Real-time safe. */
double hc_sensor_raw(const struct hc_sensor_format *fmt, const uint16_t *regs);

/* Raw value -> registers in the format's type and word order, rounding to the nearest count.
 * 0, or -ERANGE when the value does not fit the type, -EDOM when it is NaN (an integer type
 * cannot carry it). Used by the simulated sensor. Real-time safe. */
int hc_sensor_raw_encode(const struct hc_sensor_format *fmt, double raw, uint16_t *regs);

/* Metres (what hc_sensor_decode() gives as .m) -> registers: (m - offset) / scale, encoded.
 * Same returns as hc_sensor_raw_encode(). Real-time safe. */
int hc_sensor_encode(const struct hc_sensor_format *fmt, double m, uint16_t *regs);

enum hc_bus_type { HC_BUS_TCP = 0, HC_BUS_RTU = 1 };
enum hc_parity { HC_PARITY_NONE = 0, HC_PARITY_EVEN = 1, HC_PARITY_ODD = 2 };
enum hc_rts { HC_RTS_NONE = 0, HC_RTS_UP = 1, HC_RTS_DOWN = 2 }; /* libmodbus's RTS modes */

/* One [modbus NAME] section: a TCP connection or a serial line, served by one thread. */
struct hc_modbus_bus_cfg {
	char name[HC_SENSOR_NAME_MAX];
	enum hc_bus_type type;
	char host[256]; /* tcp: address or name; a server binds it */
	int port;	/* tcp: 1..65535 (a simulated server may use 0: any free port) */
	char device[256];
	int baud;
	enum hc_parity parity;
	int data_bits, stop_bits;
	int rs485;		 /* rtu: put the line in RS-485 mode (TIOCSRS485) */
	enum hc_rts rts;	 /* rtu: RTS driven by libmodbus around each send */
	int rts_delay_us;	 /* rtu: delay around RTS changes, -1: libmodbus's default */
	int response_timeout_ms; /* wait for the first byte of a reply */
	int byte_timeout_ms;	 /* wait between bytes of a reply (0: off) */
	int retries; /* extra attempts of one transaction after a timeout or I/O error */
	int reconnect_backoff_ms; /* first wait before a reconnect, doubled up to the max */
	int reconnect_backoff_max_ms;
	int line; /* config line of the section header */
};

/* One [sensor NAME] section. A probe pushed out by extend_coil may report where it is:
 *
 *   extend_coil = 0             ; the coil that extends the probe
 *   probe_state = 1             ; the bit that reads 1 while the probe is extended
 *   probe_state_kind = input    ; input: a discrete input (function 2) | coil (function 1)
 *   probe_timeout_ms = 2000     ; how long the bit may take to follow the coil
 *
 * With probe_state, an extend or a retract succeeds only when the bit has been read back
 * equal to what was asked (then extend_settle_ms is waited); otherwise it fails naming the
 * sensor, and the cycle moves nothing until a retraction is read back. */
struct hc_sensor_cfg {
	char name[HC_SENSOR_NAME_MAX];
	int bus; /* index into hc_sensors_cfg.bus[] */
	int unit_id;
	enum hc_reg_kind reg;
	int address; /* 0-based protocol (PDU) address of the first register */
	struct hc_sensor_format fmt;
	enum hc_axis axis;
	int direction;	   /* +1: reading grows with the base axis, -1: against it */
	double stroke_min; /* m: device_m at one end of travel */
	double stroke;	   /* m: travel; device_m must lie in [stroke_min, stroke_min + stroke] */
	int extend_coil;   /* coil that extends the probe, -1 when none */
	int extend_settle_ms; /* wait after switching the coil before reading */
	int probe_state;      /* bit that reads 1 while the probe is extended, -1 when none */
	enum hc_probe_state_kind probe_state_kind;
	int probe_timeout_ms;	/* the bit must follow the coil within this */
	int in_range_input;	/* discrete input that is 1 while the reading is valid, -1: none */
	int samples;		/* readings per sample request */
	double spread_limit;	/* m: a sample is refused when max - min exceeds it */
	int sample_interval_ms; /* pause between readings of one sample */
	int line;
};

/* Every bus and sensor of the config. */
struct hc_sensors_cfg {
	int n_buses;
	struct hc_modbus_bus_cfg bus[HC_MODBUS_BUS_MAX];
	int n_sensors;
	struct hc_sensor_cfg sensor[HC_SENSOR_MAX];
};

/* Decode registers into a reading. 0; -EDOM when the value is NaN or infinite (a float
 * sensor's "no reading"); -ERANGE when device_m is outside the stroke (out is still filled).
 * Real-time safe. */
int hc_sensor_decode(const struct hc_sensor_cfg *s, const uint16_t *regs,
		     struct hc_sensor_reading *out);

/* Statistics of the readings of one sample. */
struct hc_sensor_sample {
	int n;
	double mean, min, max, spread, stddev; /* m (sensor reading .m) */
	double axis_m;			       /* direction * mean */
};

/* Fill out from n readings (metres, .m). 0; -ERANGE when spread > limit (out still filled);
 * -EINVAL when n < 1. Real-time safe. */
int hc_sensor_stats(const double *m, int n, int direction, double spread_limit,
		    struct hc_sensor_sample *out);

/* Read every [modbus NAME] and [sensor NAME] section into out, claiming them. No sections is
 * fine (no sensors). 0 or a negative errno with err naming file:line. Init only. */
int hc_sensor_cfg_parse(struct hc_ini *ini, struct hc_sensors_cfg *out, struct hc_error *err);

/* Print the effective [modbus ...] and [sensor ...] sections in config syntax. Init only. */
void hc_sensor_cfg_print(FILE *out, const struct hc_sensors_cfg *cfg);

/* Index of the sensor or bus with this name, or -1. Any thread. */
int hc_sensor_cfg_find(const struct hc_sensors_cfg *cfg, const char *name);
int hc_sensor_cfg_find_bus(const struct hc_sensors_cfg *cfg, const char *name);

/* Names for messages. Any thread. */
const char *hc_reg_type_name(enum hc_reg_type type);
const char *hc_reg_kind_name(enum hc_reg_kind kind);
const char *hc_word_order_name(enum hc_word_order order);

#ifdef __cplusplus
}
#endif
#endif
