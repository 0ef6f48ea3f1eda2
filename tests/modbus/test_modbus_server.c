/* The simulated sensor (hc_sensor_server) as a real Modbus server, read by a bare libmodbus
 * client, by mbpoll and by our own client (hc_modbus); and our client's retries, reconnect
 * backoff and fault reports driven by the faults the server injects. */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <modbus/modbus.h>

#include "hc_modbus.h"
#include "hc_sensor_server.h"

#include "peer.h"

static _Atomic double position = 0.001666; /* what the simulated head presses the probe to */
static atomic_int coil_calls, coil_last;

static double read_position(void *user)
{
	(void)user;
	return atomic_load(&position);
}

static void coil_changed(void *user, int extended)
{
	(void)user;
	atomic_fetch_add(&coil_calls, 1);
	atomic_store(&coil_last, extended);
}

static const char *sensor_text =
    "[sensor gx]\nbus = gw\naddress = 100\ntype = int32\nword_order = CDAB\nscale = 1e-6\n"
    "offset_m = -0.005\naxis = x\nstroke_m = 0.01\nextend_coil = 3\nin_range_input = 4\n%s\n";

/* A config with bus gw (tcp on port, with extra bus keys) and sensor gx (extra keys). */
static void make_cfg(struct hc_sensors_cfg *cfg, int port, const char *bus_extra,
		     const char *sensor_extra)
{
	char text[2048], s[1024];
	struct hc_error err;

	snprintf(s, sizeof(s), sensor_text, sensor_extra);
	snprintf(text, sizeof(text), "[modbus gw]\ntype = tcp\nhost = 127.0.0.1\nport = %d\n%s\n%s",
		 port ? port : 1, bus_extra, s);
	ck_assert_msg(cfg_from_text(text, cfg, &err) == 0, "%s", err.msg);
}

/* Serve the config's first sensor; port 0 binds any free port. */
static struct hc_sensor_server *serve(const struct hc_sensors_cfg *cfg, int port)
{
	struct hc_sensor_server_cfg sc = {.bus = cfg->bus[0],
					  .sensor = cfg->sensor[0],
					  .read = read_position,
					  .on_coil = coil_changed,
					  .extra_registers = 10,
					  .probe_travel_ms = 60};
	struct hc_error err;
	struct hc_sensor_server *srv;

	hc_error_clear(&err);
	sc.bus.port = port;
	srv = hc_sensor_server_create(&sc, &err);
	ck_assert_msg(srv != NULL, "%s", err.msg);
	return srv;
}

/* Server on a free port, and a client configured for it. */
static struct hc_modbus *pair(struct hc_sensor_server **srv, struct hc_sensors_cfg *cfg,
			      const char *bus_extra, const char *sensor_extra)
{
	struct hc_error err;
	struct hc_modbus *m;

	atomic_store(&position, 0.001666); /* tests may also run in one process (CK_FORK=no) */
	make_cfg(cfg, 0, bus_extra, sensor_extra);
	*srv = serve(cfg, 0);
	make_cfg(cfg, hc_sensor_server_port(*srv), bus_extra, sensor_extra);
	hc_error_clear(&err);
	m = hc_modbus_create(cfg, &err);
	ck_assert_msg(m != NULL, "%s", err.msg);
	return m;
}

static void add_fault(struct hc_sensor_server *srv, const char *text)
{
	struct hc_sensor_server_fault f;

	ck_assert_msg(hc_sensor_server_parse_fault(text, &f) == 0, "%s", text);
	ck_assert_int_eq(hc_sensor_server_add_fault(srv, &f), 0);
}

