/* Register decoding: every type, word order, sign and wrap, against byte patterns written out
 * by hand and against libmodbus's own float getters; encoding round trips; stroke and NaN;
 * sample statistics and the spread limit. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <modbus/modbus.h>

#include <headcal/hc_sensor.h>

static struct hc_sensor_format fmt(enum hc_reg_type t, enum hc_word_order o)
{
	struct hc_sensor_format f = {.type = t, .order = o, .scale = 1, .offset = 0};
	return f;
}

static double raw(enum hc_reg_type t, enum hc_word_order o, uint16_t r0, uint16_t r1)
{
	struct hc_sensor_format f = fmt(t, o);
	uint16_t r[2] = {r0, r1};
	return hc_sensor_raw(&f, r);
}

START_TEST(words)
{
	ck_assert_int_eq(hc_reg_type_words(HC_REG_INT16), 1);
	ck_assert_int_eq(hc_reg_type_words(HC_REG_UINT16), 1);
	ck_assert_int_eq(hc_reg_type_words(HC_REG_INT32), 2);
	ck_assert_int_eq(hc_reg_type_words(HC_REG_UINT32), 2);
	ck_assert_int_eq(hc_reg_type_words(HC_REG_FLOAT32), 2);
}
END_TEST

START_TEST(sixteen_bit_sign_and_wrap)
{
	ck_assert_double_eq(raw(HC_REG_INT16, HC_ORDER_ABCD, 0x8000, 0), -32768);
	ck_assert_double_eq(raw(HC_REG_INT16, HC_ORDER_ABCD, 0xFFFF, 0), -1);
	ck_assert_double_eq(raw(HC_REG_INT16, HC_ORDER_ABCD, 0x7FFF, 0), 32767);
	ck_assert_double_eq(raw(HC_REG_UINT16, HC_ORDER_ABCD, 0x8000, 0), 32768);
	ck_assert_double_eq(raw(HC_REG_UINT16, HC_ORDER_ABCD, 0xFFFF, 0), 65535);
	/* the word order has no effect on one register */
	ck_assert_double_eq(raw(HC_REG_INT16, HC_ORDER_DCBA, 0x1234, 0x5678), 0x1234);
}
END_TEST

START_TEST(thirty_two_bit_orders)
{
	/* 0x12345678 = bytes A=12 B=34 C=56 D=78 */
	ck_assert_double_eq(raw(HC_REG_UINT32, HC_ORDER_ABCD, 0x1234, 0x5678), 0x12345678);
	ck_assert_double_eq(raw(HC_REG_UINT32, HC_ORDER_CDAB, 0x5678, 0x1234), 0x12345678);
	ck_assert_double_eq(raw(HC_REG_UINT32, HC_ORDER_BADC, 0x3412, 0x7856), 0x12345678);
	ck_assert_double_eq(raw(HC_REG_UINT32, HC_ORDER_DCBA, 0x7856, 0x3412), 0x12345678);
	/* sign: -2 = FFFFFFFE; wrap of the unsigned type */
	ck_assert_double_eq(raw(HC_REG_INT32, HC_ORDER_ABCD, 0xFFFF, 0xFFFE), -2);
	ck_assert_double_eq(raw(HC_REG_INT32, HC_ORDER_CDAB, 0xFFFE, 0xFFFF), -2);
	ck_assert_double_eq(raw(HC_REG_INT32, HC_ORDER_ABCD, 0x8000, 0x0000), -2147483648.0);
	ck_assert_double_eq(raw(HC_REG_UINT32, HC_ORDER_ABCD, 0xFFFF, 0xFFFF), 4294967295.0);
	ck_assert_double_eq(raw(HC_REG_INT32, HC_ORDER_ABCD, 0x0001, 0x0000), 65536);
	/* 1.5f = 3FC00000 */
	ck_assert_double_eq(raw(HC_REG_FLOAT32, HC_ORDER_ABCD, 0x3FC0, 0x0000), 1.5);
	ck_assert_double_eq(raw(HC_REG_FLOAT32, HC_ORDER_CDAB, 0x0000, 0x3FC0), 1.5);
	ck_assert_double_eq(raw(HC_REG_FLOAT32, HC_ORDER_BADC, 0xC03F, 0x0000), 1.5);
	ck_assert_double_eq(raw(HC_REG_FLOAT32, HC_ORDER_DCBA, 0x0000, 0xC03F), 1.5);
	ck_assert_double_eq(raw(HC_REG_FLOAT32, HC_ORDER_ABCD, 0xC120, 0x0000), -10.0);
}
END_TEST

