/* The Modbus client (hc_modbus) against an independent server, pymodbus, over TCP and over RTU
 * on a socat pty pair; values cross-checked with mbpoll. Timeouts, exception responses, noisy
 * readings, coil and discrete input, and a server that disappears and comes back. */
#include <check.h>
#include "../harness_suite.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_modbus.h"

#include "peer.h"

#define PY "/usr/bin/python3"

/* Start pymodbus over TCP on port (0: any) with extra args; returns the bound port. */
static int py_tcp(struct peer *p, int port, const char *const extra[])
{
	char *argv[40], script[4200], portbuf[16], line[256];
	int n = 0, i;

	snprintf(script, sizeof(script), "%s/pymodbus_peer.py", peer_script_dir());
	snprintf(portbuf, sizeof(portbuf), "%d", port);
	argv[n++] = PY;
	argv[n++] = script;
	argv[n++] = "--tcp";
	argv[n++] = portbuf;
	for (i = 0; extra[i]; i++)
		argv[n++] = (char *)extra[i];
	argv[n] = NULL;
	ck_assert_int_eq(peer_start(p, argv), 0);
	ck_assert_msg(peer_wait_line(p, "READY port=", line, sizeof(line), 20000) == 0,
		      "pymodbus did not start: %s", p->buf);
	return atoi(strstr(line, "port=") + 5);
}

static void py_rtu(struct peer *p, const char *dev, const char *const extra[])
{
	char *argv[40], script[4200];
	int n = 0, i;

	snprintf(script, sizeof(script), "%s/pymodbus_peer.py", peer_script_dir());
	argv[n++] = PY;
	argv[n++] = script;
	argv[n++] = "--rtu";
	argv[n++] = (char *)dev;
	for (i = 0; extra[i]; i++)
		argv[n++] = (char *)extra[i];
	argv[n] = NULL;
	ck_assert_int_eq(peer_start(p, argv), 0);
	ck_assert_msg(peer_wait_line(p, "READY rtu", NULL, 0, 20000) == 0,
		      "pymodbus did not start: %s", p->buf);
}

static struct hc_modbus *client(const char *text, struct hc_sensors_cfg *cfg)
{
	struct hc_error err;
	struct hc_modbus *m;

	ck_assert_msg(cfg_from_text(text, cfg, &err) == 0, "config: %s", err.msg);
	m = hc_modbus_create(cfg, &err);
	ck_assert_msg(m != NULL, "%s", err.msg);
	return m;
}

#define TCP_BUS(port, extra) "[modbus gw]\ntype = tcp\nhost = 127.0.0.1\nport = %d\n" extra "\n"

static const char *gauges =
    "[sensor gx]\nbus = gw\naddress = 100\ntype = int32\nword_order = little\n"
    "scale = 1e-6\noffset_m = -0.005\naxis = x\nstroke_m = 0.01\n%s\n"
    "[sensor gy]\nbus = gw\nregister = input\naddress = 200\ntype = float32\n"
    "word_order = big\nscale = 1e-3\naxis = y\ndirection = -1\nstroke_m = 0.004\n"
    "stroke_min_m = -0.002\n%s\n";

static const char *const regs[] = {"--hr", "100:0x1A0A,0x0000", "--ir", "200:0x3FC0,0x0000", NULL};

