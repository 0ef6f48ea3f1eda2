/* hc_lcm_check and the checked decoders: real messages from the generated encoder pass and
 * decode; every malformed form that crashes or leaks in LCM's generated decoder is refused
 * before it gets there (negative, zero and oversized string lengths, unterminated strings,
 * a NUL inside a string, a negative or oversized array count, truncation at every byte,
 * trailing bytes), and a refused message leaves the output zeroed. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "hc_lcm_check.h"
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_move_request_t.h>

static int enc_command(uint8_t *buf, int cap, const char *robot, int8_t naxes)
{
	int8_t axes[2] = {HEADCAL_COMMAND_T_AXIS_X, HEADCAL_COMMAND_T_AXIS_Y};
	headcal_command_t c = {.utime = 1765584000000000,
			       .robot = (char *)robot,
			       .request_id = 42,
			       .command = HEADCAL_COMMAND_T_START,
			       .repeats = 3,
			       .mode = HEADCAL_COMMAND_T_MODE_HOLD,
			       .num_axes = naxes,
			       .axes = axes};
	int n = headcal_command_t_encode(buf, 0, cap, &c);

	ck_assert_int_eq(n, headcal_command_t_encoded_size(&c));
	return n;
}

static int enc_status(uint8_t *buf, int cap, const char *robot, const char *msg)
{
	headcal_move_status_t s = {.utime = 5,
				   .robot = (char *)robot,
				   .seq = 7,
				   .status = HEADCAL_MOVE_STATUS_T_FAILED,
				   .message = (char *)msg};
	int n = headcal_move_status_t_encode(buf, 0, cap, &s);

	ck_assert_int_eq(n, headcal_move_status_t_encoded_size(&s));
	return n;
}

static void put_be32(uint8_t *p, int32_t v)
{
	p[0] = (uint8_t)((uint32_t)v >> 24);
	p[1] = (uint8_t)((uint32_t)v >> 16);
	p[2] = (uint8_t)((uint32_t)v >> 8);
	p[3] = (uint8_t)v;
}

START_TEST(real_messages_pass_and_decode)
{
	uint8_t buf[256];
	headcal_command_t c;
	headcal_move_status_t s;
	int n, k;

	for (k = 0; k <= 2; k++) {
		n = enc_command(buf, sizeof(buf), k == 1 ? "" : "scara1", (int8_t)k);
		ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)n), 0);
		ck_assert_int_eq(hc_lcm_decode_command(buf, (size_t)n, &c), 0);
		ck_assert_str_eq(c.robot, k == 1 ? "" : "scara1");
		ck_assert_int_eq(c.num_axes, k);
		ck_assert_int_eq(c.request_id, 42);
		if (k == 2)
			ck_assert_int_eq(c.axes[1], HEADCAL_COMMAND_T_AXIS_Y);
		headcal_command_t_decode_cleanup(&c);
	}
	n = enc_status(buf, sizeof(buf), "scara1", "joint 2 following error");
	ck_assert_int_eq(hc_lcm_decode_move_status(buf, (size_t)n, &s), 0);
	ck_assert_str_eq(s.message, "joint 2 following error");
	ck_assert_int_eq(s.seq, 7);
	headcal_move_status_t_decode_cleanup(&s);
	/* the wrong type: same shape up to the fingerprint, which the decoder refuses */
	n = enc_status(buf, sizeof(buf), "scara1", "");
	ck_assert_int_lt(hc_lcm_decode_command(buf, (size_t)n, &c), 0);
	ck_assert_ptr_null(c.robot);
}
END_TEST

