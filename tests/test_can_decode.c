/* Pure CAN decoding: raw mappings (every width, byte order, sign), the unwrap of single- and
 * multi-turn encoders, filters, error frames, CANopen SDO/heartbeat/NMT frames, all against
 * frames written as candump records. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <linux/can/error.h>

#include "hc_can.h"
#include "hc_canopen.h"
#include <headcal/hc_can_cfg.h>

#include "can_frames.h"

#define DEG (M_PI / 180.0)

static int64_t extract(const char *rec, int off, int bits, int big, int sgn)
{
	struct can_frame f = frame_of(rec);
	struct hc_raw_map m = {.can_id = f.can_id,
			       .byte_offset = off,
			       .width_bits = bits,
			       .big_endian = big,
			       .is_signed = sgn};
	int64_t v = 0;

	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), 0);
	return v;
}

START_TEST(raw_fixed_cases)
{
	const char *r = "1A0#0102030405060708";

	ck_assert_int_eq(extract(r, 0, 8, 0, 0), 0x01);
	ck_assert_int_eq(extract(r, 1, 16, 0, 0), 0x0302);
	ck_assert_int_eq(extract(r, 1, 16, 1, 0), 0x0203);
	ck_assert_int_eq(extract(r, 2, 24, 0, 0), 0x050403);
	ck_assert_int_eq(extract(r, 2, 24, 1, 0), 0x030405);
	ck_assert_int_eq(extract(r, 0, 32, 0, 0), 0x04030201);
	ck_assert_int_eq(extract(r, 4, 32, 1, 0), 0x05060708);
	ck_assert(extract(r, 0, 64, 0, 0) == (int64_t)0x0807060504030201LL);
	ck_assert(extract(r, 0, 64, 1, 0) == (int64_t)0x0102030405060708LL);
	/* 12 bits: the low 12 of the two bytes in the given order */
	ck_assert_int_eq(extract("1A0#34F2", 0, 12, 0, 0), 0x234);
	ck_assert_int_eq(extract("1A0#F234", 0, 12, 1, 0), 0x234);
	ck_assert_int_eq(extract("1A0#FF0F", 0, 12, 0, 1), -1);
	ck_assert_int_eq(extract("1A0#FF07", 0, 12, 0, 1), 0x7ff);
	/* sign */
	ck_assert_int_eq(extract("1A0#00000000000000F0", 7, 8, 0, 1), -16);
	ck_assert_int_eq(extract("1A0#00000000000000F0", 7, 8, 0, 0), 0xf0);
	ck_assert_int_eq(extract("1A0#FEFF", 0, 16, 0, 1), -2);
	ck_assert_int_eq(extract("1A0#FFFE", 0, 16, 1, 1), -2);
	ck_assert_int_eq(extract("1A0#00000080", 0, 32, 0, 1), INT32_MIN);
	ck_assert(extract("1A0#FFFFFFFFFFFFFFFF", 0, 64, 0, 1) == -1);
	/* CANopen 6004h in TPDO1 of node 2: 0x00012345 little-endian */
	ck_assert_int_eq(extract("182#45230100", 0, 32, 0, 0), 0x12345);
}
END_TEST

START_TEST(raw_rejects)
{
	struct hc_raw_map m = {.can_id = 0x1a0, .byte_offset = 2, .width_bits = 32};
	struct can_frame f = frame_of("1A0#010203");
	int64_t v;

	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), -EINVAL); /* dlc 3 < 2 + 4 */
	f = frame_of("1A1#0102030405060708");
	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), -EINVAL); /* other id */
	f = frame_of("1A0#R");
	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), -EINVAL); /* remote request */
	m.can_id = 0x1a0 | CAN_EFF_FLAG;
	f = frame_of("1A0#0102030405060708");
	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), -EINVAL); /* 11-bit id, 29-bit map */
	f = frame_of("000001A0#0102030405060708");
	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), 0);
	ck_assert_int_eq(v, 0x06050403);
	m.byte_offset = 6;
	ck_assert_int_eq(hc_raw_extract(&m, &f, &v), -EINVAL); /* runs past byte 7 */
}
END_TEST

/* Every width, order, sign and offset: insert a value, compare the bytes with an independent
 * construction, and extract it back. */
