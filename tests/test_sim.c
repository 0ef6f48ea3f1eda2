/* The simulated cell's models: motion profile, encoder counts (through the shared decoder),
 * probe contact, the random generator, the [sim] config and the truth file. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_config.h>
#include <headcal/hc_can_cfg.h>
#include <headcal/hc_ini.h>
#include <headcal/hc_kin.h>
#include "hc_sim_session.h"

#define DEG (M_PI / 180.0)

START_TEST(profile_limits_and_settle)
{
	static const double moves[][2] = {{0, M_PI}, {1, -0.5}, {0, 1e-4}, {-2, -2.3}};
	size_t k;

	for (k = 0; k < sizeof(moves) / sizeof(moves[0]); k++) {
		struct hc_sim_profile p;
		double vmax = 2, amax = 8, inpos = 1e-4, prev, t, over = 0;
		double d = moves[k][1] - moves[k][0], sgn = d >= 0 ? 1 : -1;

		hc_sim_profile_plan(&p, moves[k][0], moves[k][1], vmax, amax, 0.01, 1e-3, 4, 0.08,
				    inpos);
		ck_assert_double_eq_tol(hc_sim_profile_pos(&p, 0, NULL), moves[k][0], 1e-15);
		ck_assert_double_eq_tol(hc_sim_profile_pos(&p, p.t_end, NULL), moves[k][1], 1e-12);
		ck_assert(p.t_inpos >= p.t_end);
		prev = moves[k][0];
		for (t = 0; t <= p.t_end; t += 1e-3) {
			double v, x = hc_sim_profile_pos(&p, t, &v);
			ck_assert(fabs(v) <= vmax + 1e-9);
			ck_assert(sgn * (x - prev) >= -1e-12); /* monotonic up to the target */
			prev = x;
		}
		for (t = p.t_end; t < p.t_inpos + 2; t += 1e-3) {
			double x = hc_sim_profile_pos(&p, t, NULL);
			over = fmax(over, sgn * (x - moves[k][1]));
			if (t >= p.t_inpos)
				ck_assert(fabs(x - moves[k][1]) <= inpos + 1e-15);
		}
		/* it goes past the target, by no more than the cap */
		ck_assert(over > 0.5 * fmin(0.01 * fabs(d), 1e-3) * exp(-1.0 / (4 * 4 * 0.08)));
		ck_assert(over <= fmin(0.01 * fabs(d), 1e-3) + 1e-15);
	}
}
END_TEST

START_TEST(counts_decode_back)
{
	struct hc_encoder_cfg c;
	struct hc_sim_rng g;
	int k, dir;

	hc_sim_rng_seed(&g, 7, 0);
	for (dir = -1; dir <= 1; dir += 2) {
		hc_encoder_canopen_defaults(&c, "q2", 2, 1 << 20, 16);
		c.offset = -8 * 2 * M_PI * dir;
		c.direction = dir;
		for (k = 0; k < 2000; k++) {
			struct hc_enc_state st = {0};
			double q = (hc_sim_rng_uniform(&g) - 0.5) * 3 * M_PI;
			uint32_t n = hc_sim_encoder_counts(&c, q);
			double back = hc_enc_update(&c, &st, n);
			ck_assert_uint_lt(n, c.range);
			ck_assert_msg(fabs(back - q) <= M_PI / (1 << 20) + 1e-12,
				      "q %.9f -> %u -> %.9f", q, n, back);
		}
	}
	/* linear, and a wrap of a single-turn encoder */
	memset(&c, 0, sizeof(c));
	c.prismatic = 1;
	c.counts_per_unit = 1e7;
	c.direction = 1;
	c.offset = -0.1;
	c.unwrap = 1;
	{
		struct hc_enc_state st = {0};
		ck_assert_uint_eq(hc_sim_encoder_counts(&c, 0.0), 1000000);
		ck_assert_double_eq_tol(hc_enc_update(&c, &st, hc_sim_encoder_counts(&c, 0.0123)),
					0.0123, 0.5e-7);
	}
	hc_encoder_canopen_defaults(&c, "q4", 4, 4096, 1);
	ck_assert_uint_eq(hc_sim_encoder_counts(&c, -2 * M_PI / 4096), 4095);
}
END_TEST

static struct hc_sensor_cfg gauge(int direction)
{
	struct hc_sensor_cfg s;

