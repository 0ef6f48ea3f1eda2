/* LCM message types: every type encodes and decodes back to the same fields, its deep copy
 * encodes to the same bytes, and a truncated or foreign buffer is refused. */
#include <check.h>
#include "harness_suite.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>
#include <lcmtypes/headcal_joint_state_t.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>
#include <lcmtypes/headcal_plan_t.h>
#include <lcmtypes/headcal_result_t.h>
#include <lcmtypes/headcal_sensor_reading_t.h>

static char *joint_names[] = {"q1", "q2", "q3", "q4"};
static double q4[] = {0.012, -0.0349066, 0.0872665, 3.14159};
static double qd4[] = {0, 1e-3, -2e-3, 0.5};
static int8_t valid4[] = {1, 1, 0, 1};
static double curve_s[] = {0.1, 0.2236, 0.3, 0.4995};
static double curve_e[] = {0, 34.91e-6, 30e-6, 1.827e-6};
static double s1[] = {0.0301, 0.0302, 0.0300};
static double s2[] = {-0.0299, -0.0298, -0.0301};
static int64_t raw1[] = {30100, 30200, 30000};
static int64_t raw2[] = {-29900, -29800, -30100};
static double th1[] = {0.1, 0.1, 0.1};
static double th2[] = {0.1 + M_PI, 0.1 + M_PI, 0.1 + M_PI};
static int8_t axes2[] = {HEADCAL_COMMAND_T_AXIS_X, HEADCAL_COMMAND_T_AXIS_Y};

/*
 * Encode msg with the type's functions, check the size bookkeeping and the refusals, and decode
 * it into out, which the caller compares and cleans up. LCM 1.3.1's decoders do not free what
 * they allocated when a later field fails, so the truncated decode is cut before any string or
 * array.
 */