START_TEST(raw_all_widths)
{
	int bits, big, sgn, off;

	for (bits = 1; bits <= 64; bits++)
		for (big = 0; big <= 1; big++)
			for (sgn = 0; sgn <= 1; sgn++)
				for (off = 0; off + (bits + 7) / 8 <= 8; off++) {
					struct hc_raw_map m = {.can_id = 0x123,
							       .byte_offset = off,
							       .width_bits = bits,
							       .big_endian = big,
							       .is_signed = sgn};
					int nb = (bits + 7) / 8, i;
					uint64_t mask = bits == 64 ? ~0ull : (1ull << bits) - 1;
					uint64_t u = (0x9e3779b97f4a7c15ull *
						      (uint64_t)(bits * 4 + big * 2 + sgn + 1)) &
						     mask;
					int64_t want = (int64_t)u, got;
					struct can_frame f;

					if (sgn && bits < 64 && (u >> (bits - 1)) & 1)
						want = (int64_t)(u | ~mask);
					memset(&f, 0, sizeof(f));
					hc_raw_insert(&m, &f, want);
					ck_assert_int_eq(f.can_dlc, off + nb);
					for (i = 0; i < nb; i++) {
						int sh = big ? 8 * (nb - 1 - i) : 8 * i;
						ck_assert_int_eq(f.data[off + i],
								 (uint8_t)(u >> sh));
					}
					ck_assert_int_eq(hc_raw_extract(&m, &f, &got), 0);
					ck_assert_msg(got == want,
						      "bits %d big %d signed %d off %d", bits, big,
						      sgn, off);
				}
}
END_TEST

static struct hc_encoder_cfg rotary(double cpr, uint32_t turns)
{
	struct hc_encoder_cfg c;

	hc_encoder_canopen_defaults(&c, "q2", 2, cpr, turns);
	return c;
}

START_TEST(unwrap_single_turn)
{
	struct hc_encoder_cfg c = rotary(4096, 1);
	struct hc_enc_state s = {0};
	const int64_t seq[] = {4090, 4095, 2, 10, 4000, 100};
	/* without joint limits a single-turn value starts in (-pi, pi] */
	const double want[] = {-6, -1, 2, 10, -96, 100};
	size_t i;

	for (i = 0; i < 6; i++) {
		double v = hc_enc_update(&c, &s, seq[i]);
		ck_assert_double_eq_tol(v, want[i] / 4096 * 2 * M_PI, 1e-12);
	}
	ck_assert_int_eq((int)s.wraps, 3);
	ck_assert_int_eq(s.out_of_range, 0);
	hc_enc_update(&c, &s, 4096);
	ck_assert_int_eq(s.out_of_range, 1);
}
END_TEST

START_TEST(unwrap_multiturn_direction_offset)
{
	struct hc_encoder_cfg c = rotary(8192, 16); /* range 131072 */
	struct hc_enc_state s = {0};
	double v;

	c.direction = -1;
	c.offset = 10 * DEG;
	/* 15.5 turns on a 16-turn count: without limits the first sample is taken in
	 * (-8, 8] turns, here -15.5 + 16 = 0.5 turn (plus the offset) */
	v = hc_enc_update(&c, &s, 131072 - 4096);
	ck_assert_double_eq_tol(v, 0.5 * 2 * M_PI + 10 * DEG, 1e-9);
	v = hc_enc_update(&c, &s, 4096); /* crosses the multi-turn wrap forward by 1 turn */
	ck_assert_double_eq_tol(v, -0.5 * 2 * M_PI + 10 * DEG, 1e-9);
	/* a step of more than half the range is taken the short way round */
	v = hc_enc_update(&c, &s, 4096 + 65535);
	ck_assert_double_eq_tol(v, -(0.5 + 65535.0 / 8192) * 2 * M_PI + 10 * DEG, 1e-9);
}
END_TEST

START_TEST(first_sample_inside_limits)
{
	struct hc_encoder_cfg c = rotary(4096, 1);
	struct hc_enc_state s = {0};
	double v;

	c.min = -140 * DEG;
	c.max = 140 * DEG;
	v = hc_enc_update(&c, &s, 3500); /* 307.6 deg -> -52.4 deg */
	ck_assert_double_eq_tol(v, (3500.0 / 4096 * 360 - 360) * DEG, 1e-9);
	v = hc_enc_update(&c, &s, 100); /* forward across the wrap, continuous */
	ck_assert_double_eq_tol(v, (4196.0 / 4096 * 360 - 360) * DEG, 1e-9);
	c.unwrap = 0;
	memset(&s, 0, sizeof(s));
	v = hc_enc_update(&c, &s, 3500);
	ck_assert_double_eq_tol(v, 3500.0 / 4096 * 360 * DEG, 1e-9);
}
END_TEST