START_TEST(every_type_and_order_round_trips)
{
	static const char *const types[] = {"int16", "uint16", "int32", "uint32", "float32"};
	static const char *const orders[] = {"ABCD", "CDAB", "BADC", "DCBA"};
	/* scale -1 um and offset 1 mm: +5321.7 and -5321.7 counts */
	static const double pos[] = {-0.0043217, 0.0063217};
	int t, o, k;

	for (t = 0; t < 5; t++)
		for (o = 0; o < (t < 2 ? 1 : 4); o++) {
			struct hc_sensors_cfg cfg;
			struct hc_sensor_server *srv;
			struct hc_modbus_result r;
			struct hc_modbus *m;
			struct hc_error err;
			char extra[256];

			snprintf(extra, sizeof(extra),
				 "[sensor gy]\nbus = gw\naddress = 7\ntype = %s\n%s%s\nscale = "
				 "-1e-6\noffset_m = 0.001\naxis = y\ndirection = -1\nstroke_m = "
				 "0.02\nstroke_min_m = -0.01\n",
				 types[t], t < 2 ? "" : "word_order = ", t < 2 ? "" : orders[o]);
			make_cfg(&cfg, 0, "", extra);
			cfg.sensor[0] = cfg.sensor[1]; /* serve and read gy alone */
			cfg.n_sensors = 1;
			srv = serve(&cfg, 0);
			cfg.bus[0].port = hc_sensor_server_port(srv);
			m = hc_modbus_create(&cfg, &err);
			ck_assert_ptr_nonnull(m);
			for (k = 0; k < 2; k++) {
				int unsigned_type = t == 1 || t == 3;
				/* integer types carry whole counts: within half a count */
				double tol = t == 4 ? 1e-9 : 0.5e-6;
				double want = k == 1 && unsigned_type ? 0.001 /* saturated at 0 */
								      : pos[k];

				atomic_store(&position, pos[k]);
				ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
				ck_assert_msg(r.status == 0, "%s %s: %s", types[t], orders[o],
					      r.msg);
				ck_assert_msg(fabs(r.sample.mean - want) <= tol, "%s %s %d: %.9f",
					      types[t], orders[o], k, r.sample.mean);
				ck_assert_double_eq_tol(r.sample.axis_m, -r.sample.mean, 1e-15);
			}
			hc_modbus_destroy(m);
			hc_sensor_server_destroy(srv);
		}
}
END_TEST

/* pymodbus's own decoder reads what the simulated sensor encodes, in every type and order. */
START_TEST(pymodbus_client_decodes_it)
{
	static const char *const types[] = {"int16", "uint16", "int32", "uint32", "float32"};
	static const char *const orders[] = {"ABCD", "CDAB", "BADC", "DCBA"};
	char script[4200];
	int t, o;

	snprintf(script, sizeof(script), "%s/pymodbus_client.py", peer_script_dir());
	for (t = 0; t < 5; t++)
		for (o = 0; o < (t < 2 ? 1 : 4); o++) {
			struct hc_sensors_cfg cfg;
			struct hc_sensor_server *srv;
			char extra[256], port_s[16], out[4096], *at;
			double raw, want;
			int rc;

			snprintf(extra, sizeof(extra),
				 "[sensor gy]\nbus = gw\nregister = input\naddress = 40\ntype = "
				 "%s\n%s%s\nscale = 1e-6\naxis = y\nstroke_m = 0.1\n"
				 "stroke_min_m = -0.05\n",
				 types[t], t < 2 ? "" : "word_order = ", t < 2 ? "" : orders[o]);
			make_cfg(&cfg, 0, "", extra);
			cfg.sensor[0] = cfg.sensor[1];
			cfg.n_sensors = 1;
			srv = serve(&cfg, 0);
			/* signed types get a negative reading, unsigned ones a large one */
			want = t == 0	? -12345
			       : t == 1 ? 54321
			       : t == 2 ? -1234567
			       : t == 3 ? 3456789
					: -2345.675;
			atomic_store(&position, want * 1e-6);
			if (t == 4)
				want = (double)(float)(want * 1e-6 / 1e-6);
			snprintf(port_s, sizeof(port_s), "%d", hc_sensor_server_port(srv));
			{
				char *argv[] = {"/usr/bin/python3",
						script,
						"--tcp",
						port_s,
						"--table",
						"input",
						"--address",
						"40",
						"--type",
						(char *)types[t],
						"--order",
						(char *)orders[o],
						NULL};
				rc = run_capture(argv, out, sizeof(out), 20000);
			}
			ck_assert_msg(rc == 0 && (at = strstr(out, "VALUE ")), "%s %s: %s",
				      types[t], orders[o], out);
			raw = strtod(at + 6, NULL);
			ck_assert_msg(fabs(raw - want) <= fabs(want) * 1e-7, "%s %s: %.9g vs %.9g",
				      types[t], orders[o], raw, want);
			hc_sensor_server_destroy(srv);
		}
}
END_TEST

