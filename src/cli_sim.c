/* headcal sim: a simulated cell that speaks the real protocols. Its joint encoders are CiA 406
 * CANopen nodes on the configured CAN bus (the node emulator), its sensors are libmodbus
 * servers with a contact model (the same register decoding as the daemon's), and its robot
 * controller answers move requests over LCM with velocity-limited motion and a little
 * overshoot. The robot's true geometry differs from the nominal one by configured amounts:
 * link lengths, constant joint offsets, per-move joint errors between what the encoders say
 * and where the links are, and a true head offset. The ground truth goes to a JSON file.
 *
 * Its config ([sim]) names the daemon's config for the robot, CAN, sensors and LCM, so the
 * truth never enters the daemon's file. */
#include <headcal/hc_canopen_node.h>
#include <headcal/hc_cli.h>
#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_log.h>
#include <headcal/hc_plan.h>
#include <headcal/hc_sensor_server.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <errno.h>
#include <getopt.h>
#include <json-c/json.h>
#include <libgen.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <systemd/sd-daemon.h>
#include <time.h>
#include <unistd.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

struct sim_cfg {
	char daemon_config[512];
	char truth_file[512];
	double tx, ty;
	int tx_given, ty_given;
	double dl2, dl3;
	double off[4]; /* constant joint offsets q1..q4 (q1 in m) */
	double joint_error;
	double noise;
	double zero[2];
	int zero_given[2];
	double speed_rad, speed_m, overshoot, tau;
	int seed;
};

/* clang-format off */
static const struct hc_cfg_key sim_keys[] = {
	{.name = "daemon_config", .type = HC_CFG_STRING, .offset = offsetof(struct sim_cfg, daemon_config),
	 .size = 512, .required = 1, .present_offset = NOKEY,
	 .help = "the daemon's config (robot, CAN, sensors, LCM), relative to this file"},
	{.name = "truth_file", .type = HC_CFG_STRING, .offset = offsetof(struct sim_cfg, truth_file),
	 .size = 512, .def_str = "", .present_offset = NOKEY,
	 .help = "where to write the ground truth (JSON)"},
	{.name = "tx_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, tx), .min = -1,
	 .max = 1, .present_offset = offsetof(struct sim_cfg, tx_given),
	 .help = "true head offset x (default: nominal + 0.3 mm), m"},
	{.name = "ty_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, ty), .min = -1,
	 .max = 1, .present_offset = offsetof(struct sim_cfg, ty_given),
	 .help = "true head offset y (default: nominal - 0.2 mm), m"},
	{.name = "l2_error_mm", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, dl2),
	 .min = -100, .max = 100, .scale = 1e-3, .present_offset = NOKEY,
	 .help = "true l2 minus nominal, mm"},
	{.name = "l3_error_mm", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, dl3),
	 .min = -100, .max = 100, .scale = 1e-3, .present_offset = NOKEY,
	 .help = "true l3 minus nominal, mm"},
	{.name = "q2_offset_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, off[1]),
	 .min = -10, .max = 10, .scale = DEG, .present_offset = NOKEY,
	 .help = "constant offset: true q2 minus what the encoder says, deg"},
	{.name = "q3_offset_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, off[2]),
	 .min = -10, .max = 10, .scale = DEG, .present_offset = NOKEY, .help = "same for q3, deg"},
	{.name = "q4_offset_deg", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, off[3]),
	 .min = -10, .max = 10, .scale = DEG, .present_offset = NOKEY, .help = "same for q4, deg"},
	{.name = "joint_error_deg", .type = HC_CFG_DOUBLE,
	 .offset = offsetof(struct sim_cfg, joint_error), .def = 0.003, .min = 0, .max = 1,
	 .scale = DEG, .present_offset = NOKEY,
	 .help = "per-move error of a joint that moved (backlash, compliance), 1 sigma, deg"},
	{.name = "sensor_noise_um", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, noise),
	 .def = 0.2, .min = 0, .max = 1000, .scale = 1e-6, .present_offset = NOKEY,
	 .help = "noise of one sensor sample, 1 sigma, um"},
	{.name = "sensor_zero_x_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, zero[0]),
	 .min = -10, .max = 10, .present_offset = offsetof(struct sim_cfg, zero_given[0]),
	 .help = "where the x sensor's zero lies on x0 (default: the planned station), m"},
	{.name = "sensor_zero_y_m", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, zero[1]),
	 .min = -10, .max = 10, .present_offset = offsetof(struct sim_cfg, zero_given[1]),
	 .help = "where the y sensor's zero lies on y0 (default: the planned station), m"},
	{.name = "speed_deg_s", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, speed_rad),
	 .def = 180, .min = 0.1, .max = 100000, .scale = DEG, .present_offset = NOKEY,
	 .help = "joint speed of the controller, deg/s"},
	{.name = "speed_mm_s", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, speed_m),
	 .def = 200, .min = 0.1, .max = 100000, .scale = 1e-3, .present_offset = NOKEY,
	 .help = "prismatic joint speed, mm/s"},
	{.name = "overshoot", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, overshoot),
	 .def = 0.01, .min = 0, .max = 0.5, .present_offset = NOKEY,
	 .help = "overshoot as a share of the move, decaying after arrival"},
	{.name = "settle_tau_s", .type = HC_CFG_DOUBLE, .offset = offsetof(struct sim_cfg, tau),
	 .def = 0.04, .min = 0.001, .max = 10, .present_offset = NOKEY,
	 .help = "time constant of the overshoot's decay, s"},
	{.name = "seed", .type = HC_CFG_INT, .offset = offsetof(struct sim_cfg, seed), .def = 1,
	 .min = 0, .max = 2147483647, .present_offset = NOKEY, .help = "seed of every random draw"},
};
/* clang-format on */