START_TEST(tcp_values_cross_checked_by_mbpoll)
{
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048], fmt[1024], port_s[16], out[4096];
	double v;
	int port = py_tcp(&py, 0, regs);

	snprintf(fmt, sizeof(fmt), "%s%s", TCP_BUS(port, ""), gauges);
	snprintf(text, sizeof(text), fmt, port, "", "");
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.sample.n, 1);
	ck_assert_double_eq_tol(r.sample.mean, 6666e-6 - 0.005, 1e-12);
	ck_assert_double_eq_tol(r.sample.axis_m, 6666e-6 - 0.005, 1e-12);
	ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 3, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.sample.n, 3);
	ck_assert_double_eq_tol(r.sample.mean, 1.5e-3, 1e-12);
	ck_assert_double_eq_tol(r.sample.axis_m, -1.5e-3, 1e-12);
	ck_assert_int_eq(r.transactions, 3);
	hc_modbus_destroy(m);

	/* mbpoll decodes the same registers on its own: int32 little endian, float big endian */
	snprintf(port_s, sizeof(port_s), "%d", port);
	{
		const char *a[] = {"-m", "tcp", "-p", port_s,  "-a", "1",	  "-0",
				   "-r", "100", "-t", "4:int", "-1", "127.0.0.1", NULL};
		ck_assert_msg(mbpoll_value(a, 100, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq(v, 6666);
	}
	{
		const char *a[] = {"-m",  "tcp", "-p",	    port_s, "-a", "1",	       "-0", "-r",
				   "200", "-t",	 "3:float", "-B",   "-1", "127.0.0.1", NULL};
		ck_assert_msg(mbpoll_value(a, 200, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq_tol(v, 1.5, 1e-6);
	}
	peer_stop(&py, 0);
}
END_TEST

START_TEST(tcp_exception_reported_by_name)
{
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048], fmt[1024];
	int port = py_tcp(&py, 0, regs);

	snprintf(fmt, sizeof(fmt), "%s%s", TCP_BUS(port, ""), gauges);
	snprintf(text, sizeof(text), fmt, port, "", "");
	*strstr(text, "address = 100") = '\0'; /* keep gx only, then move it */
	strcat(text, "address = 150\ntype = int16\nscale = 1e-6\naxis = x\nstroke_m = 1\n");
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_EXCEPTION);
	ck_assert_int_eq(r.exception, 2);
	ck_assert_int_eq(r.transactions, 1); /* a definite answer is not retried */
	ck_assert_int_eq(hc_modbus_errno_exception(r.status), 2);
	ck_assert_msg(strstr(r.msg, "sensor 'gx'") && strstr(r.msg, "bus 'gw'") &&
			  strstr(r.msg, "exception 2 (illegal data address)") &&
			  strstr(r.msg, "read holding register 150"),
		      "%s", r.msg);
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
}
END_TEST

START_TEST(tcp_timeout_is_configurable)
{
	static const char *const slow[] = {"--hr", "100:0x1A0A,0x0000", "--delay", "100:400", NULL};
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus_bus_stats st;
	struct hc_modbus *m;
	char text[2048];
	int port = py_tcp(&py, 0, slow);

	snprintf(
	    text, sizeof(text),
	    "[modbus fast]\ntype = tcp\nhost = 127.0.0.1\nport = %d\nresponse_timeout_ms = "
	    "100\nretries = 1\n\n"
	    "[modbus patient]\ntype = tcp\nhost = 127.0.0.1\nport = %d\nresponse_timeout_ms = "
	    "2000\nretries = 0\n\n"
	    "[sensor a]\nbus = fast\naddress = 100\ntype = int32\nword_order = little\nscale = "
	    "1e-6\naxis = x\nstroke_m = 0.01\n\n"
	    "[sensor b]\nbus = patient\naddress = 100\ntype = int32\nword_order = little\n"
	    "scale = 1e-6\naxis = y\nstroke_m = 0.01\n",
	    port, port);
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_TIMEOUT);
	ck_assert_int_eq(r.status, -ETIMEDOUT);
	ck_assert_int_eq(r.transactions, 2);
	ck_assert_msg(strstr(r.msg, "sensor 'a' (bus 'fast'") &&
			  strstr(r.msg, "no reply within 100 ms"),
		      "%s", r.msg);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.timeouts, 2);
	ck_assert_int_eq(st.retries, 1);
	/* the same device read with a longer timeout answers */
	ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, 6666e-6, 1e-12);
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
}
END_TEST

START_TEST(tcp_spread_limit)
{
	/* the low word alternates 6666+3, 6666-3: spread 6 um, mean exact over 4 readings */
	static const char *const noisy[] = {"--hr", "100:0x1A0A,0x0000", "--noise", "100:3", NULL};
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048], fmt[1024];
	int port = py_tcp(&py, 0, noisy);

	snprintf(fmt, sizeof(fmt), "%s%s", TCP_BUS(port, ""), gauges);
	snprintf(text, sizeof(text), fmt, port, "samples = 4\nspread_limit_m = 5e-6",
		 "samples = 2\nspread_limit_m = 7e-6");
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_SPREAD);
	ck_assert_int_eq(r.sample.n, 4);
	ck_assert_double_eq_tol(r.sample.spread, 6e-6, 1e-12);
	ck_assert_msg(strstr(r.msg, "4 readings spread over 0.006000 mm") &&
			  strstr(r.msg, "spread_limit_m = 0.005000 mm"),
		      "%s", r.msg);
	hc_modbus_destroy(m);
	snprintf(text, sizeof(text), fmt, port, "samples = 4\nspread_limit_m = 7e-6", "");
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, 6666e-6 - 0.005, 1e-12);
	ck_assert_double_eq_tol(r.sample.spread, 6e-6, 1e-12);
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
}
END_TEST