START_TEST(bare_libmodbus_and_mbpoll_read_it)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus *m = pair(&srv, &cfg, "", "");
	char port_s[16], out[4096];
	uint16_t regs[2];
	uint8_t bit;
	double v;
	modbus_t *ctx;

	hc_modbus_destroy(m);
	atomic_store(&position, 0.001666); /* 6666 um from the start of the stroke */
	ctx = modbus_new_tcp("127.0.0.1", hc_sensor_server_port(srv));
	ck_assert_int_eq(modbus_connect(ctx), 0);
	ck_assert_int_eq(modbus_read_registers(ctx, 100, 2, regs), 2);
	ck_assert_int_eq(regs[0], 0x1A0A); /* CDAB: low word first */
	ck_assert_int_eq(regs[1], 0x0000);
	ck_assert_int_eq(modbus_read_input_bits(ctx, 4, 1, &bit), 1);
	ck_assert_int_eq(bit, 1);
	ck_assert_int_eq(modbus_write_bit(ctx, 3, 1), 1);
	ck_assert_int_eq(hc_sensor_server_extended(srv), 1);
	ck_assert_int_eq(atomic_load(&coil_last), 1);
	/* outside the map: libmodbus's own answer */
	ck_assert_int_eq(modbus_read_registers(ctx, 200, 1, regs), -1);
	ck_assert_int_eq(errno, EMBXILADD);
	modbus_close(ctx);
	modbus_free(ctx);

	snprintf(port_s, sizeof(port_s), "%d", hc_sensor_server_port(srv));
	{
		const char *a[] = {"-m", "tcp", "-p", port_s,  "-a", "1",	  "-0",
				   "-r", "100", "-t", "4:int", "-1", "127.0.0.1", NULL};
		ck_assert_msg(mbpoll_value(a, 100, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq(v, 6666);
	}
	{
		const char *a[] = {"-m", "tcp", "-p", port_s, "-a", "1",	 "-0",
				   "-r", "4",	"-t", "1",    "-1", "127.0.0.1", NULL};
		ck_assert_msg(mbpoll_value(a, 4, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq(v, 1);
	}
	hc_sensor_server_destroy(srv);
}
END_TEST

START_TEST(delay_beyond_timeout_is_retried)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus_bus_stats st;
	struct hc_modbus *m = pair(&srv, &cfg, "response_timeout_ms = 400\nretries = 1\n", "");

	/* The device is busy 600 ms with the first read; the retry, sent at 400 ms on a new
	 * connection, is answered when it is free again. */
	atomic_store(&position, 0.001666);
	add_fault(srv, "delay:sensor:600:1");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.transactions, 3); /* the in-range input, the slow read, its retry */
	ck_assert_double_eq_tol(r.sample.mean, 0.001666, 1e-12);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.timeouts, 1);
	ck_assert_int_eq(st.retries, 1);
	ck_assert_int_eq(st.connects, 2); /* TCP drops the connection after a timeout */
	/* a device that stays slow fails after retries + 1 attempts */
	add_fault(srv, "delay:sensor:600");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_TIMEOUT);
	ck_assert_msg(strstr(r.msg, "read holding registers 100-101: no reply within 400 ms "
				    "(response_timeout_ms) after 2 attempts"),
		      "%s", r.msg);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

/* The longest fault text the client makes: the sensor's and the bus's names, the serial port's
 * path (the longest a config line takes) and the numbers at the longest the config allows, and
 * the longest cause (a reading outside the stroke, of a float32 scaled to 1e44 m). All of it
 * stays in the result: what failed and where. */