	memset(&s, 0, sizeof(s));
	s.axis = HC_AXIS_X;
	s.direction = direction;
	s.stroke_min = 0;
	s.stroke = 0.012;
	s.fmt.offset = -0.006;
	s.fmt.scale = 1e-7;
	return s;
}

START_TEST(contact_model)
{
	int side, dir;

	for (side = -1; side <= 1; side += 2)
		for (dir = -1; dir <= 1; dir += 2) {
			struct hc_sensor_cfg s = gauge(dir);
			struct hc_sim_contact c;
			double mid = side * 0.5, r = 0.001, z, x;

			hc_sim_contact_place(&c, &s, side, mid, 0.0, 0.02, r, 0.02);
			z = hc_sim_contact_zero(&c);
			/* the head centre where its surface is at mid holds the probe at mid-stroke
			 */
			{
				double head[3] = {mid - side * r, 0, 0};
				double m = hc_sim_contact_reading(&c, head, 1);
				ck_assert_double_eq_tol(m - s.fmt.offset, 0.006, 1e-12);
			}
			/* in contact, the reading along +a is the head's coordinate minus the zero
			 */
			for (x = -0.0059; x <= 0.0059; x += 0.0007) {
				double head[3] = {mid - side * r + x, 0.003, 0.1};
				double m = hc_sim_contact_reading(&c, head, 1);
				ck_assert(isfinite(m));
				ck_assert_double_eq_tol(dir * m, head[0] - z, 1e-12);
			}
			/* off the probe: away from it, beside its face, or retracted */
			{
				double away[3] = {mid - side * (r + 0.0061), 0, 0};
				double beside[3] = {mid - side * r, 0.021, 0};
				double at[3] = {mid - side * r, 0, 0};
				double home[3] = {mid - side * r + side * 0.0065, 0, 0};
				double m;
				ck_assert(isnan(hc_sim_contact_reading(&c, away, 1)));
				ck_assert(isnan(hc_sim_contact_reading(&c, beside, 1)));
				ck_assert(isnan(hc_sim_contact_reading(&c, at, 0)));
				/* pushed past the end of the stroke: outside [stroke_min, +stroke]
				 */
				m = hc_sim_contact_reading(&c, home, 1) - s.fmt.offset;
				ck_assert(m > s.stroke_min + s.stroke || m < s.stroke_min);
			}
		}
}
END_TEST

START_TEST(rng_deterministic_gaussian)
{
	struct hc_sim_rng a, b, c;
	double sum = 0, sum2 = 0;
	int i, n = 200000, same = 1;

	hc_sim_rng_seed(&a, 42, 3);
	hc_sim_rng_seed(&b, 42, 3);
	hc_sim_rng_seed(&c, 42, 4);
	for (i = 0; i < 100; i++) {
		double x = hc_sim_rng_uniform(&a);
		ck_assert_double_eq(x, hc_sim_rng_uniform(&b));
		same &= x == hc_sim_rng_uniform(&c);
	}
	ck_assert(!same);
	for (i = 0; i < n; i++) {
		double x = hc_sim_rng_gauss(&a, 2.0);
		sum += x;
		sum2 += x * x;
	}
	ck_assert(fabs(sum / n) < 4 * 2.0 / sqrt(n));
	ck_assert(fabs(sqrt(sum2 / n) - 2.0) < 0.02);
}
END_TEST

/* The cell's draws for (seed 7, stream 100) are those it made before its generator moved to
 * the core (src/hc_rng.h): Gaussians by Box-Muller, then uniforms. */
START_TEST(rng_draws_unchanged)
{
	static const double gauss[] = {0x1.09312ee8765e4p-1, -0x1.6c9d99ba9963ep-3,
				       0x1.162b9ff48f72dp-5};
	static const double uniform[] = {0x1.ce6b3d7146a2p-6, 0x1.67713707fc2f6p-2,
					 0x1.319cf6febe9fep-2};
	struct hc_sim_rng g;
	int i;

	hc_sim_rng_seed(&g, 7, 100);
	for (i = 0; i < 3; i++) /* log and cos may differ in the last bit across libms */
		ck_assert_double_eq_tol(hc_sim_rng_gauss(&g, 0.5), gauss[i], 1e-15);
	for (i = 0; i < 3; i++)
		ck_assert_double_eq(hc_sim_rng_uniform(&g), uniform[i]);
}
END_TEST

