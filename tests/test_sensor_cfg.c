/* [modbus NAME] and [sensor NAME] config: the example snippet, defaults, and every mistake
 * named with file:line. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_ini.h>
#include <headcal/hc_sensor.h>

static const char *base = "[modbus gw]\n"	  /* 1 */
			  "type = tcp\n"	  /* 2 */
			  "host = 127.0.0.1\n"	  /* 3 */
			  "port = 1502\n"	  /* 4 */
			  "\n"			  /* 5 */
			  "[sensor gx]\n"	  /* 6 */
			  "bus = gw\n"		  /* 7 */
			  "address = 10\n"	  /* 8 */
			  "type = int32\n"	  /* 9 */
			  "word_order = little\n" /* 10 */
			  "scale = 1e-6\n"	  /* 11 */
			  "axis = x\n"		  /* 12 */
			  "stroke_m = 0.01\n"	  /* 13 */
			  "\n"			  /* 14 */
			  "[modbus rs]\n"	  /* 15 */
			  "type = rtu\n"	  /* 16 */
			  "device = /dev/ttyS9\n" /* 17 */
			  "parity = none\n"	  /* 18 */
			  "\n"			  /* 19 */
			  "[sensor gy]\n"	  /* 20 */
			  "bus = rs\n"		  /* 21 */
			  "unit_id = 3\n"	  /* 22 */
			  "register = input\n"	  /* 23 */
			  "address = 0\n"	  /* 24 */
			  "type = uint16\n"	  /* 25 */
			  "scale = 1e-5\n"	  /* 26 */
			  "axis = y\n"		  /* 27 */
			  "direction = -1\n"	  /* 28 */
			  "stroke_m = 0.5\n";	  /* 29 */