START_TEST(longest_fault_text_keeps_what_and_where)
{
	char sensor[HC_SENSOR_NAME_MAX], bus[HC_SENSOR_NAME_MAX], dir[32], device[256];
	char text[2048], want[1024];
	const char *tail = " mm (raw 3e+38) is outside the stroke -10000.000000..0.000000 mm";
	struct ptypair pp;
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_error err;
	struct hc_modbus *m;
	size_t n, line;

	memset(sensor, 'S', sizeof(sensor) - 1);
	sensor[sizeof(sensor) - 1] = '\0';
	memset(bus, 'B', sizeof(bus) - 1);
	bus[sizeof(bus) - 1] = '\0';
	ck_assert_int_eq(ptypair_start(&pp), 0);
	/* the client's port: a link to the pty with the longest path "device=PATH" fits in a
	 * config line (inih's INI_MAX_LINE, newline included) */
	snprintf(dir, sizeof(dir), "/tmp/hc-long-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
	line = 200 - 1 - strlen("device=") - 1;
	n = (size_t)snprintf(device, sizeof(device), "%s/", dir);
	memset(device + n, 'd', line - n);
	device[line] = '\0';
	ck_assert_int_eq(symlink(pp.b, device), 0);
	snprintf(text, sizeof(text),
		 "[modbus %s]\ntype = rtu\ndevice=%s\nbaud = 4000000\nparity = even\n"
		 "stop_bits = 2\nretries = 0\n"
		 "[sensor %s]\nbus = %s\nunit_id = 247\nregister = input\naddress = 65534\n"
		 "type = float32\nscale = 1e6\noffset_m = -100\naxis = x\nstroke_m = 10\n"
		 "stroke_min_m = -10\n",
		 bus, device, sensor, bus);
	ck_assert_msg(cfg_from_text(text, &cfg, &err) == 0, "%s", err.msg);
	ck_assert_str_eq(cfg.bus[0].device, device);
	snprintf(cfg.bus[0].device, sizeof(cfg.bus[0].device), "%s", pp.a);
	srv = serve(&cfg, 0);
	snprintf(cfg.bus[0].device, sizeof(cfg.bus[0].device), "%s", device);
	hc_error_clear(&err);
	m = hc_modbus_create(&cfg, &err);
	ck_assert_msg(m != NULL, "%s", err.msg);
	atomic_store(&position, 3e44); /* raw 3e38, below float32's largest */
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_STROKE);
	n = strlen(r.msg);
	ck_assert_msg(n < sizeof(r.msg) - 1, "%zu characters, cut: %s", n, r.msg);
	snprintf(want, sizeof(want),
		 "sensor '%s' (bus '%s', rtu %s 4000000 8E2, unit 247): read input registers "
		 "65534-65535: reading ",
		 sensor, bus, device);
	ck_assert_msg(strncmp(r.msg, want, strlen(want)) == 0, "%s\nwant %s", r.msg, want);
	ck_assert_msg(n > strlen(tail) && !strcmp(r.msg + n - strlen(tail), tail), "%s", r.msg);
	fprintf(stderr, "the longest sensor fault text: %zu characters\n", n);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
	ptypair_stop(&pp);
	unlink(device);
	rmdir(dir);
}
END_TEST

START_TEST(exceptions_by_name)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus *m = pair(&srv, &cfg, "retries = 3\n", "");
	uint16_t regs[16];
	modbus_t *ctx;

	atomic_store(&position, 0.001666);
	add_fault(srv, "exception:sensor:4:1");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_EXCEPTION);
	ck_assert_int_eq(r.exception, 4);
	ck_assert_int_eq(r.status, -EMBXSFAIL);
	ck_assert_msg(strstr(r.msg, "sensor 'gx' (bus 'gw', tcp 127.0.0.1:") &&
			  strstr(r.msg, "exception 4 (server device failure): ") &&
			  strstr(r.msg, modbus_strerror(EMBXSFAIL)),
		      "%s", r.msg);
	/* "busy" means ask again: retried, then the read goes through */
	add_fault(srv, "exception:sensor:6:2");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.transactions, 4); /* input, busy, busy, registers */
	/* a fault at a register of its own, as libmodbus's unit-test server does: only a read
	 * that covers it is hit */
	add_fault(srv, "exception:105:3");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ctx = modbus_new_tcp("127.0.0.1", hc_sensor_server_port(srv));
	ck_assert_int_eq(modbus_connect(ctx), 0);
	ck_assert_int_eq(modbus_read_registers(ctx, 104, 2, regs), -1);
	ck_assert_int_eq(errno, EMBXILVAL);
	ck_assert_int_eq(modbus_read_registers(ctx, 106, 2, regs), 2);
	/* a unit the TCP gateway does not have */
	modbus_set_slave(ctx, 9);
	ck_assert_int_eq(modbus_read_registers(ctx, 100, 2, regs), -1);
	ck_assert_int_eq(errno, EMBXGTAR);
	modbus_close(ctx);
	modbus_free(ctx);
	ck_assert_str_eq(hc_modbus_exception_name(11), "gateway target device failed to respond");
	ck_assert_str_eq(hc_modbus_exception_name(2), "illegal data address");
	ck_assert_str_eq(hc_modbus_exception_name(9), "unknown exception");
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