/* libmodbus's getters (correct in 3.1.6; its float setters are not) as an independent peer. */
START_TEST(floats_agree_with_libmodbus)
{
	unsigned seed = 12345;
	int i;

	for (i = 0; i < 20000; i++) {
		uint16_t r[2];
		double ours;
		float theirs;
		int o;

		seed = seed * 1103515245u + 12345u;
		r[0] = (uint16_t)(seed >> 8);
		seed = seed * 1103515245u + 12345u;
		r[1] = (uint16_t)(seed >> 8);
		for (o = HC_ORDER_ABCD; o <= HC_ORDER_DCBA; o++) {
			ours = raw(HC_REG_FLOAT32, o, r[0], r[1]);
			theirs = o == HC_ORDER_ABCD   ? modbus_get_float_abcd(r)
				 : o == HC_ORDER_CDAB ? modbus_get_float_cdab(r)
				 : o == HC_ORDER_BADC ? modbus_get_float_badc(r)
						      : modbus_get_float_dcba(r);
			if (isnan(theirs))
				ck_assert(isnan(ours));
			else
				ck_assert_msg(ours == (double)theirs,
					      "%04x %04x order %d: %g vs %g", r[0], r[1], o, ours,
					      (double)theirs);
		}
	}
}
END_TEST

START_TEST(encode_round_trip)
{
	static const double values[] = {0, 1, -1, 1234, -32768, 32767, 65535, 1e6, -1e6, 0.5e-3};
	int t, o, i;

	for (t = HC_REG_INT16; t <= HC_REG_FLOAT32; t++)
		for (o = HC_ORDER_ABCD; o <= HC_ORDER_DCBA; o++)
			for (i = 0; i < (int)(sizeof(values) / sizeof(values[0])); i++) {
				struct hc_sensor_format f = fmt(t, o);
				uint16_t r[2] = {0, 0};
				int rc = hc_sensor_raw_encode(&f, values[i], r);
				double want = t == HC_REG_FLOAT32 ? (double)(float)values[i]
								  : nearbyint(values[i]);
				if (rc == -ERANGE)
					continue; /* checked below */
				ck_assert_int_eq(rc, 0);
				ck_assert_double_eq(hc_sensor_raw(&f, r), want);
			}
}
END_TEST

START_TEST(encode_limits)
{
	struct hc_sensor_format f = fmt(HC_REG_INT16, HC_ORDER_ABCD);
	uint16_t r[2];

	ck_assert_int_eq(hc_sensor_raw_encode(&f, 32767.4, r), 0);
	ck_assert_int_eq(r[0], 0x7FFF);
	ck_assert_int_eq(hc_sensor_raw_encode(&f, 32768, r), -ERANGE);
	ck_assert_int_eq(hc_sensor_raw_encode(&f, -32769, r), -ERANGE);
	ck_assert_int_eq(hc_sensor_raw_encode(&f, NAN, r), -EDOM);
	f.type = HC_REG_UINT16;
	ck_assert_int_eq(hc_sensor_raw_encode(&f, -1, r), -ERANGE);
	f.type = HC_REG_UINT32;
	ck_assert_int_eq(hc_sensor_raw_encode(&f, 4294967296.0, r), -ERANGE);
	f.type = HC_REG_INT32;
	ck_assert_int_eq(hc_sensor_raw_encode(&f, -2147483648.0, r), 0);
	ck_assert_int_eq(r[0], 0x8000);
	ck_assert_int_eq(r[1], 0x0000);
	f.type = HC_REG_FLOAT32;
	ck_assert_int_eq(hc_sensor_raw_encode(&f, 1e39, r), -ERANGE);
	ck_assert_int_eq(hc_sensor_raw_encode(&f, NAN, r), 0);
	ck_assert(isnan(hc_sensor_raw(&f, r)));
}
END_TEST

static struct hc_sensor_cfg gauge(void)
{
	struct hc_sensor_cfg s;

	memset(&s, 0, sizeof(s));
	s.fmt = fmt(HC_REG_INT32, HC_ORDER_CDAB);
	s.fmt.scale = 1e-6; /* micrometre counts */
	s.fmt.offset = -0.005;
	s.direction = -1;
	s.stroke_min = 0;
	s.stroke = 0.010;
	return s;
}