struct sim {
	struct sim_cfg sc;
	struct hc_config cfg;
	struct hc_robot truth; /* true links */
	pthread_mutex_t lock;
	/* robot state (under lock) */
	double q_enc[HC_MAX_JOINTS];  /* what the encoders measure */
	double e_move[HC_MAX_JOINTS]; /* per-move error: true link = q_enc + off + e_move */
	double target[HC_MAX_JOINTS], start[HC_MAX_JOINTS], ov[HC_MAX_JOINTS];
	int moving;
	int64_t seq;
	double t_move, t_arrive, duration;
	int extended[2];
	unsigned long long rng;
	double zero[2];
	/* I/O */
	lcm_t *lcm;
	struct hc_co_node *node[HC_MAX_JOINTS];
	int node_joint[HC_MAX_JOINTS];
	int n_nodes;
	struct hc_can *can;
	int stop_fd;
	pthread_t can_th;
	struct hc_sensor_server *srv[HC_SENSOR_MAX];
	int srv_axis[HC_SENSOR_MAX];
	char ch_req[96], ch_status[96];
};

static double urand(struct sim *s)
{
	s->rng ^= s->rng << 13;
	s->rng ^= s->rng >> 7;
	s->rng ^= s->rng << 17;
	return ((double)(s->rng >> 11) + 0.5) / 9007199254740992.0;
}