START_TEST(closed_and_silent_connections)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus_bus_stats st;
	struct hc_modbus *m = pair(&srv, &cfg, "response_timeout_ms = 150\nretries = 1\n", "");

	atomic_store(&position, 0.002);
	add_fault(srv, "close:sensor:0:1");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, 0.002, 1e-12);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.connects, 2);
	add_fault(srv, "close:sensor");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_PROTOCOL);
	ck_assert_msg(strstr(r.msg, "connection lost"), "%s", r.msg);
	hc_sensor_server_clear_faults(srv);
	add_fault(srv, "silent:sensor:0:1");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.timeouts, 1);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

START_TEST(stroke_invalid_flag_and_nan)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus *m = pair(&srv, &cfg, "", "samples = 3\nspread_limit_m = 1e-6\n");

	atomic_store(&position, 0.001);
	add_fault(srv, "stroke");
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_STROKE);
	ck_assert_int_eq(r.sample.n, 0);
	ck_assert_msg(strstr(r.msg, "reading 12.500000 mm (raw 12500) is outside the stroke "
				    "0.000000..10.000000 mm"),
		      "%s", r.msg);
	hc_sensor_server_clear_faults(srv);
	/* the in-range input drops on the second reading of three */
	{
		struct hc_sensor_server_fault f = {.kind = HC_SRV_FAULT_INVALID, .count = 1};
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 1, &r), 0);
		ck_assert_msg(r.status == 0, "%s", r.msg);
		ck_assert_int_eq(hc_sensor_server_add_fault(srv, &f), 0);
	}
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_NOT_IN_RANGE);
	ck_assert_msg(strstr(r.msg, "discrete input 4 says the reading is not valid") &&
			  strstr(r.msg, "reading 1 of 3"),
		      "%s", r.msg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.sample.n, 3);
	/* no target at all: the device clears in-range and reads its largest value */
	atomic_store(&position, NAN);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_NOT_IN_RANGE);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

START_TEST(probe_coil_and_settle)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus *m = pair(&srv, &cfg, "", "extend_settle_ms = 80\n");
	long ms;

	atomic_store(&coil_calls, 0);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_EXTEND, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(hc_sensor_server_extended(srv), 1);
	ck_assert_int_eq(atomic_load(&coil_last), 1);
	ms = (r.t_end.tv_sec - r.t_start.tv_sec) * 1000 +
	     (r.t_end.tv_nsec - r.t_start.tv_nsec) / 1000000;
	ck_assert_int_ge(ms, 80);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_RETRACT, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(hc_sensor_server_extended(srv), 0);
	ck_assert_int_eq(atomic_load(&coil_calls), 2);
	ck_assert_str_eq(hc_modbus_op_name(r.op), "retract");
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

static long took_ms(const struct hc_modbus_result *r)
{
	return (r->t_end.tv_sec - r->t_start.tv_sec) * 1000 +
	       (r->t_end.tv_nsec - r->t_start.tv_nsec) / 1000000;
}

/* probe_state: an extend or a retract succeeds only once the gauge's probe_state reads what
 * was asked (the simulated probe takes 60 ms to travel); a probe that never gets there fails
 * the transaction within probe_timeout_ms, naming the sensor, the bit and what it reads. */