START_TEST(tcp_coil_and_in_range_input)
{
	static const char *const io[] = {
	    "--hr", "100:0x1A0A,0x0000", "--ir", "200:0x3FC0,0", "--co", "5:0", "--di", "7:1,0",
	    NULL};
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048], fmt[1024], port_s[16], out[4096];
	double v;
	int port = py_tcp(&py, 0, io);
	const char *a[] = {"-m", "tcp", "-p", port_s, "-a", "1",	 "-0",
			   "-r", "5",	"-t", "0",    "-1", "127.0.0.1", NULL};

	snprintf(port_s, sizeof(port_s), "%d", port);
	snprintf(fmt, sizeof(fmt), "%s%s", TCP_BUS(port, ""), gauges);
	snprintf(text, sizeof(text), fmt, port, "extend_coil = 5\nin_range_input = 7",
		 "in_range_input = 8");
	m = client(text, &cfg);
	ck_assert_int_eq(
	    hc_modbus_submit(m, &(struct hc_modbus_request){.sensor = 1, .op = HC_MODBUS_EXTEND}),
	    -ENOTSUP);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_EXTEND, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_msg(mbpoll_value(a, 5, &v, out, sizeof(out)) == 0, "%s", out);
	ck_assert_double_eq(v, 1);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.transactions, 2); /* the input, then the registers */
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_RETRACT, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_msg(mbpoll_value(a, 5, &v, out, sizeof(out)) == 0, "%s", out);
	ck_assert_double_eq(v, 0);
	/* gy's in-range input (8) reads 0 */
	ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_NOT_IN_RANGE);
	ck_assert_msg(strstr(r.msg, "sensor 'gy'") && strstr(r.msg, "discrete input 8"), "%s",
		      r.msg);
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
}
END_TEST

START_TEST(tcp_server_disappears_and_comes_back)
{
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus_bus_stats st;
	struct hc_modbus *m;
	char text[2048], fmt[1024];
	int port = py_tcp(&py, 0, regs), tries;

	snprintf(fmt, sizeof(fmt), "%s%s",
		 TCP_BUS(port, "retries = 1\nreconnect_backoff_ms = 50\nreconnect_backoff_max_ms = "
			       "400"),
		 gauges);
	snprintf(text, sizeof(text), fmt, port, "", "");
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);

	peer_stop(&py, 1); /* the device loses power */
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_lt(r.status, 0);
	ck_assert_msg(r.fault == HC_SENSOR_E_CONNECT || r.fault == HC_SENSOR_E_PROTOCOL, "%s",
		      r.msg);
	ck_assert_msg(strstr(r.msg, "sensor 'gx'") && strstr(r.msg, "bus 'gw', tcp 127.0.0.1:"),
		      "%s", r.msg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_CONNECT);
	ck_assert_msg(strstr(r.msg, "cannot connect") && strstr(r.msg, "next attempt in"), "%s",
		      r.msg);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_ge(st.connect_failures, 2);
	ck_assert_int_gt(st.backoff_ms, 50); /* it grew */
	ck_assert_int_le(st.backoff_ms, 400);
	ck_assert_int_eq(st.connected, 0);

	ck_assert_int_eq(py_tcp(&py, port, regs), port); /* power comes back */
	for (tries = 0; tries < 20; tries++) {
		ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
		if (r.status == 0)
			break;
	}
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, 6666e-6 - 0.005, 1e-12);
	ck_assert_int_eq(hc_modbus_bus_stats(m, 0, &st), 0);
	ck_assert_int_eq(st.connects, 2);
	ck_assert_int_eq(st.connected, 1);
	ck_assert_int_eq(st.backoff_ms, 50); /* reset after a success */
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
}
END_TEST