static int parse_text(const char *text, struct hc_sensors_cfg *out, struct hc_error *err)
{
	struct hc_ini *ini;
	int rc;

	hc_error_clear(err);
	ini = hc_ini_parse("s.conf", text, strlen(text), err);
	if (!ini)
		return err->code ? err->code : -EINVAL;
	rc = hc_sensor_cfg_parse(ini, out, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	return rc;
}

static char *edit(const char *from, const char *to)
{
	const char *at = strstr(base, from);
	size_t n = strlen(base) - strlen(from) + strlen(to) + 1;
	char *out = malloc(n);

	ck_assert_ptr_nonnull(at);
	memcpy(out, base, (size_t)(at - base));
	strcpy(out + (at - base), to);
	strcat(out, at + strlen(from));
	return out;
}

static void expect_error(const char *from, const char *to, const char *needle)
{
	struct hc_sensors_cfg c;
	struct hc_error err;
	char *t = edit(from, to);
	int rc = parse_text(t, &c, &err);

	ck_assert_msg(rc < 0, "'%s' -> '%s' was accepted", from, to);
	ck_assert_msg(strstr(err.msg, needle) != NULL, "error '%s' lacks '%s'", err.msg, needle);
	free(t);
}

START_TEST(base_parses_with_defaults)
{
	struct hc_sensors_cfg c;
	struct hc_error err;
	const struct hc_modbus_bus_cfg *b;
	const struct hc_sensor_cfg *s;

	ck_assert_int_eq(parse_text(base, &c, &err), 0);
	ck_assert_int_eq(c.n_buses, 2);
	ck_assert_int_eq(c.n_sensors, 2);
	b = &c.bus[0];
	ck_assert_str_eq(b->name, "gw");
	ck_assert_int_eq(b->type, HC_BUS_TCP);
	ck_assert_str_eq(b->host, "127.0.0.1");
	ck_assert_int_eq(b->port, 1502);
	ck_assert_int_eq(b->response_timeout_ms, 1000);
	ck_assert_int_eq(b->retries, 2);
	ck_assert_int_eq(b->line, 1);
	b = &c.bus[1];
	ck_assert_int_eq(b->type, HC_BUS_RTU);
	ck_assert_str_eq(b->device, "/dev/ttyS9");
	ck_assert_int_eq(b->baud, 19200);
	ck_assert_int_eq(b->parity, HC_PARITY_NONE);
	ck_assert_int_eq(b->data_bits, 8);
	ck_assert_int_eq(b->stop_bits, 1);
	ck_assert_int_eq(b->rs485, 0);
	ck_assert_int_eq(b->rts, HC_RTS_NONE);
	s = &c.sensor[0];
	ck_assert_str_eq(s->name, "gx");
	ck_assert_int_eq(s->bus, 0);
	ck_assert_int_eq(s->unit_id, 1);
	ck_assert_int_eq(s->reg, HC_REG_HOLDING);
	ck_assert_int_eq(s->address, 10);
	ck_assert_int_eq(s->fmt.type, HC_REG_INT32);
	ck_assert_int_eq(s->fmt.order, HC_ORDER_CDAB);
	ck_assert_double_eq(s->fmt.scale, 1e-6);
	ck_assert_int_eq(s->axis, HC_AXIS_X);
	ck_assert_int_eq(s->direction, 1);
	ck_assert_int_eq(s->extend_coil, -1);
	ck_assert_int_eq(s->in_range_input, -1);
	ck_assert_int_eq(s->samples, 1);
	ck_assert_int_eq(s->line, 6);
	s = &c.sensor[1];
	ck_assert_int_eq(s->bus, 1);
	ck_assert_int_eq(s->reg, HC_REG_INPUT);
	ck_assert_int_eq(s->direction, -1);
	ck_assert_int_eq(hc_sensor_cfg_find(&c, "gy"), 1);
	ck_assert_int_eq(hc_sensor_cfg_find(&c, "gz"), -1);
	ck_assert_int_eq(hc_sensor_cfg_find_bus(&c, "rs"), 1);
}
END_TEST

START_TEST(word_order_names)
{
	static const char *const names[] = {"big", "little", "ABCD", "CDAB", "BADC", "DCBA"};
	static const enum hc_word_order want[] = {HC_ORDER_ABCD, HC_ORDER_CDAB, HC_ORDER_ABCD,
						  HC_ORDER_CDAB, HC_ORDER_BADC, HC_ORDER_DCBA};
	int i;

	for (i = 0; i < 6; i++) {
		struct hc_sensors_cfg c;
		struct hc_error err;
		char line[64];
		char *t;

		snprintf(line, sizeof(line), "word_order = %s\n", names[i]);
		t = edit("word_order = little\n", line);
		ck_assert_int_eq(parse_text(t, &c, &err), 0);
		ck_assert_int_eq(c.sensor[0].fmt.order, want[i]);
		free(t);
	}
}
END_TEST

START_TEST(mistakes_name_file_and_line)
{
	expect_error("bus = gw\n", "bus = gw2\n",
		     "s.conf:7: [sensor gx] bus = gw2: there is no [modbus gw2]");
	expect_error(
	    "axis = y\n", "axis = x\n",
	    "s.conf:27: [sensor gy] axis = x: sensor 'gx' (line 6) already measures that axis");
	expect_error("axis = y\n", "axis = z\n",
		     "s.conf:27: [sensor gy] axis: 'z' is not one of x|y");
	expect_error("type = tcp\n", "type = udp\n",
		     "s.conf:2: [modbus gw] type: 'udp' is not one of tcp|rtu");
	expect_error("port = 1502\n", "port = 70000\n",
		     "s.conf:4: [modbus gw] port = 70000 is out of range");
	expect_error("port = 1502\n", "port = 1502\nbaud = 9600\n",
		     "s.conf:5: [modbus gw] baud is for rtu buses; this bus is tcp");
	expect_error("parity = none\n", "parity = none\nhost = x\n",
		     "s.conf:19: [modbus rs] host is for tcp buses; this bus is rtu");
	expect_error("parity = none\n", "parity = mark\n",
		     "s.conf:18: [modbus rs] parity: 'mark' is not one of none|even|odd");
	expect_error("host = 127.0.0.1\n", "", "s.conf:1: [modbus gw] missing required key 'host'");
	expect_error("unit_id = 3\n", "unit_id = 0\n",
		     "s.conf:22: [sensor gy] unit_id = 0: an RTU device has an id in 1..247");
	expect_error("unit_id = 3\n", "unit_id = 248\n", "s.conf:22: [sensor gy] unit_id = 248");
	expect_error("type = uint16\n", "type = uint16\nword_order = big\n",
		     "s.conf:26: [sensor gy] word_order means nothing for uint16");
	expect_error("type = int32\n", "type = int64\n",
		     "s.conf:9: [sensor gx] type: 'int64' is not one of");
	expect_error(
	    "address = 10\n", "address = 65535\n",
	    "s.conf:8: [sensor gx] address = 65535: a int32 needs 2 registers, past 65535");
	expect_error("scale = 1e-6\n", "scale = 0\n", "s.conf:11: [sensor gx] scale must not be 0");
	expect_error("direction = -1\n", "direction = 0\n",
		     "s.conf:28: [sensor gy] direction is 1 or -1");
	expect_error("direction = -1\n", "direction = 2\n",
		     "s.conf:28: [sensor gy] direction = 2 is out of range");
	expect_error("stroke_m = 0.01\n", "stroke_m = 0.01\nsamples = 5\n",
		     "s.conf:14: [sensor gx] samples = 5 needs spread_limit_m");
	expect_error("stroke_m = 0.01\n", "stroke_m = 0.01\nspeed = 1\n",
		     "s.conf:14: [sensor gx] unknown key 'speed'");
	expect_error("stroke_m = 0.01\n", "",
		     "s.conf:6: [sensor gx] missing required key 'stroke_m'");
	expect_error("[sensor gy]", "[sensor g/y]", "s.conf:20: [sensor g/y]: use letters, digits");
	expect_error("[sensor gy]", "[sensor]", "s.conf:20: [sensor] needs a name");
	expect_error("bus = rs\n", "bus = gw\n", "s.conf:15: [modbus rs] has no sensor");
	expect_error("[modbus rs]\ntype = rtu\ndevice = /dev/ttyS9\n",
		     "[modbus rs]\ntype = rtu\ndevice = /dev/ttyS9\n\n[modbus rs2]\ntype = rtu\n"
		     "device = /dev/ttyS9\n",
		     "s.conf:21: [modbus rs2] device /dev/ttyS9 is already bus 'rs' (line 15)");
	expect_error("port = 1502\n",
		     "port = 1502\nreconnect_backoff_ms = 500\nreconnect_backoff_max_ms = 100\n",
		     "s.conf:6: [modbus gw] reconnect_backoff_max_ms = 100 is below "
		     "reconnect_backoff_ms = 500");
	expect_error("port = 1502\n", "port = 1502\nresponse_timeout_ms = 0\n",
		     "s.conf:5: [modbus gw] response_timeout_ms = 0 is out of range");
	expect_error("parity = none\n", "parity = none\ndata_bits = 6\n",
		     "s.conf:19: [modbus rs] data_bits = 6: Modbus RTU uses 8");
	expect_error("parity = none\n", "parity = none\nrs485 = maybe\n",
		     "s.conf:19: [modbus rs] rs485: 'maybe' is not yes or no");
}
END_TEST

/* The example shipped in examples/ parses, and what we print parses back to the same. */
START_TEST(example_and_print_round_trip)
{
	const char *top = getenv("HEADCAL_SOURCE_DIR");
	char path[4096], *text = NULL;
	struct hc_sensors_cfg a, b;
	struct hc_error err;
	struct hc_ini *ini;
	size_t len = 0;
	FILE *f;

	snprintf(path, sizeof(path), "%s/examples/sensors.conf.example",
		 top ? top : HEADCAL_SOURCE_DIR);
	hc_error_clear(&err);
	ini = hc_ini_load(path, &err);
	ck_assert_msg(ini != NULL, "%s", err.msg);
	ck_assert_msg(hc_sensor_cfg_parse(ini, &a, &err) == 0, "%s", err.msg);
	ck_assert_msg(hc_ini_check_all_used(ini, &err) == 0, "%s", err.msg);
	hc_ini_destroy(ini);
	ck_assert_int_eq(a.n_buses, 2);
	ck_assert_int_eq(a.n_sensors, 2);
	ck_assert_int_eq(a.sensor[0].samples, 5);
	ck_assert_int_eq(a.sensor[0].extend_coil, 0);
	ck_assert_double_eq(a.sensor[1].stroke_min, -0.002);

	f = open_memstream(&text, &len);
	hc_sensor_cfg_print(f, &a);
	fclose(f);
	ck_assert_int_eq(parse_text(text, &b, &err), 0);
	ck_assert_msg(memcmp(&a.sensor[0].fmt, &b.sensor[0].fmt, sizeof(a.sensor[0].fmt)) == 0,
		      "format differs after print");
	ck_assert_str_eq(b.bus[1].device, "/dev/ttyUSB0");
	ck_assert_int_eq(b.bus[1].byte_timeout_ms, 50);
	ck_assert_int_eq(b.sensor[0].in_range_input, 0);
	ck_assert_double_eq(b.sensor[0].spread_limit, a.sensor[0].spread_limit);
	ck_assert_int_eq(b.sensor[1].direction, -1);
	free(text);
}
END_TEST

/* probe_state: the read-back of the probe; default a discrete input and 2 s, printed and
 * parsed back; the mistakes named at their line. */
START_TEST(probe_state_keys)
{
	struct hc_sensors_cfg a, b;
	struct hc_error err;
	char *t, *text = NULL;
	size_t len = 0;
	FILE *f;

	ck_assert_int_eq(parse_text(base, &a, &err), 0);
	ck_assert_int_eq(a.sensor[0].probe_state, -1);
	t = edit("axis = x\n", "axis = x\nextend_coil = 2\nprobe_state = 7\n");
	ck_assert_msg(parse_text(t, &a, &err) == 0, "%s", err.msg);
	free(t);
	ck_assert_int_eq(a.sensor[0].probe_state, 7);
	ck_assert_int_eq(a.sensor[0].probe_state_kind, HC_PROBE_STATE_INPUT);
	ck_assert_int_eq(a.sensor[0].probe_timeout_ms, 2000);
	t = edit("axis = x\n", "axis = x\nextend_coil = 2\nprobe_state = 2\nprobe_state_kind = "
			       "input\nprobe_timeout_ms = 750\n");
	ck_assert_msg(parse_text(t, &a, &err) == 0, "%s", err.msg);
	free(t);
	ck_assert_int_eq(a.sensor[0].probe_timeout_ms, 750);
	t = edit("axis = x\n",
		 "axis = x\nextend_coil = 2\nprobe_state = 3\nprobe_state_kind = coil\n");
	ck_assert_msg(parse_text(t, &a, &err) == 0, "%s", err.msg);
	free(t);
	ck_assert_int_eq(a.sensor[0].probe_state_kind, HC_PROBE_STATE_COIL);
	f = open_memstream(&text, &len);
	hc_sensor_cfg_print(f, &a);
	fclose(f);
	ck_assert_msg(strstr(text, "probe_state = 3\nprobe_state_kind = coil\nprobe_timeout_ms = "
				   "2000\n"),
		      "%s", text);
	ck_assert_int_eq(parse_text(text, &b, &err), 0);
	ck_assert_int_eq(b.sensor[0].probe_state, 3);
	ck_assert_int_eq(b.sensor[0].probe_state_kind, HC_PROBE_STATE_COIL);
	free(text);

	expect_error("axis = x\n", "axis = x\nprobe_state = 7\n",
		     "s.conf:13: [sensor gx] probe_state reads back a probe extend_coil moves; "
		     "there is no extend_coil");
	expect_error("axis = x\n", "axis = x\nextend_coil = 2\nprobe_state_kind = coil\n",
		     "s.conf:14: [sensor gx] probe_state_kind means nothing without probe_state");
	expect_error("axis = x\n", "axis = x\nextend_coil = 2\nprobe_timeout_ms = 100\n",
		     "s.conf:14: [sensor gx] probe_timeout_ms means nothing without probe_state");
	expect_error("axis = x\n",
		     "axis = x\nextend_coil = 2\nprobe_state = 2\nprobe_state_kind = coil\n",
		     "s.conf:14: [sensor gx] probe_state = 2 is extend_coil itself");
	expect_error("axis = x\n",
		     "axis = x\nextend_coil = 2\nprobe_state = 1\n"
		     "probe_state_kind = register\n",
		     "s.conf:15: [sensor gx] probe_state_kind: 'register' is not one of "
		     "input|coil");
	expect_error("axis = x\n",
		     "axis = x\nextend_coil = 2\nprobe_state = 1\nprobe_timeout_ms = 0\n",
		     "s.conf:15: [sensor gx] probe_timeout_ms = 0 is out of range");
}
END_TEST

START_TEST(no_sensors_is_fine)
{
	struct hc_sensors_cfg c;
	struct hc_error err;

	ck_assert_int_eq(parse_text("", &c, &err), 0);
	ck_assert_int_eq(c.n_buses, 0);
	ck_assert_int_eq(c.n_sensors, 0);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("sensor_cfg");
	TCase *tc = tcase_create("cfg");

	tcase_add_test(tc, base_parses_with_defaults);
	tcase_add_test(tc, word_order_names);
	tcase_add_test(tc, mistakes_name_file_and_line);
	tcase_add_test(tc, example_and_print_round_trip);
	tcase_add_test(tc, no_sensors_is_fine);
	tcase_add_test(tc, probe_state_keys);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