static const char *cell_text =
    "[robot]\nname = c1\nkinematics = scara\nl2_m = 0.3\nl3_m = 0.2\n"
    "[joint q2]\nmin_deg = -140\nmax_deg = 140\n[joint q3]\nmin_deg = -150\nmax_deg = 150\n"
    "[tool]\nx_m = 0.004\ny_m = 0.002\n"
    "[modbus g]\ntype = tcp\nhost = 127.0.0.1\nport = 1502\n"
    "[sensor sx]\nbus = g\nunit_id = 1\nregister = holding\naddress = 0\ntype = int32\n"
    "scale = 1e-7\naxis = x\ndirection = 1\nstroke_m = 0.012\n";

static int load(const char *extra, struct hc_config *cfg, struct hc_error *err)
{
	char path[] = "/tmp/test_sim_cfg_XXXXXX";
	int fd = mkstemp(path), rc;
	FILE *f = fdopen(fd, "w");

	fputs(cell_text, f);
	fputs(extra, f);
	fclose(f);
	rc = hc_config_load(path, cfg, err);
	unlink(path);
	return rc;
}

START_TEST(config_sections)
{
	static struct hc_config cfg;
	struct hc_error err = {0};

	ck_assert_int_eq(load("", &cfg, &err), 0);
	ck_assert_int_eq(cfg.sim.present, 0);
	ck_assert_double_eq_tol(cfg.sim.head[0], 0.004, 1e-15); /* default: the nominal tool */
	ck_assert_double_eq_tol(cfg.sim.joint[HC_Q2].sigma, 0.005 * DEG, 1e-15);
	ck_assert_double_eq_tol(cfg.sim.sensor[0].noise, 0.3e-6, 1e-15);

	ck_assert_int_eq(load("[sim]\nseed = 9\nhead_x_mm = 4.5\nl2_error_mm = 0.1\n"
			      "[sim joint q3]\noffset_deg = 0.01\n[sim joint q1]\noffset_mm = 0.2\n"
			      "[sim sensor sx]\nposition_mm = 480\nnoise_um = 0\n",
			      &cfg, &err),
			 0);
	ck_assert_int_eq(cfg.sim.present, 1);
	ck_assert_int_eq(cfg.sim.seed, 9);
	ck_assert_double_eq_tol(cfg.sim.head[0], 0.0045, 1e-15);
	ck_assert_double_eq_tol(cfg.sim.head[1], 0.002, 1e-15);
	ck_assert_double_eq_tol(cfg.sim.l2_error, 1e-4, 1e-15);
	ck_assert_double_eq_tol(cfg.sim.joint[HC_Q3].offset, 0.01 * DEG, 1e-15);
	ck_assert_double_eq_tol(cfg.sim.joint[HC_Q1].offset, 2e-4, 1e-15);
	ck_assert_int_eq(cfg.sim.sensor[0].position_given, 1);
	ck_assert_double_eq_tol(cfg.sim.sensor[0].position, 0.48, 1e-15);

	{ /* printed back, the sections say the same (position_mm only when given) */
		char *buf = NULL;
		size_t len = 0;
		FILE *f = open_memstream(&buf, &len);
		hc_sim_cfg_print(f, &cfg.robot, &cfg.sensors, &cfg.sim);
		fclose(f);
		ck_assert_ptr_nonnull(strstr(buf, "[sim]\nseed = 9\n"));
		ck_assert_ptr_nonnull(strstr(buf, "head_x_mm = 4.5\n"));
		ck_assert_ptr_nonnull(strstr(buf, "[sim joint q3]\noffset_deg = 0.01\n"));
		ck_assert_ptr_nonnull(strstr(buf, "[sim joint q1]\noffset_mm = 0.2\n"));
		ck_assert_ptr_nonnull(strstr(buf, "[sim sensor sx]\nposition_mm = 480\n"));
		free(buf);
		ck_assert_int_eq(load("", &cfg, &err), 0);
		f = open_memstream(&buf, &len);
		hc_sim_cfg_print(f, &cfg.robot, &cfg.sensors, &cfg.sim);
		fclose(f);
		ck_assert_ptr_null(strstr(buf, "position_mm"));
		free(buf);
	}
	ck_assert_int_eq(load("[sim joint q9]\noffset_deg = 1\n", &cfg, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, ":29: [sim joint q9]") && strstr(err.msg, "no joint"), "%s",
		      err.msg);
	hc_error_clear(&err);
	ck_assert_int_eq(load("[sim sensor nope]\n", &cfg, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "there is no [sensor nope]"), "%s", err.msg);
	hc_error_clear(&err);
	ck_assert_int_eq(load("[sim joint q2]\noffset_mm = 1\n", &cfg, &err), -EINVAL);
	ck_assert_msg(strstr(err.msg, "offset_mm"), "%s", err.msg);
	hc_error_clear(&err);
	ck_assert_int_lt(load("[sim]\nspeed_deg_s = 0\n", &cfg, &err), 0);
	ck_assert_msg(strstr(err.msg, ":30:") && strstr(err.msg, "speed_deg_s"), "%s", err.msg);
}
END_TEST