/* The robot string's length field sits after the fingerprint and utime: bytes 16..19. */
START_TEST(bad_strings_refused)
{
	static const int32_t lengths[] = {-1, INT32_MIN, 0, 1000, 6, 2};
	uint8_t buf[256], bad[256];
	headcal_command_t c;
	int n = enc_command(buf, sizeof(buf), "scara1", 2), k;

	for (k = 0; k < (int)(sizeof(lengths) / sizeof(lengths[0])); k++) {
		memcpy(bad, buf, (size_t)n);
		put_be32(bad + 16, lengths[k]);
		ck_assert_msg(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, bad, (size_t)n) == -EBADMSG,
			      "length %d passed", lengths[k]);
		ck_assert_int_eq(hc_lcm_decode_command(bad, (size_t)n, &c), -EBADMSG);
		ck_assert_ptr_null(c.robot);
	}
	/* unterminated (the NUL replaced), and a NUL inside */
	memcpy(bad, buf, (size_t)n);
	bad[20 + 6] = 'x';
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, bad, (size_t)n), -EBADMSG);
	memcpy(bad, buf, (size_t)n);
	bad[20 + 2] = '\0';
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, bad, (size_t)n), -EBADMSG);
}
END_TEST

START_TEST(bad_counts_truncation_trailing)
{
	uint8_t buf[256];
	headcal_command_t c;
	int n = enc_command(buf, sizeof(buf), "scara1", 2), cut;

	/* num_axes is the byte before the two axes */
	buf[n - 3] = (uint8_t)-1;
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)n), -EBADMSG);
	buf[n - 3] = 3;
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)n), -EBADMSG);
	buf[n - 3] = 2;
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)n), 0);
	for (cut = 0; cut < n; cut++) {
		ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)cut), -EBADMSG);
		ck_assert_int_eq(hc_lcm_decode_command(buf, (size_t)cut, &c), -EBADMSG);
		ck_assert_ptr_null(c.robot);
	}
	buf[n] = 0;
	ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_COMMAND, buf, (size_t)n + 1), -EBADMSG);
	ck_assert_int_eq(hc_lcm_check("hqz", buf, (size_t)n), -EINVAL);
	ck_assert_int_eq(hc_lcm_check("a", buf, 0), -EINVAL);
}
END_TEST

/* The layouts of the other received types match lcm-gen's encoder, with 0..3 joints; a cut
 * anywhere or a count past the end is refused. */
START_TEST(layouts_of_other_types)
{
	char *names[3] = {"q2", "q3", "q4"};
	double target[3] = {0.1, -0.2, 3.0};
	uint8_t buf[1024];
	int nj, n, cut;

	for (nj = 0; nj <= 3; nj++) {
		headcal_move_request_t r = {.utime = 1,
					    .robot = "scara1",
					    .seq = 9,
					    .num_joints = nj,
					    .joint_name = names,
					    .target = target};
		headcal_cycle_status_t c = {.utime = 2,
					    .robot = "scara1",
					    .request_id = 4,
					    .state = 3,
					    .state_name = "moving",
					    .step = 2,
					    .num_steps = 9,
					    .progress = 0.25,
					    .axis = 0,
					    .repeat = 1,
					    .reading = 1,
					    .station = 0.43,
					    .num_joints = nj,
					    .joint_name = names,
					    .target = target,
					    .message = "to the station",
					    .fault = 0,
					    .warning = "",
					    .drift = ""};
		headcal_move_request_t r2;
		headcal_cycle_status_t c2;

		n = headcal_move_request_t_encode(buf, 0, sizeof(buf), &r);
		ck_assert_int_gt(n, 0);
		ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_MOVE_REQUEST, buf, (size_t)n), 0);
		ck_assert_int_eq(hc_lcm_decode_move_request(buf, (size_t)n, &r2), 0);
		ck_assert_int_eq(r2.num_joints, nj);
		ck_assert_str_eq(r2.robot, "scara1");
		if (nj)
			ck_assert(r2.target[nj - 1] == target[nj - 1] &&
				  !strcmp(r2.joint_name[nj - 1], names[nj - 1]));
		headcal_move_request_t_decode_cleanup(&r2);
		for (cut = 0; cut < n; cut++) {
			ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_MOVE_REQUEST, buf, (size_t)cut),
					 -EBADMSG);
			ck_assert_int_eq(hc_lcm_decode_move_request(buf, (size_t)cut, &r2),
					 -EBADMSG);
			ck_assert(r2.robot == NULL && r2.joint_name == NULL);
		}
		buf[8 + 8 + 4 + 7 + 8 + 8 + 8 + 3] =
		    100; /* num_joints (big-endian int32, low byte) */
		ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_MOVE_REQUEST, buf, (size_t)n),
				 -EBADMSG);

		n = headcal_cycle_status_t_encode(buf, 0, sizeof(buf), &c);
		ck_assert_int_gt(n, 0);
		ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_CYCLE_STATUS, buf, (size_t)n), 0);
		ck_assert_int_eq(hc_lcm_decode_cycle_status(buf, (size_t)n, &c2), 0);
		ck_assert_str_eq(c2.message, "to the station");
		ck_assert_int_eq(c2.num_joints, nj);
		headcal_cycle_status_t_decode_cleanup(&c2);
		for (cut = 0; cut < n; cut++) {
			ck_assert_int_eq(hc_lcm_check(HC_LCM_LAYOUT_CYCLE_STATUS, buf, (size_t)cut),
					 -EBADMSG);
			ck_assert_int_eq(hc_lcm_decode_cycle_status(buf, (size_t)cut, &c2),
					 -EBADMSG);
			ck_assert(c2.robot == NULL && c2.message == NULL);
		}
	}
}
END_TEST