#define ROUND_TRIP(type, msg, out)                                                                 \
	do {                                                                                       \
		int n_ = type##_encoded_size(msg);                                                 \
		unsigned char *buf_ = malloc(n_ + 1);                                              \
		type *copy_;                                                                       \
		unsigned char *buf2_;                                                              \
		ck_assert_int_gt(n_, 8);                                                           \
		ck_assert_int_eq(type##_encode(buf_, 0, n_, msg), n_);                             \
		ck_assert_int_lt(type##_encode(buf_, 0, n_ - 1, msg), 0);                          \
		/* cut inside utime, the first field: refused before anything is allocated */      \
		ck_assert_int_lt(type##_decode(buf_, 0, 8 + 7, out), 0);                           \
		memset(out, 0, sizeof(*out));                                                      \
		ck_assert_int_eq(type##_decode(buf_, 0, n_, out), n_);                             \
		/* a deep copy of the decoded message encodes to the same bytes */                 \
		copy_ = type##_copy(out);                                                          \
		ck_assert_ptr_nonnull(copy_);                                                      \
		buf2_ = malloc(n_);                                                                \
		ck_assert_int_eq(type##_encoded_size(copy_), n_);                                  \
		ck_assert_int_eq(type##_encode(buf2_, 0, n_, copy_), n_);                          \
		ck_assert_mem_eq(buf_, buf2_, n_);                                                 \
		type##_destroy(copy_);                                                             \
		/* the first 8 bytes are the type's fingerprint: a flipped bit is refused */       \
		buf_[3] ^= 0x10;                                                                   \
		{                                                                                  \
			type other_;                                                               \
			memset(&other_, 0, sizeof(other_));                                        \
			ck_assert_int_lt(type##_decode(buf_, 0, n_, &other_), 0);                  \
		}                                                                                  \
		free(buf2_);                                                                       \
		free(buf_);                                                                        \
	} while (0)

static void check_joints(int n, char **names, const double *q, char **got_names,
			 const double *got_q)
{
	int i;

	for (i = 0; i < n; i++) {
		ck_assert_str_eq(got_names[i], names[i]);
		ck_assert_double_eq(got_q[i], q[i]);
	}
}

START_TEST(joint_state)
{
	headcal_joint_state_t m = {0}, d;
	int i;

	m.utime = 1765500000123456LL;
	m.robot = "scara1";
	m.sync_counter = 240;
	m.sync_seq = 1LL << 40;
	m.num_joints = 4;
	m.name = joint_names;
	m.position = q4;
	m.velocity = qd4;
	m.valid = valid4;
	ROUND_TRIP(headcal_joint_state_t, &m, &d);
	ck_assert_int_eq(d.utime, m.utime);
	ck_assert_str_eq(d.robot, "scara1");
	ck_assert_int_eq(d.sync_counter, 240);
	ck_assert_int_eq(d.sync_seq, m.sync_seq);
	ck_assert_int_eq(d.num_joints, 4);
	check_joints(4, joint_names, q4, d.name, d.position);
	for (i = 0; i < 4; i++) {
		ck_assert_double_eq(d.velocity[i], qd4[i]);
		ck_assert_int_eq(d.valid[i], valid4[i]);
	}
	headcal_joint_state_t_decode_cleanup(&d);
}
END_TEST

START_TEST(sensor_reading)
{
	headcal_sensor_reading_t m = {0}, d;

	m.utime = 42;
	m.robot = "scara1";
	m.sensor_id = "x0";
	m.axis = HEADCAL_SENSOR_READING_T_AXIS_Y;
	m.value = 1.25e-3;
	m.valid = 1;
	m.raw = -123456789012LL;
	ROUND_TRIP(headcal_sensor_reading_t, &m, &d);
	ck_assert_str_eq(d.sensor_id, "x0");
	ck_assert_int_eq(d.axis, HEADCAL_SENSOR_READING_T_AXIS_Y);
	ck_assert_double_eq(d.value, 1.25e-3);
	ck_assert_int_eq(d.valid, 1);
	ck_assert_int_eq(d.raw, -123456789012LL);
	headcal_sensor_reading_t_decode_cleanup(&d);
}
END_TEST

START_TEST(cycle_status)
{
	headcal_cycle_status_t m = {0}, d;

	m.utime = 7;
	m.robot = "scara1";
	m.request_id = 99;
	m.state = HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM;
	m.state_name = "wait_confirm";
	m.step = 5;
	m.num_steps = 26;
	m.progress = 5.0 / 26;
	m.axis = HEADCAL_CYCLE_STATUS_T_AXIS_X;
	m.repeat = 2;
	m.reading = 1;
	m.station = 0.499543;
	m.num_joints = 4;
	m.joint_name = joint_names;
	m.target = q4;
	m.message = "jog to the x station and confirm";
	m.fault = HEADCAL_CYCLE_STATUS_T_FAULT_NONE;
	m.warning = "";
	m.drift = "registration_x,ty";
	ROUND_TRIP(headcal_cycle_status_t, &m, &d);
	ck_assert_str_eq(d.drift, "registration_x,ty");
	ck_assert_int_eq(d.request_id, 99);
	ck_assert_int_eq(d.state, HEADCAL_CYCLE_STATUS_T_STATE_WAIT_CONFIRM);
	ck_assert_str_eq(d.state_name, "wait_confirm");
	ck_assert_int_eq(d.step, 5);
	ck_assert_int_eq(d.num_steps, 26);
	ck_assert_double_eq(d.progress, 5.0 / 26);
	ck_assert_int_eq(d.repeat, 2);
	ck_assert_int_eq(d.reading, 1);
	ck_assert_double_eq(d.station, 0.499543);
	check_joints(4, joint_names, q4, d.joint_name, d.target);
	ck_assert_str_eq(d.message, m.message);
	ck_assert_int_eq(d.fault, 0);
	headcal_cycle_status_t_decode_cleanup(&d);
}
END_TEST

static void fill_plan_axis(headcal_plan_axis_t *a, int8_t axis, int curve)
{
	memset(a, 0, sizeof(*a));
	a->axis = axis;
	a->reachable = 1;
	a->note = "boundary: singularity margin";
	a->station = 0.499543;
	a->elbow = -1;
	a->num_joints = 4;
	a->joint_name = joint_names;
	a->q = q4;
	a->error = 1.827e-6;
	a->worst_station = 0.22361;
	a->worst_error = 34.91e-6;
	a->num_curve = curve ? 4 : 0;
	a->curve_station = curve ? curve_s : NULL;
	a->curve_error = curve ? curve_e : NULL;
}

START_TEST(plan)
{
	headcal_plan_axis_t axes[2];
	headcal_plan_t m = {0}, d;
	int i;

	fill_plan_axis(&axes[0], HEADCAL_PLAN_AXIS_T_AXIS_X, 1);
	fill_plan_axis(&axes[1], HEADCAL_PLAN_AXIS_T_AXIS_Y, 0);
	axes[1].reachable = 0;
	m.utime = 1;
	m.robot = "scara1";
	m.request_id = 3;
	m.metric = HEADCAL_PLAN_T_METRIC_RMS;
	m.num_axes = 2;
	m.axes = axes;
	ROUND_TRIP(headcal_plan_t, &m, &d);
	ck_assert_int_eq(d.metric, HEADCAL_PLAN_T_METRIC_RMS);
	ck_assert_int_eq(d.num_axes, 2);
	ck_assert_int_eq(d.axes[0].axis, HEADCAL_PLAN_AXIS_T_AXIS_X);
	ck_assert_int_eq(d.axes[0].reachable, 1);
	ck_assert_int_eq(d.axes[1].reachable, 0);
	ck_assert_str_eq(d.axes[0].note, axes[0].note);
	ck_assert_int_eq(d.axes[0].elbow, -1);
	ck_assert_double_eq(d.axes[0].station, 0.499543);
	ck_assert_double_eq(d.axes[0].error, 1.827e-6);
	ck_assert_double_eq(d.axes[0].worst_station, 0.22361);
	ck_assert_double_eq(d.axes[0].worst_error, 34.91e-6);
	check_joints(4, joint_names, q4, d.axes[0].joint_name, d.axes[0].q);
	ck_assert_int_eq(d.axes[0].num_curve, 4);
	ck_assert_int_eq(d.axes[1].num_curve, 0);
	for (i = 0; i < 4; i++) {
		ck_assert_double_eq(d.axes[0].curve_station[i], curve_s[i]);
		ck_assert_double_eq(d.axes[0].curve_error[i], curve_e[i]);
	}
	headcal_plan_t_decode_cleanup(&d);
}
END_TEST

static void fill_result_axis(headcal_result_axis_t *a, int8_t axis)
{
	memset(a, 0, sizeof(*a));
	a->axis = axis;
	a->sensor_id = axis == HEADCAL_RESULT_AXIS_T_AXIS_X ? "x0" : "y0";
	a->station = 0.499543;
	a->num_joints = 4;
	a->joint_name = joint_names;
	a->q = q4;
	a->registration = 1.5e-4;
	a->registration_sigma = 1.1e-6;
	a->registration_scatter = 0.9e-6;
	a->half_difference = 0.030;
	a->half_difference_sigma = 0.4e-6;
	a->half_difference_scatter = 0.3e-6;
	a->num_repeats = 3;
	a->s1 = s1;
	a->s2 = s2;
	a->raw1 = raw1;
	a->raw2 = raw2;
	a->theta1 = th1;
	a->theta2 = th2;
}

START_TEST(result)
{
	headcal_result_axis_t axes[2];
	headcal_result_t m = {0}, d;
	char *checked[] = {(char *)"tx", (char *)"registration_x"};
	double diff[] = {1e-6, -2.5e-6}, tol[] = {3e-6, 4e-6};
	int i;

	fill_result_axis(&axes[0], HEADCAL_RESULT_AXIS_T_AXIS_X);
	fill_result_axis(&axes[1], HEADCAL_RESULT_AXIS_T_AXIS_Y);
	m.utime = 1765500000000000LL;
	m.robot = "scara1";
	m.id = "20261213T010203Z-scara1";
	m.request_id = 3;
	m.mode = HEADCAL_RESULT_T_MODE_REAPPROACH;
	m.motion = HEADCAL_RESULT_T_MOTION_MANUAL;
	m.ok = 1;
	m.message = "";
	m.tx = 0.030;
	m.ty = 0.010;
	m.tx_sigma = 1e-6;
	m.ty_sigma = 2e-6;
	m.tx_scatter = 3e-7;
	m.ty_scatter = 4e-7;
	m.residual_max = 5e-7;
	m.residual_mean = 2e-7;
	m.frame = HEADCAL_RESULT_T_FRAME_SENSORS;
	m.frame_note = "base axes are the sensors' axes";
	m.requested_by = (char *)"alice";
	m.num_axes = 2;
	m.axes = axes;
	m.kind = (char *)"verify";
	m.reference_id = (char *)"20261212T080000Z-000";
	m.passed = 1;
	m.num_checked = 2;
	m.checked_name = checked;
	m.difference = diff;
	m.tolerance = tol;
	ROUND_TRIP(headcal_result_t, &m, &d);
	ck_assert_str_eq(d.kind, "verify");
	ck_assert_str_eq(d.reference_id, m.reference_id);
	ck_assert_int_eq(d.passed, 1);
	ck_assert_int_eq(d.num_checked, 2);
	ck_assert_str_eq(d.checked_name[1], "registration_x");
	ck_assert_double_eq(d.difference[1], -2.5e-6);
	ck_assert_double_eq(d.tolerance[0], 3e-6);
	ck_assert_str_eq(d.id, m.id);
	ck_assert_int_eq(d.mode, HEADCAL_RESULT_T_MODE_REAPPROACH);
	ck_assert_int_eq(d.motion, HEADCAL_RESULT_T_MOTION_MANUAL);
	ck_assert_int_eq(d.ok, 1);
	ck_assert_str_eq(d.message, "");
	ck_assert_double_eq(d.tx, 0.030);
	ck_assert_double_eq(d.ty, 0.010);
	ck_assert_double_eq(d.tx_sigma, 1e-6);
	ck_assert_double_eq(d.ty_sigma, 2e-6);
	ck_assert_double_eq(d.tx_scatter, 3e-7);
	ck_assert_double_eq(d.ty_scatter, 4e-7);
	ck_assert_double_eq(d.residual_max, 5e-7);
	ck_assert_double_eq(d.residual_mean, 2e-7);
	ck_assert_int_eq(d.frame, HEADCAL_RESULT_T_FRAME_SENSORS);
	ck_assert_str_eq(d.frame_note, m.frame_note);
	ck_assert_int_eq(d.num_axes, 2);
	ck_assert_str_eq(d.axes[1].sensor_id, "y0");
	ck_assert_double_eq(d.axes[0].registration, 1.5e-4);
	ck_assert_double_eq(d.axes[0].registration_sigma, 1.1e-6);
	ck_assert_double_eq(d.axes[0].registration_scatter, 0.9e-6);
	ck_assert_double_eq(d.axes[0].half_difference, 0.030);
	ck_assert_double_eq(d.axes[0].half_difference_sigma, 0.4e-6);
	ck_assert_double_eq(d.axes[0].half_difference_scatter, 0.3e-6);
	check_joints(4, joint_names, q4, d.axes[1].joint_name, d.axes[1].q);
	ck_assert_int_eq(d.axes[1].num_repeats, 3);
	for (i = 0; i < 3; i++) {
		ck_assert_double_eq(d.axes[1].s1[i], s1[i]);
		ck_assert_double_eq(d.axes[1].s2[i], s2[i]);
		ck_assert_int_eq(d.axes[1].raw1[i], raw1[i]);
		ck_assert_int_eq(d.axes[1].raw2[i], raw2[i]);
		ck_assert_double_eq(d.axes[1].theta1[i], th1[i]);
		ck_assert_double_eq(d.axes[1].theta2[i], th2[i]);
	}
	headcal_result_t_decode_cleanup(&d);
}
END_TEST

START_TEST(command)
{
	headcal_command_t m = {0}, d;

	m.utime = 5;
	m.robot = "scara1";
	m.request_id = 0x7fffffffffffLL;
	m.command = HEADCAL_COMMAND_T_START;
	m.repeats = 5;
	m.mode = HEADCAL_COMMAND_T_MODE_HOLD;
	m.num_axes = 2;
	m.axes = axes2;
	ROUND_TRIP(headcal_command_t, &m, &d);
	ck_assert_int_eq(d.request_id, m.request_id);
	ck_assert_int_eq(d.command, HEADCAL_COMMAND_T_START);
	ck_assert_int_eq(d.repeats, 5);
	ck_assert_int_eq(d.mode, HEADCAL_COMMAND_T_MODE_HOLD);
	ck_assert_int_eq(d.num_axes, 2);
	ck_assert_int_eq(d.axes[0], HEADCAL_COMMAND_T_AXIS_X);
	ck_assert_int_eq(d.axes[1], HEADCAL_COMMAND_T_AXIS_Y);
	headcal_command_t_decode_cleanup(&d);

	/* abort carries no axes: an empty array round-trips as empty */
	m.command = HEADCAL_COMMAND_T_ABORT;
	m.num_axes = 0;
	m.axes = NULL;
	ROUND_TRIP(headcal_command_t, &m, &d);
	ck_assert_int_eq(d.command, HEADCAL_COMMAND_T_ABORT);
	ck_assert_int_eq(d.num_axes, 0);
	headcal_command_t_decode_cleanup(&d);
}
END_TEST

START_TEST(move)
{
	headcal_move_request_t r = {0}, dr;
	headcal_move_status_t s = {0}, ds;

	r.utime = 11;
	r.robot = "scara1";
	r.seq = 1234;
	r.num_joints = 4;
	r.joint_name = joint_names;
	r.target = q4;
	ROUND_TRIP(headcal_move_request_t, &r, &dr);
	ck_assert_int_eq(dr.seq, 1234);
	check_joints(4, joint_names, q4, dr.joint_name, dr.target);
	headcal_move_request_t_decode_cleanup(&dr);

	s.utime = 12;
	s.robot = "scara1";
	s.seq = 1234;
	s.status = HEADCAL_MOVE_STATUS_T_FAILED;
	s.message = "joint q3 limit";
	ROUND_TRIP(headcal_move_status_t, &s, &ds);
	ck_assert_int_eq(ds.seq, 1234);
	ck_assert_int_eq(ds.status, HEADCAL_MOVE_STATUS_T_FAILED);
	ck_assert_str_eq(ds.message, "joint q3 limit");
	headcal_move_status_t_decode_cleanup(&ds);
}
END_TEST

START_TEST(fingerprints_differ)
{
	/* types that look alike on the wire must still be told apart by their fingerprint */
	int64_t h[] = {__headcal_joint_state_t_get_hash(),  __headcal_sensor_reading_t_get_hash(),
		       __headcal_cycle_status_t_get_hash(), __headcal_plan_t_get_hash(),
		       __headcal_plan_axis_t_get_hash(),    __headcal_result_t_get_hash(),
		       __headcal_result_axis_t_get_hash(),  __headcal_command_t_get_hash(),
		       __headcal_move_request_t_get_hash(), __headcal_move_status_t_get_hash()};
	size_t i, j, n = sizeof(h) / sizeof(h[0]);

	for (i = 0; i < n; i++)
		for (j = i + 1; j < n; j++)
			ck_assert_int_ne(h[i], h[j]);
}
END_TEST

static Suite *lcmtypes_suite(void)
{
	Suite *s = suite_create("lcmtypes");
	TCase *tc = tcase_create("round_trip");

	tcase_add_test(tc, joint_state);
	tcase_add_test(tc, sensor_reading);
	tcase_add_test(tc, cycle_status);
	tcase_add_test(tc, plan);
	tcase_add_test(tc, result);
	tcase_add_test(tc, command);
	tcase_add_test(tc, move);
	tcase_add_test(tc, fingerprints_differ);
	suite_add_tcase(s, tc);
	return s;
}

int main(void)
{
	return harness_run_suite(lcmtypes_suite());
}