START_TEST(truth_roundtrip)
{
	char dir[] = "/tmp/test_sim_truth_XXXXXX", path[256];
	struct hc_sim_truth t, back;
	struct hc_error err = {0};

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/truth.json", dir);
	memset(&t, 0, sizeof(t));
	snprintf(t.robot, sizeof(t.robot), "cell1");
	t.seed = 5;
	t.head[0] = 0.00402;
	t.head[1] = 0.00247;
	t.head_link[0] = 0.004021;
	t.n_joints = 4;
	snprintf(t.joint_name[2], 16, "q3");
	t.joint_offset[2] = -5e-5;
	t.n_sensors = 1;
	snprintf(t.sensor[0].name, HC_SENSOR_NAME_MAX, "gx");
	t.sensor[0].axis = HC_AXIS_Y;
	t.sensor[0].zero = 0.4996;
	t.sensor[0].zero_nominal = NAN;
	ck_assert_int_eq(hc_sim_truth_write(path, &t, &err), 0);
	t.head[0] = 1; /* a second write replaces the first, whole */
	ck_assert_int_eq(hc_sim_truth_write(path, &t, &err), 0);
	ck_assert_int_eq(hc_sim_truth_read(path, &back, &err), 0);
	ck_assert_str_eq(back.robot, "cell1");
	ck_assert_int_eq(back.seed, 5);
	ck_assert_double_eq(back.head[0], 1);
	ck_assert_double_eq(back.head[1], 0.00247);
	ck_assert_double_eq(back.joint_offset[2], -5e-5);
	ck_assert_str_eq(back.joint_name[2], "q3");
	ck_assert_int_eq(back.sensor[0].axis, HC_AXIS_Y);
	ck_assert_double_eq(back.sensor[0].zero, 0.4996);
	ck_assert(isnan(back.sensor[0].zero_nominal));
	unlink(path);
	/* a missing directory is an error that names the file; nothing is left behind */
	snprintf(path, sizeof(path), "%s/no/truth.json", dir);
	ck_assert_int_lt(hc_sim_truth_write(path, &t, &err), 0);
	ck_assert_msg(strstr(err.msg, "no/truth.json"), "%s", err.msg);
	ck_assert_int_eq(rmdir(dir), 0); /* empty: no temporary file left */
}
END_TEST