START_TEST(probe_state_read_back)
{
	static const char *const kinds[] = {"probe_state = 5\n",
					    "probe_state = 6\nprobe_state_kind = coil\n"};
	int k;

	for (k = 0; k < 2; k++) {
		struct hc_sensors_cfg cfg;
		struct hc_sensor_server *srv;
		struct hc_modbus_result r;
		char extra[160];
		struct hc_modbus *m;

		snprintf(extra, sizeof(extra), "%sprobe_timeout_ms = 400\nextend_settle_ms = 20\n",
			 kinds[k]);
		m = pair(&srv, &cfg, "", extra);
		ck_assert_int_eq(cfg.sensor[0].probe_state, 5 + k);
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_EXTEND, 0, &r), 0);
		ck_assert_msg(r.status == 0, "%s", r.msg);
		ck_assert_int_eq(hc_sensor_server_probe_state(srv), 1);
		/* the write, then reads until the probe arrived, then the settle */
		ck_assert_int_ge(r.transactions, 3);
		ck_assert_int_ge(took_ms(&r), 60 + 20);
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_RETRACT, 0, &r), 0);
		ck_assert_msg(r.status == 0, "%s", r.msg);
		ck_assert_int_eq(hc_sensor_server_probe_state(srv), 0);
		ck_assert_int_ge(took_ms(&r), 60);

		/* the probe ignores the next coil write: extended is never read back */
		add_fault(srv, "stuck:sensor:0:1");
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_EXTEND, 0, &r), 0);
		ck_assert_int_eq(r.status, -ETIMEDOUT);
		ck_assert_int_eq(r.fault, HC_SENSOR_E_PROBE);
		ck_assert_str_eq(hc_sensor_fault_name(r.fault), "probe");
		ck_assert_msg(strstr(r.msg, "sensor 'gx' (bus 'gw'") != NULL, "%s", r.msg);
		ck_assert_msg(
		    strstr(r.msg, k ? "probe not read back extended within 0.4 s: coil 6 reads 0"
				    : "probe not read back extended within 0.4 s: discrete input 5 "
				      "reads 0"),
		    "%s", r.msg);
		ck_assert_int_ge(took_ms(&r), 400);
		ck_assert_int_lt(took_ms(&r), 2000);
		ck_assert_int_eq(hc_sensor_server_extended(srv), 1); /* the coil is set */
		ck_assert_int_eq(hc_sensor_server_probe_state(srv), 0);
		/* the retraction after it works (the fault fired once) */
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_RETRACT, 0, &r), 0);
		ck_assert_msg(r.status == 0, "%s", r.msg);

		/* stuck for good, out: the retraction is not read back */
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_EXTEND, 0, &r), 0);
		ck_assert_msg(r.status == 0, "%s", r.msg);
		add_fault(srv, "stuck");
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_RETRACT, 0, &r), 0);
		ck_assert_int_eq(r.status, -ETIMEDOUT);
		ck_assert_msg(strstr(r.msg, "probe not read back retracted within 0.4 s") != NULL,
			      "%s", r.msg);
		ck_assert_int_eq(hc_sensor_server_probe_state(srv), 1);
		hc_modbus_destroy(m);
		hc_sensor_server_destroy(srv);
	}
}
END_TEST

START_TEST(reconnect_backoff_grows_and_resets)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus_bus_stats st;
	struct hc_modbus *m = pair(&srv, &cfg,
				   "retries = 0\nreconnect_backoff_ms = 40\n"
				   "reconnect_backoff_max_ms = 200\n",
				   "");
	int port = hc_sensor_server_port(srv), i;
	static const int want[] = {80, 160, 200, 200};

	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	hc_sensor_server_destroy(srv);
	/* the first request finds the connection dead and reconnects at once: refused */
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_lt(r.status, 0);
	for (i = 0; i < 4; i++) {
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
		ck_assert_int_eq(r.fault, HC_SENSOR_E_CONNECT);
		ck_assert_int_eq(r.status, -ECONNREFUSED);
		ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
		ck_assert_msg(st.backoff_ms == want[i], "after %d: %d", i, st.backoff_ms);
	}
	ck_assert_msg(strstr(r.msg, "cannot connect: Connection refused (next attempt in 200 ms)"),
		      "%s", r.msg);
	srv = serve(&cfg, port);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.backoff_ms, 40);
	ck_assert_int_eq(st.connected, 1);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

static int readable(int fd, int ms)
{
	struct pollfd p = {.fd = fd, .events = POLLIN};
	return poll(&p, 1, ms) == 1;
}

