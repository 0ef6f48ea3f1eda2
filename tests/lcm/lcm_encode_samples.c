/* Write one encoded sample of every top-level headcal message type to DIR/<type>.bin, for the
 * other languages' decoders to read (tests/lcm/decode_samples.py). */
#include <errno.h>
#include <stdio.h>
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

#define UTIME 1765587723000042LL

static char *names[] = {"q1", "q2", "q3", "q4"};
static double q[] = {0.01, -0.0349, 0.0873, 3.1416};
static int8_t valid[] = {1, 1, 0, 1};
static double curve[] = {1e-6, 2e-6, 3e-6};
static double s1[] = {0.03, 0.0301};
static double s2[] = {-0.03, -0.0299};
static int64_t raw[] = {30000, -29900};
static int8_t axes[] = {0, 1};

static int write_file(const char *dir, const char *type, const void *buf, int n)
{
	char path[4096];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s.bin", dir, type);
	f = fopen(path, "wb");
	if (!f || fwrite(buf, 1, n, f) != (size_t)n || fclose(f)) {
		perror(path);
		return -1;
	}
	return 0;
}

#define EMIT(type, name, msg)                                                                      \
	do {                                                                                       \
		int n_ = type##_encoded_size(msg);                                                 \
		void *b_ = malloc(n_);                                                             \
		if (!b_ || type##_encode(b_, 0, n_, msg) != n_ || write_file(dir, name, b_, n_))   \
			return 1;                                                                  \
		free(b_);                                                                          \
	} while (0)

int main(int argc, char **argv)
{
	const char *dir = argc > 1 ? argv[1] : ".";
	headcal_joint_state_t js = {UTIME, "scara1", 17, 123456, 4, names, q, q, valid};
	headcal_sensor_reading_t sr = {UTIME, "scara1", "x0", 0, 1.5e-4, 1, 150};
	char *counter_names[] = {"link_bad_tag", "lcm_commands_refused"};
	char *checked_names[] = {"registration_y", "ty"};
	double differences[] = {-7.5e-6, 0.25e-6}, tolerances[] = {4e-6, 3e-6};
	int64_t counters[] = {3, 1};
	headcal_cycle_status_t cs = {UTIME,	"scara1",
				     9,		6,
				     "reading", 4,
				     26,	4.0 / 26,
				     1,		2,
				     1,		0.499543,
				     4,		names,
				     q,		"reading x0",
				     0,		"",
				     2,		counter_names,
				     counters,	"registration_x"};
	headcal_plan_axis_t pa = {0, 1,	       "boundary", 0.499543, 1, 4,     names,
				  q, 1.827e-6, 0.22361,	   34.91e-6, 3, curve, curve};
	headcal_plan_t pl = {UTIME, "scara1", 9, 0, 1, &pa};
	headcal_result_axis_t ra = {1,	  "y0", 0.499543, 4,  names, q,	  1e-4, 1e-6, 2e-6, 0.03,
				    3e-7, 4e-7, 2,	  s1, s2,    raw, raw,	q,    q};
	headcal_result_t rs = {UTIME,
			       "scara1",
			       "20261213-scara1",
			       9,
			       1,
			       1,
			       1,
			       "",
			       0.03,
			       0.01,
			       1e-6,
			       1e-6,
			       3e-7,
			       3e-7,
			       5e-7,
			       2e-7,
			       1,
			       "sensor axes",
			       1,
			       &ra,
			       "alice",
			       1000,
			       5e-7,
			       1,
			       "verify",
			       "20261212T080000Z-000",
			       0,
			       2,
			       checked_names,
			       differences,
			       tolerances};
	headcal_command_t cm = {UTIME, "scara1", 9, 1, 3, 2, 2, axes};
	uint8_t tag[32];
	for (int k = 0; k < 32; k++)
		tag[k] = (uint8_t)(0xa0 + k);
	headcal_move_request_t mr = {UTIME, "scara1", 0x1234, 0x5678, 77, 4, names, q, 32, tag};
	headcal_move_status_t ms = {UTIME, "scara1", 0x1234, 0x5678, 77, 3, "done", 32, tag};

	EMIT(headcal_joint_state_t, "joint_state_t", &js);
	EMIT(headcal_sensor_reading_t, "sensor_reading_t", &sr);
	EMIT(headcal_cycle_status_t, "cycle_status_t", &cs);
	EMIT(headcal_plan_t, "plan_t", &pl);
	EMIT(headcal_result_t, "result_t", &rs);
	EMIT(headcal_command_t, "command_t", &cm);
	EMIT(headcal_move_request_t, "move_request_t", &mr);
	EMIT(headcal_move_status_t, "move_status_t", &ms);
	return 0;
}