START_TEST(robot_errors_unseen)
{
	static struct hc_config cfg;
	struct hc_error err = {0};
	struct hc_sim_robot *r;
	struct hc_sim_pose p0, p1, p2;
	double q0[4] = {0, 0, M_PI / 2, 0}, q[4] = {0, 0.3, 1.0, -0.5}, e2[4];
	int64_t t = 1000000000LL, done;
	int j;

	ck_assert_int_eq(load("[sim]\nl3_error_mm = 0.1\n[sim joint q2]\noffset_deg = 0.01\n"
			      "error_sigma_deg = 0.02\nservo_sigma_deg = 0\n"
			      "[sim joint q3]\nservo_sigma_deg = 0\n",
			      &cfg, &err),
			 0);
	r = hc_sim_robot_create(&cfg.robot, &cfg.sim, q0, t);
	ck_assert_ptr_nonnull(r);
	hc_sim_robot_pose(r, t, &p0);
	ck_assert_int_eq(p0.moving, 0);
	done = hc_sim_robot_move(r, q, 0x6, t);
	ck_assert(done > t);
	hc_sim_robot_pose(r, (t + done) / 2, &p1);
	ck_assert_int_eq(p1.moving, 1);
	hc_sim_robot_pose(r, done + 1, &p2);
	ck_assert_int_eq(p2.moving, 0);
	/* the encoders reach the target (no servo error here); q1 and q4 were not asked */
	ck_assert_double_eq_tol(p2.q_enc[HC_Q2], 0.3, 0.005 * DEG);
	ck_assert_double_eq_tol(p2.q_enc[HC_Q3], 1.0, 0.005 * DEG);
	ck_assert_double_eq(p2.q_enc[HC_Q4], 0);
	for (j = 0; j < 4; j++)
		e2[j] = p2.q_link[j] - p2.q_enc[j] - cfg.sim.joint[j].offset;
	/* the link differs from the encoder by the offset and a fresh per-move error */
	ck_assert(fabs(e2[HC_Q2]) > 0 && fabs(e2[HC_Q2]) < 5 * 0.02 * DEG);
	ck_assert_double_eq_tol(e2[HC_Q4], p0.q_link[HC_Q4] - p0.q_enc[HC_Q4], 1e-15);
	/* the head follows the true kinematics of the links */
	{
		struct hc_robot tr;
		double head[3];
		hc_sim_robot_true_model(r, &tr);
		ck_assert_double_eq_tol(tr.l3, 0.2001, 1e-15);
		ck_assert_double_eq_tol(
		    p2.head[0],
		    tr.l2 * cos(p2.q_link[1]) + tr.l3 * cos(p2.q_link[1] + p2.q_link[2]) +
			cos(p2.q_link[1] + p2.q_link[2] + p2.q_link[3]) * 0.004 -
			sin(p2.q_link[1] + p2.q_link[2] + p2.q_link[3]) * 0.002,
		    1e-12);
		(void)head;
	}
	/* the same target again is no move: the error stays */
	hc_sim_robot_move(r, q, 0x6, done + 10);
	hc_sim_robot_pose(r, done + 20000000000LL, &p1);
	ck_assert_double_eq_tol(p1.q_link[HC_Q2] - p1.q_enc[HC_Q2] - cfg.sim.joint[1].offset,
				e2[HC_Q2], 1e-15);
	ck_assert_uint_eq(hc_sim_robot_moves(r), 2);
	hc_sim_robot_destroy(r);
}
END_TEST

/* A six-joint arm (examples/arm6-cell.conf): the head where the true chain's forward kinematics
 * put it, the end-link axis its flange, and the sixth joint's half turn swinging the head
 * about that axis. */