START_TEST(eventfd_completions_and_full_queue)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus *m = pair(&srv, &cfg, "response_timeout_ms = 300\nretries = 0\n", "");
	int fd = hc_modbus_fd(m), i, n, got;

	ck_assert(!readable(fd, 0));
	ck_assert_int_eq(hc_modbus_result(m, &r), 0);
	for (i = 0; i < 3; i++)
		ck_assert_int_eq(hc_modbus_submit(m, &(struct hc_modbus_request){.tag = 10 + i}),
				 0);
	for (got = 0; got < 3;) {
		ck_assert(readable(fd, 10000));
		while (hc_modbus_result(m, &r) == 1) {
			ck_assert_msg(r.status == 0, "%s", r.msg);
			ck_assert_int_eq(r.tag, 10 + got); /* one bus: in order */
			got++;
		}
	}
	ck_assert(!readable(fd, 0));
	ck_assert_int_eq(hc_modbus_submit(m, &(struct hc_modbus_request){.sensor = 5}), -EINVAL);
	ck_assert_int_eq(hc_modbus_submit(m, &(struct hc_modbus_request){.op = 7}), -EINVAL);
	/* a stuck device: the queue fills, submit says so, destroy still returns */
	add_fault(srv, "silent:sensor");
	for (n = 0; n < 2 * HC_MODBUS_QUEUE_DEPTH; n++)
		if (hc_modbus_submit(m, &(struct hc_modbus_request){0}) == -EAGAIN)
			break;
	ck_assert_int_ge(n, HC_MODBUS_QUEUE_DEPTH);
	ck_assert_int_le(n, HC_MODBUS_QUEUE_DEPTH + 1);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
}
END_TEST

/* Buses run in parallel: a slow device on one bus does not hold up another bus. */
START_TEST(buses_run_in_parallel)
{
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *slow, *fast;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	struct hc_error err;
	char text[2048];
	int got[2] = {0}, order[2], n = 0;

	make_cfg(&cfg, 0, "", "");
	slow = serve(&cfg, 0);
	fast = serve(&cfg, 0);
	add_fault(slow, "delay:sensor:1500");
	snprintf(
	    text, sizeof(text),
	    "[modbus a]\ntype = tcp\nhost = 127.0.0.1\nport = %d\nresponse_timeout_ms = 5000\n\n"
	    "[modbus b]\ntype = tcp\nhost = 127.0.0.1\nport = %d\n\n"
	    "[sensor sa]\nbus = a\naddress = 100\ntype = int32\nword_order = CDAB\n"
	    "scale = 1e-6\noffset_m = -0.005\naxis = x\nstroke_m = 0.01\n\n"
	    "[sensor sb]\nbus = b\naddress = 100\ntype = int32\nword_order = CDAB\n"
	    "scale = 1e-6\noffset_m = -0.005\naxis = y\nstroke_m = 0.01\n",
	    hc_sensor_server_port(slow), hc_sensor_server_port(fast));
	ck_assert_msg(cfg_from_text(text, &cfg, &err) == 0, "%s", err.msg);
	m = hc_modbus_create(&cfg, &err);
	ck_assert_ptr_nonnull(m);
	ck_assert_int_eq(hc_modbus_submit(m, &(struct hc_modbus_request){.sensor = 0}), 0);
	ck_assert_int_eq(hc_modbus_submit(m, &(struct hc_modbus_request){.sensor = 1}), 0);
	while (n < 2) {
		ck_assert_int_eq(hc_modbus_wait(m, &r, 10000), 1);
		ck_assert_msg(r.status == 0, "%s", r.msg);
		got[r.sensor]++;
		order[n++] = r.sensor;
	}
	ck_assert_int_eq(got[0], 1);
	ck_assert_int_eq(got[1], 1);
	ck_assert_int_eq(order[0], 1); /* the fast bus finished first */
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(slow);
	hc_sensor_server_destroy(fast);
}
END_TEST