/* An unsigned multi-turn count just below the encoder's zero is a small negative angle, not
 * nearly the whole range ahead: the first sample is taken inside the joint's limits modulo
 * the range, then followed continuously. */
START_TEST(first_multiturn_sample_inside_limits)
{
	struct hc_encoder_cfg c = rotary(8192, 4096); /* 25-bit count, range 33554432 */
	struct hc_enc_state s = {0};
	double v;

	c.min = -140 * DEG;
	c.max = 140 * DEG;
	v = hc_enc_update(&c, &s, 33554432 - 45); /* -2 deg minus a little */
	ck_assert_double_eq_tol(v, -45.0 / 8192 * 2 * M_PI, 1e-12);
	v = hc_enc_update(&c, &s, 100); /* forward across the count's wrap */
	ck_assert_double_eq_tol(v, 100.0 / 8192 * 2 * M_PI, 1e-12);
	/* a multi-turn count knows the turn: with limits [100, 260] deg a count of -90 deg
	 * stays -90 deg (outside; the nearest the limits modulo the range), 225 deg stays */
	c.min = 100 * DEG;
	c.max = 260 * DEG;
	memset(&s, 0, sizeof(s));
	v = hc_enc_update(&c, &s, 33554432 - 2048);
	ck_assert_double_eq_tol(v, -90 * DEG, 1e-12);
	memset(&s, 0, sizeof(s));
	v = hc_enc_update(&c, &s, 5120);
	ck_assert_double_eq_tol(v, 225 * DEG, 1e-12);
	/* a joint that turns several times stays where the count says, inside the limits */
	c.min = -1000 * DEG;
	c.max = 1000 * DEG;
	memset(&s, 0, sizeof(s));
	v = hc_enc_update(&c, &s, 2 * 8192 + 4096); /* 2.5 turns = 900 deg */
	ck_assert_double_eq_tol(v, 900 * DEG, 1e-9);
	memset(&s, 0, sizeof(s));
	v = hc_enc_update(&c, &s, 33554432 - 2 * 8192 - 4096); /* -900 deg */
	ck_assert_double_eq_tol(v, -900 * DEG, 1e-9);
}
END_TEST

START_TEST(linear_and_signed_raw)
{
	struct hc_encoder_cfg c = rotary(1, 1);
	struct hc_enc_state s = {0};

	c.kind = HC_ENC_RAW;
	c.prismatic = 1;
	c.counts_per_unit = 1e6; /* 1 um counts */
	c.range = 0;
	c.offset = 0.25;
	ck_assert_double_eq_tol(hc_enc_update(&c, &s, -12345), 0.25 - 0.012345, 1e-12);
	ck_assert_double_eq_tol(hc_enc_update(&c, &s, 2000000), 2.25, 1e-12);
	ck_assert_int_eq((int)s.wraps, 0);
	/* a signed single-turn encoder (-2048..2047) wraps as well */
	c = rotary(4096, 1);
	memset(&s, 0, sizeof(s));
	hc_enc_update(&c, &s, 2040);
	ck_assert_double_eq_tol(hc_enc_update(&c, &s, -2040), 2056.0 / 4096 * 2 * M_PI, 1e-12);
}
END_TEST