START_TEST(chain_robot_pose)
{
	static struct hc_config cfg;
	struct hc_error err = {0};
	struct hc_sim_robot *r;
	struct hc_sim_pose p0, p1;
	struct hc_robot tr;
	char path[600];
	double q0[6] = {85 * DEG, -19 * DEG, 135 * DEG, 0, 63 * DEG, -95 * DEG}, q[6], T[16];
	double flange[3], d0[2], d1[2];
	int64_t t = 1000000000LL, done;
	int j;

	snprintf(path, sizeof(path), "%s/examples/arm6-cell.conf", HEADCAL_SOURCE_DIR);
	ck_assert_msg(hc_config_load(path, &cfg, &err) == 0, "%s", err.msg);
	ck_assert_int_eq(cfg.robot.kind, HC_KIN_DH);
	ck_assert_int_eq(cfg.robot.n_joints, 6);
	r = hc_sim_robot_create(&cfg.robot, &cfg.sim, q0, t);
	ck_assert_ptr_nonnull(r);
	hc_sim_robot_true_model(r, &tr);
	ck_assert_double_eq_tol(tr.tool[0], 0.00402, 1e-12); /* [sim] head_x_mm, not [tool] */
	hc_sim_robot_pose(r, t, &p0);
	ck_assert_int_eq(p0.n, 6);
	for (j = 0; j < 6; j++) { /* the link is off the encoder by the offset and its error */
		double e = p0.q_link[j] - p0.q_enc[j] - cfg.sim.joint[j].offset;
		ck_assert(fabs(e) < 6 * cfg.sim.joint[j].sigma);
	}
	hc_dh_fk(&tr, p0.q_link, T);
	hc_robot_flange(&tr, p0.q_link, flange);
	for (j = 0; j < 3; j++) {
		ck_assert_double_eq_tol(p0.axis[j], flange[j], 1e-12);
		ck_assert_double_eq_tol(
		    p0.head[j], T[12 + j] + T[j] * 0.00402 + T[4 + j] * 0.00247 + T[8 + j] * 0.080,
		    1e-12);
	}
	ck_assert(T[10] < -0.99); /* the flange faces down: the head about 80 mm below it */
	ck_assert_double_eq_tol(p0.axis[2] - p0.head[2], 0.080, 1e-4);
	/* the half turn of the sixth joint: the head swings to the other side of the axis */
	memcpy(q, q0, sizeof(q));
	q[5] += M_PI;
	done = hc_sim_robot_move(r, q, 1u << 5, t);
	ck_assert(done > t);
	hc_sim_robot_pose(r, done + 1, &p1);
	ck_assert_int_eq(p1.moving, 0);
	for (j = 0; j < 5; j++) /* only the sixth joint moved */
		ck_assert_double_eq(p1.q_link[j], p0.q_link[j]);
	for (j = 0; j < 2; j++) {
		d0[j] = p0.head[j] - p0.axis[j];
		d1[j] = p1.head[j] - p1.axis[j];
		ck_assert_double_eq_tol(p1.axis[j], p0.axis[j], 1e-12);
		/* the turn keeps the stylus's 80 mm along the (here slightly tilted) flange axis;
		 * tolerance: 0.01 deg per-move error x 4.7 mm, and the servo's stop */
		ck_assert_double_eq_tol(d1[j], -d0[j] + 2 * 0.080 * T[8 + j], 1e-6);
	}
	ck_assert_double_eq_tol(hypot(d0[0] - 0.080 * T[8], d0[1] - 0.080 * T[9]),
				hypot(0.00402, 0.00247), 1e-5);
	hc_sim_robot_destroy(r);
	/* a SCARA has four joints */
	cfg.robot.kind = HC_KIN_SCARA;
	errno = 0;
	ck_assert_ptr_null(hc_sim_robot_create(&cfg.robot, &cfg.sim, q0, t));
	ck_assert_int_eq(errno, EINVAL);
}
END_TEST

START_TEST(config_rewrite)
{
	char src[] = "/tmp/test_sim_rw_XXXXXX", dst[64];
	int fd = mkstemp(src);
	FILE *f = fdopen(fd, "w");
	struct hc_cfg_override ov[] = {{"can", "bus", "/tmp/x/can"},
				       {"can", "interface", NULL},
				       {"sim", "seed", "7"},
				       {"daemon", "state_dir", "/tmp/x/state"}};
	struct hc_error err = {0};
	char text[1024];
	size_t n;

	fputs("# top\n[can]\nbackend = local ; comment\nbus = /old\ninterface = can0\n\n"
	      "[sim]\nl2_error_mm = 1 ; keep\n",
	      f);
	fclose(f);
	snprintf(dst, sizeof(dst), "%s.out", src);
	ck_assert_int_eq(hc_cfg_rewrite(src, dst, ov, 4, &err), 0);
	f = fopen(dst, "r");
	n = fread(text, 1, sizeof(text) - 1, f);
	fclose(f);
	text[n] = '\0';
	ck_assert_str_eq(text, "# top\n[can]\nbackend = local ; comment\nbus = /tmp/x/can\n\n"
			       "[sim]\nl2_error_mm = 1 ; keep\nseed = 7\n\n[daemon]\n"
			       "state_dir = /tmp/x/state\n");
	unlink(src);
	unlink(dst);
	ck_assert_int_lt(hc_cfg_rewrite("/nonexistent/x", dst, ov, 1, &err), 0);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("sim");
	TCase *tc = tcase_create("models");

	tcase_add_test(tc, profile_limits_and_settle);
	tcase_add_test(tc, counts_decode_back);
	tcase_add_test(tc, contact_model);
	tcase_add_test(tc, rng_deterministic_gaussian);
	tcase_add_test(tc, rng_draws_unchanged);
	tcase_add_test(tc, config_sections);
	tcase_add_test(tc, truth_roundtrip);
	tcase_add_test(tc, robot_errors_unseen);
	tcase_add_test(tc, config_rewrite);
	tcase_add_test(tc, chain_robot_pose);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