START_TEST(rtu_on_pty)
{
	struct ptypair pp;
	struct hc_sensors_cfg cfg;
	struct hc_sensor_server *srv;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	struct hc_error err;
	char text[2048], out[4096];
	double v;

	ck_assert_int_eq(ptypair_start(&pp), 0);
	snprintf(text, sizeof(text),
		 "[modbus line]\ntype = rtu\ndevice = %s\nbaud = 38400\nparity = even\n\n"
		 "[sensor gy]\nbus = line\nunit_id = 12\nregister = input\naddress = 20\n"
		 "type = float32\nword_order = DCBA\nscale = 1e-3\naxis = y\nstroke_m = 0.01\n"
		 "in_range_input = 2\nsamples = 4\nspread_limit_m = 1e-9\n",
		 pp.a);
	ck_assert_msg(cfg_from_text(text, &cfg, &err) == 0, "%s", err.msg);
	srv = serve(&cfg, 0);
	snprintf(cfg.bus[0].device, sizeof(cfg.bus[0].device), "%s", pp.b);
	m = hc_modbus_create(&cfg, &err);
	ck_assert_ptr_nonnull(m);
	atomic_store(&position, 0.0031415);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, (double)(float)3.1415 * 1e-3, 1e-12);
	ck_assert_int_eq(r.transactions, 8);
	hc_modbus_destroy(m);
	{
		/* mbpoll has no DCBA: read the two registers and check the bytes */
		const char *a[] = {"-m", "rtu", "-b", "38400", "-P",	"even", "-a", "12",
				   "-0", "-r",	"21", "-t",    "3:hex", "-1",	pp.b, NULL};
		uint32_t u;
		float f = 3.1415f;
		memcpy(&u, &f, 4);
		ck_assert_msg(mbpoll_value(a, 21, &v, out, sizeof(out)) == 0, "%s", out);
		/* DCBA: the second register holds bytes B A swapped: 0xBBAA -> (B<<8|A) */
		ck_assert_int_eq((int)v, (int)(((u >> 16) & 0xFF) << 8 | u >> 24));
	}
	/* RS-485 mode needs a UART driver: a pty says no, and the message says what failed */
	cfg.bus[0].rs485 = 1;
	m = hc_modbus_create(&cfg, &err);
	ck_assert_ptr_nonnull(m);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_CONNECT);
	ck_assert_msg(strstr(r.msg, "cannot put the port in RS-485 mode"), "%s", r.msg);
	hc_modbus_destroy(m);
	hc_sensor_server_destroy(srv);
	ptypair_stop(&pp);
}
END_TEST

START_TEST(fault_strings)
{
	struct hc_sensor_server_fault f;

	ck_assert_int_eq(hc_sensor_server_parse_fault("delay:sensor:700:2", &f), 0);
	ck_assert_int_eq(f.kind, HC_SRV_FAULT_DELAY);
	ck_assert_int_eq(f.address, -1);
	ck_assert_int_eq(f.param, 700);
	ck_assert_int_eq(f.count, 2);
	ck_assert_int_eq(hc_sensor_server_parse_fault("exception:12:2", &f), 0);
	ck_assert_int_eq(f.address, 12);
	ck_assert_int_eq(f.count, 0);
	ck_assert_int_eq(hc_sensor_server_parse_fault("exception:12", &f), -EINVAL);
	ck_assert_int_eq(hc_sensor_server_parse_fault("melt", &f), -EINVAL);
	ck_assert_int_eq(hc_sensor_server_parse_fault("stuck", &f), 0);
	ck_assert_int_eq(f.kind, HC_SRV_FAULT_PROBE_STUCK);
	ck_assert_int_eq(hc_sensor_server_parse_fault("close:x", &f), -EINVAL);
	ck_assert_int_eq(hc_sensor_server_parse_fault("close:1:2:3:4", &f), -EINVAL);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("modbus_server");
	TCase *tc = tcase_create("server"), *texts = tcase_create("texts");

	tcase_set_timeout(tc, 60);
	tcase_add_test(tc, every_type_and_order_round_trips);
	tcase_add_test(tc, bare_libmodbus_and_mbpoll_read_it);
	tcase_add_test(tc, pymodbus_client_decodes_it);
	tcase_add_test(tc, delay_beyond_timeout_is_retried);
	tcase_add_test(tc, exceptions_by_name);
	tcase_add_test(tc, closed_and_silent_connections);
	tcase_add_test(tc, stroke_invalid_flag_and_nan);
	tcase_add_test(tc, probe_coil_and_settle);
	tcase_add_test(tc, probe_state_read_back);
	tcase_add_test(tc, reconnect_backoff_grows_and_resets);
	tcase_add_test(tc, eventfd_completions_and_full_queue);
	tcase_add_test(tc, buses_run_in_parallel);
	tcase_add_test(tc, rtu_on_pty);
	tcase_add_test(tc, fault_strings);
	suite_add_tcase(s, tc);
	tcase_add_test(texts, longest_fault_text_keeps_what_and_where);
	suite_add_tcase(s, texts);
	return harness_run_suite(s);
}