START_TEST(filters)
{
	struct can_filter f[] = {
	    {.can_id = 0x182, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
	    {.can_id = 0x700, .can_mask = 0x780}, /* all heartbeats */
	};
	struct can_filter inv = {.can_id = 0x080 | CAN_INV_FILTER, .can_mask = CAN_SFF_MASK};

	ck_assert(hc_can_filters_match(f, 2, 0, 0x182));
	ck_assert(!hc_can_filters_match(f, 2, 0, 0x183));
	ck_assert(!hc_can_filters_match(f, 2, 0, 0x182 | CAN_RTR_FLAG));
	ck_assert(!hc_can_filters_match(f, 2, 0, 0x182 | CAN_EFF_FLAG));
	ck_assert(hc_can_filters_match(f, 2, 0, 0x705));
	ck_assert(hc_can_filters_match(f, 2, 0, 0x77f));
	ck_assert(!hc_can_filters_match(f, 2, 0, 0x680));
	ck_assert(hc_can_filters_match(NULL, 0, 0, 0x123));
	ck_assert(!hc_can_filter_match(&inv, 0x080));
	ck_assert(hc_can_filter_match(&inv, 0x081));
	/* error frames pass the error mask only */
	ck_assert(!hc_can_filters_match(NULL, 0, 0, CAN_ERR_FLAG | CAN_ERR_BUSOFF));
	ck_assert(hc_can_filters_match(f, 2, CAN_ERR_BUSOFF, CAN_ERR_FLAG | CAN_ERR_BUSOFF));
	ck_assert(!hc_can_filters_match(f, 2, CAN_ERR_CRTL, CAN_ERR_FLAG | CAN_ERR_BUSOFF));
}
END_TEST

START_TEST(error_frames)
{
	struct can_frame f = frame_of("20000040#0000000000000000"); /* CAN_ERR_BUSOFF */
	struct hc_can_err e;
	char buf[256];

	ck_assert_int_eq(hc_can_err_decode(&f, &e), 0);
	ck_assert_int_eq(e.bus_off, 1);
	ck_assert_ptr_nonnull(strstr(hc_can_err_describe(&e, buf, sizeof(buf)), "bus-off"));
	/* controller: rx error passive (data[1] = 0x10), with error counters */
	f = frame_of("20000204#0010000000008890");
	ck_assert_int_eq(hc_can_err_decode(&f, &e), 0);
	ck_assert_int_eq(e.passive, 1);
	ck_assert_int_eq(e.tx_errors, 0x88);
	ck_assert_int_eq(e.rx_errors, 0x90);
	hc_can_err_describe(&e, buf, sizeof(buf));
	ck_assert_msg(strstr(buf, "rx error passive") && strstr(buf, "tx 136 rx 144"), "%s", buf);
	/* protocol violation: stuff error */
	f = frame_of("20000008#0000040000000000");
	hc_can_err_decode(&f, &e);
	ck_assert_ptr_nonnull(strstr(hc_can_err_describe(&e, buf, sizeof(buf)), "stuffing"));
	f = frame_of("080#");
	ck_assert_int_eq(hc_can_err_decode(&f, &e), -EINVAL);
}
END_TEST

START_TEST(sdo_answers)
{
	struct hc_sdo_answer a;
	struct can_frame f;

	/* recorded answers of an encoder (node 5): 6001h = 8192, 6002h = 33554432 */
	f = frame_of("585#4301600000200000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_int_eq(a.node, 5);
	ck_assert_int_eq(a.index, 0x6001);
	ck_assert_uint_eq(a.value, 8192);
	ck_assert_int_eq(a.size, 4);
	f = frame_of("585#4302600000000002");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_uint_eq(a.value, 33554432);
	/* sizes 1..3 (n bits), and size not indicated (0x42) */
	f = frame_of("585#4F00100096AABBCC");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_int_eq(a.size, 1);
	ck_assert_uint_eq(a.value, 0x96);
	f = frame_of("585#4B00100096010000");
	hc_co_sdo_parse(&f, &a);
	ck_assert_int_eq(a.size, 2);
	ck_assert_uint_eq(a.value, 0x0196);
	f = frame_of("585#4700100096010203");
	hc_co_sdo_parse(&f, &a);
	ck_assert_int_eq(a.size, 3);
	ck_assert_uint_eq(a.value, 0x020196);
	f = frame_of("585#4200100096010200");
	hc_co_sdo_parse(&f, &a);
	ck_assert_int_eq(a.size, 4);
	/* abort: object does not exist */
	f = frame_of("585#8003600000000206");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_int_eq(a.aborted, 1);
	ck_assert_uint_eq(a.abort_code, 0x06020000);
	ck_assert_str_eq(hc_co_sdo_abort_name(a.abort_code),
			 "object does not exist in the object dictionary");
	ck_assert_str_eq(hc_co_sdo_abort_name(0x05040000), "SDO protocol timed out");
	ck_assert_str_eq(hc_co_sdo_abort_name(0x12345678), "unknown abort code");
	/* a download answer (1017h written): no value */
	f = frame_of("585#6017100000000000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_int_eq(a.downloaded, 1);
	ck_assert_int_eq(a.aborted, 0);
	ck_assert_int_eq(a.index, 0x1017);
	/* segmented upload initiate, a download segment's answer: not expedited */
	f = frame_of("585#4108100004000000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), -ENOTSUP);
	f = frame_of("585#3000000000000000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), -ENOTSUP);
	/* not an answer: a request, short frame */
	f = frame_of("605#4001600000000000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), -EINVAL);
	f = frame_of("585#43016000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), -EINVAL);
}
END_TEST

START_TEST(builders)
{
	struct can_frame f;
	struct hc_sdo_answer a;
	int node, state;

	hc_co_nmt_frame(&f, HC_NMT_START, 2);
	expect_frame(&f, "000#0102");
	/* expedited downloads: 1017h = 25 ms (2 bytes), 1800h:01 = 0x80000182 (4 bytes) */
	hc_co_sdo_download_request(&f, 2, 0x1017, 0, 25, 2);
	expect_frame(&f, "602#2B17100019000000");
	hc_co_sdo_download_request(&f, 2, 0x1800, 1, 0x80000182, 4);
	expect_frame(&f, "602#2300180182010080");
	hc_co_sdo_download_request(&f, 2, 0x1800, 2, 1, 1);
	expect_frame(&f, "602#2F00180201000000");
	hc_co_sdo_download_answer(&f, 2, 0x1800, 2);
	expect_frame(&f, "582#6000180200000000");
	ck_assert_str_eq(hc_co_device_type_name(0x00020196),
			 "CiA 406 multi-turn absolute rotary encoder");
	ck_assert_str_eq(hc_co_device_type_name(0x00080196), "CiA 406 absolute linear encoder");
	ck_assert_str_eq(hc_co_device_type_name(0x00010192), "not a CiA 406 device");
	hc_co_nmt_frame(&f, HC_NMT_RESET_NODE, 0);
	expect_frame(&f, "000#8100");
	hc_co_sync_frame(&f);
	expect_frame(&f, "080#");
	hc_co_sdo_upload_request(&f, 2, 0x6001, 0);
	expect_frame(&f, "602#4001600000000000");
	hc_co_sdo_upload_answer(&f, 2, 0x6002, 0, 0x01000000, 4);
	expect_frame(&f, "582#4302600000000001");
	hc_co_sdo_upload_answer(&f, 2, 0x1001, 0, 0x12345, 1);
	expect_frame(&f, "582#4F01100045000000");
	ck_assert_int_eq(hc_co_sdo_parse(&f, &a), 0);
	ck_assert_uint_eq(a.value, 0x45);
	hc_co_sdo_abort_frame(&f, 2, 1, 0x6003, 0, HC_SDO_ABORT_NO_OBJECT);
	expect_frame(&f, "582#8003600000000206");
	hc_co_heartbeat_frame(&f, 3, HC_NMT_OPERATIONAL);
	expect_frame(&f, "703#05");
	f = frame_of("703#85"); /* node-guarding toggle bit set */
	ck_assert_int_eq(hc_co_heartbeat_parse(&f, &node, &state), 0);
	ck_assert_int_eq(node, 3);
	ck_assert_int_eq(state, HC_NMT_OPERATIONAL);
	f = frame_of("703#7F");
	hc_co_heartbeat_parse(&f, &node, &state);
	ck_assert_str_eq(hc_co_nmt_state_name(state), "pre-operational");
	f = frame_of("703#0500");
	ck_assert_int_eq(hc_co_heartbeat_parse(&f, &node, &state), -EINVAL);
	ck_assert_str_eq(hc_co_nmt_state_name(0), "boot-up");
	ck_assert_str_eq(hc_co_nmt_state_name(-1), "unknown");
}
END_TEST

static Suite *suite(void)
{
	Suite *s = suite_create("can_decode");
	TCase *t = tcase_create("pure");

	tcase_add_test(t, raw_fixed_cases);
	tcase_add_test(t, raw_rejects);
	tcase_add_test(t, raw_all_widths);
	tcase_add_test(t, unwrap_single_turn);
	tcase_add_test(t, unwrap_multiturn_direction_offset);
	tcase_add_test(t, first_sample_inside_limits);
	tcase_add_test(t, first_multiturn_sample_inside_limits);
	tcase_add_test(t, linear_and_signed_raw);
	tcase_add_test(t, filters);
	tcase_add_test(t, error_frames);
	tcase_add_test(t, sdo_answers);
	tcase_add_test(t, builders);
	suite_add_tcase(s, t);
	return s;
}

int main(void)
{
	return harness_run_suite(suite());
}