/* HC_LCM_CHECKED_HANDLER, as the CLI and headcal sim subscribe: a good message reaches the
 * typed handler, a malformed one (the 38-byte negative string length of fuzz bug 1) is counted
 * and never decoded. Over LCM's in-process memq:// provider. */
static long bad_seen;
static int good_seen;

static void on_move(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		    void *user)
{
	(void)rb;
	(void)ch;
	ck_assert_ptr_eq(user, &good_seen);
	ck_assert_str_eq(m->robot, "scara1");
	ck_assert_str_eq(m->message, "stuck");
	good_seen++;
}

HC_LCM_CHECKED_HANDLER(on_move_raw, headcal_move_status_t, hc_lcm_decode_move_status, on_move,
		       &bad_seen)

START_TEST(checked_handler_over_memq)
{
	lcm_t *l = lcm_create("memq://");
	lcm_subscription_t *sub;
	uint8_t buf[256];
	int n, i;

	ck_assert_ptr_nonnull(l);
	sub = lcm_subscribe(l, "MS", on_move_raw, &good_seen);
	ck_assert_ptr_nonnull(sub);
	n = enc_status(buf, sizeof(buf), "scara1", "stuck");
	ck_assert_int_eq(lcm_publish(l, "MS", buf, (unsigned)n), 0);
	put_be32(buf + 8 + 8, -1); /* the robot string's length */
	ck_assert_int_eq(lcm_publish(l, "MS", buf, (unsigned)n), 0);
	ck_assert_int_eq(lcm_publish(l, "MS", buf, 3), 0);
	for (i = 0; i < 3; i++)
		ck_assert_int_eq(lcm_handle_timeout(l, 100), 1);
	ck_assert_int_eq(good_seen, 1);
	ck_assert_int_eq(bad_seen, 2);
	lcm_unsubscribe(l, sub);
	lcm_destroy(l);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("lcm_check");
	TCase *t = tcase_create("check");

	tcase_add_test(t, real_messages_pass_and_decode);
	tcase_add_test(t, bad_strings_refused);
	tcase_add_test(t, bad_counts_truncation_trailing);
	tcase_add_test(t, layouts_of_other_types);
	tcase_add_test(t, checked_handler_over_memq);
	suite_add_tcase(s, t);
	return harness_run_suite(s);
}