static double nrand(struct sim *s)
{
	return sqrt(-2 * log(urand(s))) * cos(2 * M_PI * urand(s));
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The true head position in the base frame (under lock). */
static void true_head(struct sim *s, double p[3])
{
	double q[HC_MAX_JOINTS];
	int j;

	for (j = 0; j < s->truth.n_joints; j++)
		q[j] = s->q_enc[j] + (j < 4 ? s->sc.off[j] : 0) + s->e_move[j];
	hc_robot_flange(&s->truth, q, p);
	if (s->truth.kind == HC_KIN_SCARA) {
		double th = q[1] + q[2] + q[3];
		p[0] += s->truth.tool[0] * cos(th) - s->truth.tool[1] * sin(th);
		p[1] += s->truth.tool[0] * sin(th) + s->truth.tool[1] * cos(th);
	}
}

struct srv_ctx {
	struct sim *s;
	int i;
};
static struct srv_ctx srv_ctx[HC_SENSOR_MAX];

static double sensor_read(void *user)
{
	struct srv_ctx *c = user;
	struct sim *s = c->s;
	const struct hc_sensor_cfg *sc = &s->cfg.sensors.sensor[c->i];
	int a = (int)sc->axis;
	double p[3], u, m;

	pthread_mutex_lock(&s->lock);
	if (sc->extend_coil >= 0 && !s->extended[a]) {
		pthread_mutex_unlock(&s->lock);
		return NAN; /* the probe is back: no contact */
	}
	true_head(s, p);
	u = p[a] - s->zero[a] + nrand(s) * s->sc.noise;
	pthread_mutex_unlock(&s->lock);
	m = sc->direction * u;
	return m;
}

static void sensor_coil(void *user, int extended)
{
	struct srv_ctx *c = user;
	struct sim *s = c->s;

	pthread_mutex_lock(&s->lock);
	s->extended[s->cfg.sensors.sensor[c->i].axis] = extended;
	pthread_mutex_unlock(&s->lock);
}

static void on_sync(void *ctx, struct hc_co_node *node, uint32_t sync)
{
	struct sim *s = ctx;
	int i;

	(void)sync;
	for (i = 0; i < s->n_nodes; i++) {
		const struct hc_encoder_cfg *e;
		double counts;
		int k;
		if (s->node[i] != node)
			continue;
		for (k = 0; k < s->cfg.can.n_encoders; k++)
			if (s->cfg.can.enc[k].joint_index == s->node_joint[i])
				break;
		e = &s->cfg.can.enc[k];
		pthread_mutex_lock(&s->lock);
		counts = (s->q_enc[e->joint_index] - e->offset) * e->direction /
			 (e->prismatic ? 1.0 : 2 * M_PI) * e->counts_per_unit;
		pthread_mutex_unlock(&s->lock);
		counts = llround(counts); /* the encoder's quantisation */
		if (e->range)
			counts = fmod(fmod(counts, (double)e->range) + (double)e->range,
				      (double)e->range);
		hc_co_node_set_position(node, (uint32_t)(int64_t)counts);
	}
}

static void *can_main(void *arg)
{
	struct sim *s = arg;
	int rc = hc_co_node_run(s->node, s->n_nodes, s->can, s->stop_fd, on_sync, s);
	if (rc < 0)
		hc_log(HC_LOG_ERR, "sim: CAN node loop ended: %s", strerror(-rc));
	return NULL;
}

static void send_status(struct sim *s, int64_t seq, int8_t status, const char *msg)
{
	headcal_move_status_t m = {.utime = 0,
				   .robot = s->cfg.robot.name,
				   .seq = seq,
				   .status = status,
				   .message = (char *)msg};
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	m.utime = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
	headcal_move_status_t_publish(s->lcm, s->ch_status, &m);
}

static void on_move(const lcm_recv_buf_t *rbuf, const char *ch, const headcal_move_request_t *m,
		    void *user)
{
	struct sim *s = user;
	const struct hc_robot *r = &s->cfg.robot;
	double dur = 0;
	int j;

	(void)rbuf;
	(void)ch;
	if (!m->robot || strcmp(m->robot, r->name))
		return;
	if (m->num_joints != r->n_joints) {
		send_status(s, m->seq, HEADCAL_MOVE_STATUS_T_FAILED, "wrong number of joints");
		return;
	}
	for (j = 0; j < r->n_joints; j++)
		if (!isfinite(m->target[j]) ||
		    !hc_joint_admissible(&r->joint[j], m->target[j], 1e-9)) {
			char why[96];
			snprintf(why, sizeof(why), "joint %s target outside its limits",
				 r->joint[j].name);
			send_status(s, m->seq, HEADCAL_MOVE_STATUS_T_FAILED, why);
			return;
		}
	send_status(s, m->seq, HEADCAL_MOVE_STATUS_T_ACCEPTED, "");
	pthread_mutex_lock(&s->lock);
	for (j = 0; j < r->n_joints; j++) {
		double v = r->joint[j].type == HC_JOINT_PRISMATIC ? s->sc.speed_m : s->sc.speed_rad;
		double d = fabs(m->target[j] - s->q_enc[j]);
		s->start[j] = s->q_enc[j];
		s->target[j] = m->target[j];
		s->ov[j] = s->sc.overshoot * (m->target[j] - s->q_enc[j]);
		if (d / v > dur)
			dur = d / v;
		/* a joint that moves lands with a new error (backlash, compliance) */
		if (d > 1e-9 && j > 0)
			s->e_move[j] = nrand(s) * s->sc.joint_error;
	}
	s->duration = dur;
	s->t_move = now_s();
	s->moving = 1;
	s->seq = m->seq;
	pthread_mutex_unlock(&s->lock);
	send_status(s, m->seq, HEADCAL_MOVE_STATUS_T_MOVING, "");
}

/* Advance the motion: linear at the speed limit, then a decaying overshoot. */
static void step_motion(struct sim *s)
{
	double t = now_s();
	int64_t done_seq = 0;
	int j;

	pthread_mutex_lock(&s->lock);
	if (s->moving == 1) {
		double f = s->duration > 0 ? (t - s->t_move) / s->duration : 1;
		if (f >= 1) {
			f = 1;
			s->moving = 2;
			s->t_arrive = t;
			done_seq = s->seq;
		}
		for (j = 0; j < s->cfg.robot.n_joints; j++)
			s->q_enc[j] = s->start[j] + f * (s->target[j] - s->start[j]);
	}
	if (s->moving == 2) {
		double dt = t - s->t_arrive, k = exp(-dt / s->sc.tau) * cos(dt / s->sc.tau);
		for (j = 0; j < s->cfg.robot.n_joints; j++)
			s->q_enc[j] = s->target[j] + s->ov[j] * k;
		if (dt > 10 * s->sc.tau) {
			for (j = 0; j < s->cfg.robot.n_joints; j++)
				s->q_enc[j] = s->target[j];
			s->moving = 0;
		}
	}
	pthread_mutex_unlock(&s->lock);
	if (done_seq)
		send_status(s, done_seq, HEADCAL_MOVE_STATUS_T_DONE,
			    ""); /* overshoot still decays */
}

static int write_truth(struct sim *s, const char *path)
{
	const struct hc_robot *r = &s->cfg.robot;
	struct json_object *o = json_object_new_object(), *z = json_object_new_object();
	char tmp[600];
	int a, rc;

	json_object_object_add(o, "robot", json_object_new_string(r->name));
	json_object_object_add(o, "tx_m", json_object_new_double(s->truth.tool[0]));
	json_object_object_add(o, "ty_m", json_object_new_double(s->truth.tool[1]));
	json_object_object_add(o, "l2_m", json_object_new_double(s->truth.l2));
	json_object_object_add(o, "l3_m", json_object_new_double(s->truth.l3));
	json_object_object_add(o, "joint_offsets_sum_rad",
			       json_object_new_double(s->sc.off[1] + s->sc.off[2] + s->sc.off[3]));
	json_object_object_add(o, "joint_error_rad", json_object_new_double(s->sc.joint_error));
	json_object_object_add(o, "sensor_noise_m", json_object_new_double(s->sc.noise));
	json_object_object_add(o, "seed", json_object_new_int(s->sc.seed));
	for (a = 0; a < 2; a++)
		json_object_object_add(z, hc_axis_name(a), json_object_new_double(s->zero[a]));
	json_object_object_add(o, "sensor_zero_true_m", z);
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	rc = json_object_to_file_ext(tmp, o, JSON_C_TO_STRING_PRETTY);
	json_object_put(o);
	if (rc < 0 || rename(tmp, path) < 0)
		return -errno;
	return 0;
}

static int load(struct sim *s, const char *path, struct hc_error *err)
{
	struct hc_ini *ini = hc_ini_load(path, err);
	char dpath[1024], dir[512];
	int rc, a;

	if (!ini)
		return -EINVAL;
	rc = hc_cfg_apply(ini, hc_ini_find_section(ini, "sim"), "sim", sim_keys, N(sim_keys),
			  &s->sc, err);
	if (rc == 0)
		rc = hc_ini_check_all_used(ini, err);
	hc_ini_destroy(ini);
	if (rc < 0)
		return rc;
	snprintf(dir, sizeof(dir), "%s", path);
	if (s->sc.daemon_config[0] == '/')
		snprintf(dpath, sizeof(dpath), "%s", s->sc.daemon_config);
	else
		snprintf(dpath, sizeof(dpath), "%s/%s", dirname(dir), s->sc.daemon_config);
	rc = hc_config_load(dpath, &s->cfg, err);
	if (rc < 0)
		return rc;
	s->truth = s->cfg.robot;
	s->truth.l2 += s->sc.dl2;
	s->truth.l3 += s->sc.dl3;
	s->truth.tool[0] = s->sc.tx_given ? s->sc.tx : s->cfg.robot.tool[0] + 0.0003;
	s->truth.tool[1] = s->sc.ty_given ? s->sc.ty : s->cfg.robot.tool[1] - 0.0002;
	for (a = 0; a < 2; a++) {
		struct hc_axis_plan p;
		s->zero[a] = s->sc.zero[a];
		if (!s->sc.zero_given[a]) {
			hc_error_clear(err);
			if (hc_plan_axis(&s->cfg.robot, &s->cfg.planner, (enum hc_axis)a, &p,
					 err) == 0 &&
			    p.reachable)
				s->zero[a] = p.optimum.s;
			else
				s->zero[a] = 0;
		}
	}
	hc_error_clear(err);
	return 0;
}

static int start_io(struct sim *s, struct hc_error *err)
{
	const struct hc_can_cfg *c = &s->cfg.can;
	struct hc_can_opts o = {0};
	char url[320];
	int i;

	for (i = 0; i < c->n_encoders; i++) {
		const struct hc_encoder_cfg *e = &c->enc[i];
		struct hc_co_node_cfg nc = {0};
		if (e->kind != HC_ENC_CANOPEN)
			return hc_error_set(err, -ENOTSUP,
					    "sim: encoder %s is a raw CAN encoder; the sim "
					    "emulates CANopen ones only",
					    e->joint);
		nc.node_id = e->node_id;
		nc.tpdo = e->tpdo;
		nc.resolution = (uint32_t)e->counts_per_unit;
		nc.range = e->range ? (uint32_t)e->range : nc.resolution;
		nc.heartbeat_ms = e->heartbeat_timeout_ms > 4 ? e->heartbeat_timeout_ms / 4 : 1;
		nc.autostart = 1;
		s->node[s->n_nodes] = hc_co_node_create(&nc);
		if (!s->node[s->n_nodes])
			return hc_error_set(err, -EINVAL, "sim: bad encoder node %d", e->node_id);
		s->node_joint[s->n_nodes++] = e->joint_index;
	}
	o.backend = c->backend;
	snprintf(o.name, sizeof(o.name), "%s", c->backend == HC_CAN_LOCAL ? c->bus : c->interface);
	s->can = hc_can_open(&o, NULL, 0, err);
	if (!s->can)
		return -EIO;
	s->stop_fd = eventfd(0, EFD_CLOEXEC);
	if (pthread_create(&s->can_th, NULL, can_main, s) != 0)
		return hc_error_set(err, -EAGAIN, "sim: cannot start the CAN thread");

	for (i = 0; i < s->cfg.sensors.n_sensors; i++) {
		struct hc_sensor_server_cfg sc = {0};
		const struct hc_sensor_cfg *sen = &s->cfg.sensors.sensor[i];
		srv_ctx[i].s = s;
		srv_ctx[i].i = i;
		sc.bus = s->cfg.sensors.bus[sen->bus];
		sc.sensor = *sen;
		sc.read = sensor_read;
		sc.on_coil = sensor_coil;
		sc.user = &srv_ctx[i];
		s->srv[i] = hc_sensor_server_create(&sc, err);
		if (!s->srv[i])
			return -EIO;
	}

	hc_daemon_lcm_url(&s->cfg.daemon, url, sizeof(url));
	s->lcm = lcm_create(url);
	if (!s->lcm)
		return hc_error_set(err, -EIO, "sim: cannot join LCM at %s", url);
	hc_channel(s->ch_req, sizeof(s->ch_req), s->cfg.robot.name, "MOVE_REQUEST");
	hc_channel(s->ch_status, sizeof(s->ch_status), s->cfg.robot.name, "MOVE_STATUS");
	headcal_move_request_t_subscribe(s->lcm, s->ch_req, on_move, s);
	return 0;
}

static void stop_io(struct sim *s)
{
	uint64_t one = 1;
	int i;

	if (s->stop_fd > 0) {
		if (write(s->stop_fd, &one, sizeof(one)) == sizeof(one))
			pthread_join(s->can_th, NULL);
		close(s->stop_fd);
	}
	for (i = 0; i < HC_SENSOR_MAX; i++)
		hc_sensor_server_destroy(s->srv[i]);
	hc_can_close(s->can);
	for (i = 0; i < s->n_nodes; i++)
		hc_co_node_destroy(s->node[i]);
	if (s->lcm)
		lcm_destroy(s->lcm);
}

int hc_cli_sim(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"truth", required_argument, NULL, 't'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	const char *path = NULL, *truth = NULL;
	static struct sim s;
	struct hc_error err;
	sigset_t mask;
	int c, sfd, tfd, j, rc = HC_EXIT_OK;
	struct itimerspec its = {.it_interval = {0, 1000000}, .it_value = {0, 1000000}};

	while ((c = getopt_long(argc, argv, "c:t:h", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			path = optarg;
			break;
		case 't':
			truth = optarg;
			break;
		case 'h':
			printf("usage: headcal sim --config SIM.conf [--truth FILE]\n\n"
			       "Run a simulated cell: CANopen encoders on the daemon's CAN bus, "
			       "Modbus\n"
			       "sensors, and a robot controller on LCM. Stops on SIGTERM or "
			       "SIGINT.\n");
			return HC_EXIT_OK;
		default:
			return HC_EXIT_USAGE;
		}
	}
	if (!path) {
		fprintf(stderr, "headcal sim: --config SIM.conf is required\n");
		return HC_EXIT_USAGE;
	}
	memset(&s, 0, sizeof(s));
	pthread_mutex_init(&s.lock, NULL);
	hc_error_clear(&err);
	if (load(&s, path, &err) < 0) {
		hc_log(HC_LOG_ERR, "%s", err.msg);
		return HC_EXIT_USAGE;
	}
	s.rng = 0x9E3779B97F4A7C15ULL ^ (unsigned long long)s.sc.seed * 2654435761ULL;
	/* start at the home pose: every joint at 0, or inside its limits */
	for (j = 0; j < s.cfg.robot.n_joints; j++) {
		const struct hc_joint *jt = &s.cfg.robot.joint[j];
		double q = 0;
		if (!hc_joint_admissible(jt, q, 0))
			q = isfinite(jt->min) ? jt->min : jt->max;
		if (jt->type == HC_JOINT_REVOLUTE && j == HC_Q3 && hc_joint_admissible(jt, 0.5, 0))
			q = 0.5; /* away from the stretched singularity */
		s.q_enc[j] = s.target[j] = q;
	}
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	pthread_sigmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	sfd = signalfd(-1, &mask, SFD_CLOEXEC);
	tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC);
	timerfd_settime(tfd, 0, &its, NULL);
	if (start_io(&s, &err) < 0) {
		hc_log(HC_LOG_ERR, "%s", err.msg);
		stop_io(&s);
		return HC_EXIT_FAIL;
	}
	if (truth || s.sc.truth_file[0]) {
		int wr = write_truth(&s, truth ? truth : s.sc.truth_file);
		if (wr < 0) {
			hc_log(HC_LOG_ERR, "sim: cannot write the truth file: %s", strerror(-wr));
			stop_io(&s);
			return HC_EXIT_FAIL;
		}
	}
	hc_log(HC_LOG_NOTICE,
	       "sim: robot %s, %d encoder node(s), %d sensor(s); true head offset (%.4f, %.4f) mm",
	       s.cfg.robot.name, s.n_nodes, s.cfg.sensors.n_sensors, s.truth.tool[0] * 1e3,
	       s.truth.tool[1] * 1e3);
	sd_notify(0, "READY=1");
	for (;;) {
		struct pollfd pfd[3] = {{.fd = sfd, .events = POLLIN},
					{.fd = tfd, .events = POLLIN},
					{.fd = lcm_get_fileno(s.lcm), .events = POLLIN}};
		if (poll(pfd, 3, 1000) < 0) {
			if (errno == EINTR)
				continue;
			rc = HC_EXIT_FAIL;
			break;
		}
		if (pfd[0].revents & POLLIN)
			break;
		if (pfd[2].revents & POLLIN)
			lcm_handle_timeout(s.lcm, 0);
		if (pfd[1].revents & POLLIN) {
			uint64_t n;
			if (read(tfd, &n, sizeof(n)) == sizeof(n))
				step_motion(&s);
		}
	}
	stop_io(&s);
	close(sfd);
	close(tfd);
	return rc;
}