START_TEST(decode_to_axis)
{
	struct hc_sensor_cfg s = gauge();
	struct hc_sensor_reading rd;
	uint16_t r[2] = {0x1A0A, 0x0000}; /* CDAB: 0x00001A0A = 6666 um */

	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), 0);
	ck_assert_double_eq(rd.raw, 6666);
	ck_assert_double_eq_tol(rd.device_m, 0.006666, 1e-15);
	ck_assert_double_eq_tol(rd.m, 0.001666, 1e-15);
	ck_assert_double_eq_tol(rd.axis_m, -0.001666, 1e-15);
	/* encode gives the same registers back from metres */
	memset(r, 0, sizeof(r));
	ck_assert_int_eq(hc_sensor_encode(&s.fmt, 0.001666, r), 0);
	ck_assert_int_eq(r[0], 0x1A0A);
	ck_assert_int_eq(r[1], 0x0000);
}
END_TEST

START_TEST(decode_stroke_and_nan)
{
	struct hc_sensor_cfg s = gauge();
	struct hc_sensor_reading rd;
	uint16_t r[2];

	/* both ends of the stroke are in, one count beyond is out */
	hc_sensor_encode(&s.fmt, 0.010 + s.fmt.offset, r);
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), 0);
	hc_sensor_encode(&s.fmt, 0.0 + s.fmt.offset, r);
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), 0);
	hc_sensor_encode(&s.fmt, 0.010001 + s.fmt.offset, r);
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), -ERANGE);
	ck_assert_double_eq_tol(rd.device_m, 0.010001, 1e-12); /* still filled */
	hc_sensor_encode(&s.fmt, -0.000001 + s.fmt.offset, r);
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), -ERANGE);
	s.fmt.type = HC_REG_FLOAT32;
	s.fmt.scale = 1e-3; /* float in mm */
	r[0] = 0x0000;
	r[1] = 0x7FC0; /* CDAB quiet NaN */
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), -EDOM);
	r[1] = 0x7F80; /* +inf */
	ck_assert_int_eq(hc_sensor_decode(&s, r, &rd), -EDOM);
}
END_TEST

START_TEST(stats_and_spread)
{
	const double v[] = {0.001000, 0.001004, 0.000998, 0.001002};
	struct hc_sensor_sample st;

	ck_assert_int_eq(hc_sensor_stats(v, 4, -1, 10e-6, &st), 0);
	ck_assert_int_eq(st.n, 4);
	ck_assert_double_eq_tol(st.mean, 0.001001, 1e-15);
	ck_assert_double_eq_tol(st.min, 0.000998, 1e-15);
	ck_assert_double_eq_tol(st.max, 0.001004, 1e-15);
	ck_assert_double_eq_tol(st.spread, 6e-6, 1e-15);
	ck_assert_double_eq_tol(st.axis_m, -0.001001, 1e-15);
	/* sample stddev of {-1, 3, -3, 1} um = sqrt(20/3) um */
	ck_assert_double_eq_tol(st.stddev, sqrt(20.0 / 3) * 1e-6, 1e-15);
	ck_assert_int_eq(hc_sensor_stats(v, 4, 1, 5e-6, &st), -ERANGE);
	ck_assert_double_eq_tol(st.spread, 6e-6, 1e-15);
	ck_assert_int_eq(hc_sensor_stats(v, 1, 1, 1e-9, &st), 0);
	ck_assert_double_eq(st.stddev, 0);
	ck_assert_int_eq(hc_sensor_stats(v, 0, 1, 1e-9, &st), -EINVAL);
}
END_TEST

START_TEST(names)
{
	ck_assert_str_eq(hc_reg_type_name(HC_REG_FLOAT32), "float32");
	ck_assert_str_eq(hc_reg_kind_name(HC_REG_INPUT), "input");
	ck_assert_str_eq(hc_word_order_name(HC_ORDER_CDAB), "CDAB");
}
END_TEST

int main(void)
{
	Suite *s = suite_create("sensor_decode");
	TCase *tc = tcase_create("decode");

	tcase_add_test(tc, words);
	tcase_add_test(tc, sixteen_bit_sign_and_wrap);
	tcase_add_test(tc, thirty_two_bit_orders);
	tcase_add_test(tc, floats_agree_with_libmodbus);
	tcase_add_test(tc, encode_round_trip);
	tcase_add_test(tc, encode_limits);
	tcase_add_test(tc, decode_to_axis);
	tcase_add_test(tc, decode_stroke_and_nan);
	tcase_add_test(tc, stats_and_spread);
	tcase_add_test(tc, names);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