START_TEST(rtu_on_pty_cross_checked_by_mbpoll)
{
	struct ptypair pp;
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048], out[4096];
	double v;
	const char *extra[] = {"--unit", "7",	       "--hr", "100:0x1A0A,0x0000",
			       "--hr",	 "300:0xFF38", NULL};

	ck_assert_int_eq(ptypair_start(&pp), 0);
	py_rtu(&py, pp.a, extra);
	snprintf(text, sizeof(text),
		 "[modbus line]\ntype = rtu\ndevice = %s\nbaud = 19200\nparity = none\n"
		 "response_timeout_ms = 1000\n\n"
		 "[sensor gx]\nbus = line\nunit_id = 7\naddress = 100\ntype = int32\n"
		 "word_order = CDAB\nscale = 1e-6\naxis = x\nstroke_m = 0.01\nsamples = 3\n"
		 "spread_limit_m = 1e-6\n\n"
		 "[sensor gy]\nbus = line\nunit_id = 7\naddress = 300\ntype = int16\n"
		 "scale = 1e-5\naxis = y\nstroke_m = 0.01\nstroke_min_m = -0.005\n",
		 pp.b);
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_int_eq(r.sample.n, 3);
	ck_assert_double_eq_tol(r.sample.mean, 6666e-6, 1e-12);
	ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, -200 * 1e-5, 1e-12);
	hc_modbus_destroy(m);
	{
		const char *a[] = {"-m", "rtu", "-b",  "19200", "-P",	 "none", "-a", "7",
				   "-0", "-r",	"100", "-t",	"4:int", "-1",	 pp.b, NULL};
		ck_assert_msg(mbpoll_value(a, 100, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq(v, 6666);
	}
	{
		const char *a[] = {"-m", "rtu", "-b",  "19200", "-P", "none", "-a", "7",
				   "-0", "-r",	"300", "-t",	"4",  "-1",   pp.b, NULL};
		ck_assert_msg(mbpoll_value(a, 300, &v, out, sizeof(out)) == 0, "%s", out);
		ck_assert_double_eq(v, 0xFF38); /* mbpoll prints 16-bit registers unsigned */
	}
	peer_stop(&py, 0);
	ptypair_stop(&pp);
}
END_TEST

/* A late RTU reply must not be taken for the next request's answer. */
START_TEST(rtu_timeout_late_reply_discarded)
{
	struct ptypair pp;
	struct peer py;
	struct hc_sensors_cfg cfg;
	struct hc_modbus_result r;
	struct hc_modbus *m;
	char text[2048];
	const char *extra[] = {"--hr",	  "100:0x1A0A,0x0000", "--hr", "300:0x0123",
			       "--delay", "100:600",	       NULL};

	ck_assert_int_eq(ptypair_start(&pp), 0);
	py_rtu(&py, pp.a, extra);
	snprintf(text, sizeof(text),
		 "[modbus line]\ntype = rtu\ndevice = %s\nbaud = 19200\nparity = none\n"
		 "response_timeout_ms = 250\nretries = 0\n\n"
		 "[sensor gx]\nbus = line\naddress = 100\ntype = int32\nword_order = CDAB\n"
		 "scale = 1e-6\naxis = x\nstroke_m = 0.01\n\n"
		 "[sensor gy]\nbus = line\naddress = 300\ntype = uint16\nscale = 1e-6\naxis = y\n"
		 "stroke_m = 0.01\n",
		 pp.b);
	m = client(text, &cfg);
	ck_assert_int_eq(mb_run(m, 0, HC_MODBUS_SAMPLE, 0, &r), 0);
	ck_assert_int_eq(r.fault, HC_SENSOR_E_TIMEOUT);
	ck_assert_msg(strstr(r.msg, "bus 'line', rtu ") && strstr(r.msg, "no reply within 250 ms"),
		      "%s", r.msg);
	/* pymodbus, blocked in its delay, sends gx's reply after the line was quiet for one
	 * timeout: it reaches us while we wait for gy. RTU has no transaction id; the reply's
	 * shape (byte count 4, not 2) gives it away, so gy fails as a protocol error or, had the
	 * stale bytes come before gy's request, reads right; never gx's value. */
	ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 0, &r), 0);
	if (r.status != 0) {
		ck_assert_msg(r.fault == HC_SENSOR_E_PROTOCOL && strstr(r.msg, "Invalid data"),
			      "%s", r.msg);
		ck_assert_int_eq(mb_run(m, 1, HC_MODBUS_SAMPLE, 0, &r), 0);
	}
	ck_assert_msg(r.status == 0, "%s", r.msg);
	ck_assert_double_eq_tol(r.sample.mean, 0x0123 * 1e-6, 1e-12);
	hc_modbus_destroy(m);
	peer_stop(&py, 0);
	ptypair_stop(&pp);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("modbus_pymodbus");
	TCase *tcp = tcase_create("tcp"), *rtu = tcase_create("rtu");

	tcase_set_timeout(tcp, 60);
	tcase_set_timeout(rtu, 60);
	tcase_add_test(tcp, tcp_values_cross_checked_by_mbpoll);
	tcase_add_test(tcp, tcp_exception_reported_by_name);
	tcase_add_test(tcp, tcp_timeout_is_configurable);
	tcase_add_test(tcp, tcp_spread_limit);
	tcase_add_test(tcp, tcp_coil_and_in_range_input);
	tcase_add_test(tcp, tcp_server_disappears_and_comes_back);
	tcase_add_test(rtu, rtu_on_pty_cross_checked_by_mbpoll);
	tcase_add_test(rtu, rtu_timeout_late_reply_discarded);
	suite_add_tcase(s, tcp);
	suite_add_tcase(s, rtu);
	return harness_run_suite(s);
}
