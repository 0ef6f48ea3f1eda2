/* The simulated cell (a SCARA or any DH chain): encoders on CAN, sensors on Modbus, the
 * controller on LCM, the truth. */
#include "hc_lcm_check.h"
#include "hc_clock.h"
#include "hc_canopen.h"
#include "hc_canopen_node.h"
#include "hc_control.h"
#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_kin.h>
#include <headcal/hc_link.h>
#include <headcal/hc_plan.h>
#include "hc_sensor_server.h"
#include "hc_sim.h"

#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

struct sensor_ctx {
	struct hc_sim *sim;
	int index;
	struct hc_sim_contact contact;
	struct hc_sim_rng rng; /* used on the sensor's server thread only */
	double noise;
	int has_coil;
	int extended; /* written on the server thread, read there too */
};

struct hc_sim {
	struct hc_config cfg;
	struct hc_sim_robot *robot;
	FILE *log;
	/* encoders */
	struct hc_can *can;
	struct hc_co_node *nodes[HC_CAN_MAX_ENCODERS];
	int enc_of_node[HC_CAN_MAX_ENCODERS]; /* index into cfg.can.enc[] */
	int n_nodes;
	int can_stop;
	pthread_t can_thread;
	int can_started;
	int can_rc;
	uint32_t pose_sync; /* the SYNC the cached pose belongs to */
	struct hc_sim_pose sync_pose;
	/* sensors */
	struct sensor_ctx sctx[HC_SENSOR_MAX];
	struct hc_sensor_server *srv[HC_SENSOR_MAX];
	/* controller */
	lcm_t *lcm;
	lcm_subscription_t *sub;
	long bad_requests; /* malformed move requests dropped (hc_lcm_check) */
	/* the authenticated link (docs/security.md): the controller's side */
	int authenticate, have_key;
	struct hc_link_key key;
	struct hc_link_ctrl link;
	long dropped[HC_LINK_VERDICTS]; /* move requests dropped, by reason */
	int64_t next_announce_ns;
	int64_t nonce_drawn_ns; /* when go_idle last drew a nonce */
	int64_t last_utime;	/* of the last status published */
	char ch_request[128], ch_status[128];
	int timerfd;
	int pending;
	int64_t pending_seq, pending_done_ns;
	struct hc_sim_truth truth;
};

__attribute__((format(printf, 3, 4))) static void logf_(struct hc_sim *s, int level,
							const char *fmt, ...)
{
	va_list ap;

	if (!s->log)
		return;
	fprintf(s->log, "<%d>headcal sim: ", level);
	va_start(ap, fmt);
	vfprintf(s->log, fmt, ap);
	va_end(ap);
	fputc('\n', s->log);
	fflush(s->log);
}

static void channel(char *out, size_t len, const char *robot, const char *what)
{
	char up[HC_NAME_MAX];
	size_t i;

	for (i = 0; robot[i] && i + 1 < sizeof(up); i++)
		up[i] = robot[i] == '-' ? '_' : (char)toupper((unsigned char)robot[i]);
	up[i] = '\0';
	snprintf(out, len, "HEADCAL_%s_%s", up, what);
}

/* ---- encoders ---- */

static void on_sync(void *ctx, struct hc_co_node *node, uint32_t sync_count)
{
	struct hc_sim *s = ctx;
	int i;

	if (sync_count != s->pose_sync) { /* one pose for every node of this SYNC */
		hc_sim_robot_pose(s->robot, hc_clock_mono_ns(), &s->sync_pose);
		s->pose_sync = sync_count;
	}
	for (i = 0; i < s->n_nodes; i++)
		if (s->nodes[i] == node) {
			const struct hc_encoder_cfg *e = &s->cfg.can.enc[s->enc_of_node[i]];
			hc_co_node_set_position(
			    node, hc_sim_encoder_counts(e, s->sync_pose.q_enc[e->joint_index]));
		}
}

/* An SDO upload of 6004h or an event-timer TPDO: the joint's position at this moment. */
static void sample_now(void *ctx, struct hc_co_node *node)
{
	struct hc_sim *s = ctx;
	struct hc_sim_pose p;
	int i;

	for (i = 0; i < s->n_nodes; i++)
		if (s->nodes[i] == node) {
			const struct hc_encoder_cfg *e = &s->cfg.can.enc[s->enc_of_node[i]];
			hc_sim_robot_pose(s->robot, hc_clock_mono_ns(), &p);
			hc_co_node_set_position(node,
						hc_sim_encoder_counts(e, p.q_enc[e->joint_index]));
		}
}

static void *can_main(void *arg)
{
	struct hc_sim *s = arg;

	int rc = hc_co_node_run(s->nodes, s->n_nodes, s->can, s->can_stop, on_sync, s);

	__atomic_store_n(&s->can_rc, rc, __ATOMIC_RELEASE);
	return NULL;
}

static int encoders_start(struct hc_sim *s, struct hc_error *err)
{
	const struct hc_can_cfg *cc = &s->cfg.can;
	struct can_filter filt[2 + HC_CAN_MAX_ENCODERS];
	struct hc_can_opts o;
	int i, nf = 0;

	if (!cc->present || cc->n_encoders == 0)
		return hc_error_set(err, -EINVAL,
				    "%s: the simulated cell needs a [can] section and [encoder] "
				    "sections for its joints",
				    s->cfg.path);
	memset(&o, 0, sizeof(o));
	o.backend = cc->backend;
	snprintf(o.name, sizeof(o.name), "%s",
		 cc->backend == HC_CAN_LOCAL ? cc->bus : cc->interface);
	o.rcvbuf = cc->rcvbuf;
	filt[nf].can_id = HC_CO_NMT;
	filt[nf++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
	filt[nf].can_id = HC_CO_SYNC;
	filt[nf++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
	for (i = 0; i < cc->n_encoders; i++) {
		const struct hc_encoder_cfg *e = &cc->enc[i];
		struct hc_co_node_cfg nc = {0};

		if (e->kind != HC_ENC_CANOPEN)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [encoder %s]: the simulated cell emulates "
					    "CANopen (CiA 406) encoders only",
					    s->cfg.path, e->line, e->joint);
		if (e->range > UINT32_MAX)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [encoder %s]: range %" PRIu64
					    " counts does not fit 6002h (UNSIGNED32)",
					    s->cfg.path, e->line, e->joint, e->range);
		const struct hc_sim_joint_cfg *sj = &s->cfg.sim.joint[e->joint_index];
		nc.node_id = e->node_id;
		nc.tpdo = e->tpdo;
		if (e->prismatic) {
			/* a CiA 406 linear encoder states its step in nm (6005h:01) */
			double step = 1e9 / e->counts_per_unit;
			nc.linear = 1;
			nc.step_nm = (uint32_t)nearbyint(step);
			if (nc.step_nm == 0 || fabs(nc.step_nm / step - 1.0) > 1e-9)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [encoder %s]: counts_per_m = %g is a "
						    "step of %g nm: the simulated linear encoder "
						    "has a whole number of nm (6005h:01)",
						    s->cfg.path, e->line_scale, e->joint,
						    e->counts_per_unit, step);
		} else {
			nc.resolution = (uint32_t)e->counts_per_unit;
			nc.range = (uint32_t)e->range;
		}
		nc.heartbeat_ms = sj->encoder_heartbeat_ms >= 0	     ? sj->encoder_heartbeat_ms
				  : e->heartbeat_timeout_ms / 4 > 10 ? e->heartbeat_timeout_ms / 4
								     : 10;
		nc.tpdo_type = sj->encoder_tpdo_type;
		nc.event_timer_ms = sj->encoder_event_timer_ms;
		if (sj->encoder_map_error_first) {
			nc.n_map = 2;
			nc.map[0] = 0x10010008u;
			nc.map[1] = HC_CO_MAP_POSITION;
		}
		nc.autostart = !cc->nmt_start;
		s->nodes[i] = hc_co_node_create(&nc);
		if (!s->nodes[i])
			return hc_error_set(err, -EINVAL,
					    "[encoder %s]: node %d: bad node config (is [sim joint "
					    "%s] encoder_tpdo_type 1-240, 254 or 255?)",
					    e->joint, e->node_id, e->joint);
		hc_co_node_set_sampler(s->nodes[i], sample_now, s);
		s->enc_of_node[i] = i;
		s->n_nodes++;
		filt[nf].can_id = (canid_t)HC_CO_SDO_RX(e->node_id);
		filt[nf++].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
	}
	s->can = hc_can_open(&o, filt, nf, err);
	if (!s->can)
		return err->code ? err->code : -EIO;
	s->can_stop = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (s->can_stop < 0)
		return hc_error_set(err, -errno, "eventfd: %s", strerror(errno));
	s->pose_sync = UINT32_MAX;
	if (pthread_create(&s->can_thread, NULL, can_main, s) != 0)
		return hc_error_set(err, -EAGAIN, "cannot start the encoder thread");
	s->can_started = 1;
	return 0;
}

/* ---- sensors ---- */

static double sensor_read(void *user)
{
	struct sensor_ctx *c = user;
	struct hc_sim_pose p;
	double m;

	hc_sim_robot_pose(c->sim->robot, hc_clock_mono_ns(), &p);
	m = hc_sim_contact_reading(&c->contact, p.head, c->has_coil ? c->extended : 1);
	return isfinite(m) ? m + hc_sim_rng_gauss(&c->rng, c->noise) : m;
}

static void sensor_coil(void *user, int extended)
{
	struct sensor_ctx *c = user;

	c->extended = extended;
}

/* The true end-link axis level with the head at the links' q: for a chain, the flange plus the
 * head's offset along the last joint's axis (the part of the offset the turn does not swing
 * round, a tool z); a SCARA's axis in the plane. */
static void true_axis_at_head(const struct hc_sim *s, const double *q_link, double p[3])
{
	const struct hc_robot *r = &s->cfg.robot;
	const struct hc_joint *last = &r->joint[r->n_joints - 1];
	struct hc_robot truth;
	double T[16], head[3], z[3], h = 0;
	int j;

	hc_sim_robot_true_model(s->robot, &truth);
	hc_robot_flange(&truth, q_link, p);
	if (r->kind == HC_KIN_SCARA)
		return;
	hc_dh_fk(&truth, q_link, T);
	for (j = 0; j < 3; j++) {
		head[j] = T[12 + j] + T[j] * truth.tool[0] + T[4 + j] * truth.tool[1] +
			  T[8 + j] * truth.tool[2];
		/* z_{n-1}, about which the last joint turns: frame n's y and z by its alpha */
		z[j] = T[4 + j] * sin(last->alpha) + T[8 + j] * cos(last->alpha);
	}
	for (j = 0; j < 3; j++)
		h += (head[j] - p[j]) * z[j];
	for (j = 0; j < 3; j++)
		p[j] += h * z[j];
}

/* Which side of the head a sensor sits on for a station at s: beyond the head when the cycle
 * approaches from the base side (approach_mm > 0, the SCARA's case), on the base side when it
 * approaches from further out (approach_mm < 0: a station at the base end of its branch). */
static int sensor_side(const struct hc_sim *s, double station_s)
{
	int side = station_s >= 0 ? 1 : -1;

	return s->cfg.cycle.approach_m < 0 ? -side : side;
}

/* Where a sensor goes: at the planned station of its axis, facing the head from the side the
 * cycle does not approach from, the probe at mid-stroke around the end-link axis (or at the
 * configured position). */
static int sensor_place(struct hc_sim *s, int i, struct hc_error *err)
{
	const struct hc_sensor_cfg *sc = &s->cfg.sensors.sensor[i];
	const struct hc_sim_sensor_cfg *xc = &s->cfg.sim.sensor[i];
	struct hc_sim_truth_sensor *t = &s->truth.sensor[i];
	struct sensor_ctx *c = &s->sctx[i];
	struct hc_axis_plan plan;
	int a = sc->axis == HC_AXIS_X ? 0 : 1, side = 1, j, rc;
	double mid = NAN, q_link[HC_MAX_JOINTS], p_nom[3], p_true[3];

	memcpy(t->name, sc->name, sizeof(t->name)); /* both HC_SENSOR_NAME_MAX */
	t->name[sizeof(t->name) - 1] = '\0';
	t->axis = sc->axis;
	t->station_s = NAN;
	t->zero_nominal = NAN;
	rc = hc_plan_axis(&s->cfg.robot, &s->cfg.planner, sc->axis, &plan, err);
	if (rc < 0)
		return rc;
	if (plan.reachable) {
		t->station_s = plan.optimum.s;
		memcpy(t->q_station, plan.optimum.q, sizeof(t->q_station));
		for (j = 0; j < s->cfg.robot.n_joints; j++)
			q_link[j] = plan.optimum.q[j] + s->cfg.sim.joint[j].offset;
		/* the end-link axis point (a SCARA's hc_scara_axis and q1): nominal, the flange
		 * the daemon's evaluation takes; true, level with the head */
		hc_robot_flange(&s->cfg.robot, plan.optimum.q, p_nom);
		true_axis_at_head(s, q_link, p_true);
		side = sensor_side(s, plan.optimum.s);
		mid = p_true[a] + side * s->cfg.sim.head_radius;
	}
	if (xc->position_given) {
		mid = xc->position;
		side = sensor_side(s, mid);
	} else if (!plan.reachable) {
		return hc_error_set(err, -EDOM,
				    "[sensor %s]: axis %s has no admissible station (%s); give "
				    "[sim sensor %s] position_mm",
				    sc->name, hc_axis_name(sc->axis), plan.reason, sc->name);
	}
	hc_sim_contact_place(&c->contact, sc, side, mid, xc->lateral, xc->face_radius,
			     s->cfg.sim.head_radius, xc->retract);
	t->side = side;
	t->tip = c->contact.tip;
	t->zero = hc_sim_contact_zero(&c->contact);
	if (plan.reachable)
		t->zero_nominal = t->zero + (p_nom[a] - p_true[a]);
	return 0;
}

/* The simulated probes reach the position the coil asks this long after it was written:
 * their probe_state, when the config reads one, follows. */
#define SIM_PROBE_TRAVEL_MS 30

static int sensors_start(struct hc_sim *s, struct hc_error *err)
{
	const struct hc_sensors_cfg *sc = &s->cfg.sensors;
	int i, k, rc;

	for (i = 0; i < sc->n_sensors; i++) {
		struct hc_sensor_server_cfg srv = {0};
		struct sensor_ctx *c = &s->sctx[i];

		for (k = 0; k < i; k++)
			if (sc->sensor[k].bus == sc->sensor[i].bus)
				return hc_error_set(
				    err, -EINVAL,
				    "%s:%d: [sensor %s]: the simulated cell serves "
				    "one sensor per [modbus] bus (%s already has %s)",
				    s->cfg.path, sc->sensor[i].line, sc->sensor[i].name,
				    sc->bus[sc->sensor[i].bus].name, sc->sensor[k].name);
		rc = sensor_place(s, i, err);
		if (rc < 0)
			return rc;
		c->sim = s;
		c->index = i;
		c->noise = s->cfg.sim.sensor[i].noise;
		c->has_coil = sc->sensor[i].extend_coil >= 0;
		hc_sim_rng_seed(&c->rng, (uint64_t)s->cfg.sim.seed, 100 + (uint64_t)i);
		srv.bus = sc->bus[sc->sensor[i].bus];
		srv.sensor = sc->sensor[i];
		srv.read = sensor_read;
		srv.on_coil = sensor_coil;
		srv.user = c;
		srv.probe_travel_ms = SIM_PROBE_TRAVEL_MS;
		s->srv[i] = hc_sensor_server_create(&srv, err);
		if (!s->srv[i])
			return err->code ? err->code : -EIO;
		s->truth.n_sensors = i + 1;
		logf_(s, 6, "sensor %s (axis %s) on %s:%d, zero at %.6f mm, probe tip at %.6f mm",
		      sc->sensor[i].name, hc_axis_name(sc->sensor[i].axis), srv.bus.host,
		      hc_sensor_server_port(s->srv[i]), s->truth.sensor[i].zero * 1e3,
		      s->truth.sensor[i].tip * 1e3);
	}
	return 0;
}

/* ---- controller ---- */

int hc_sim_key_load(const struct hc_config *cfg, struct hc_link_key *key, struct hc_error *err)
{
	/* the daemon's rule: not readable by the operators' group (when it exists here) */
	gid_t operators = (gid_t)-1;
	struct hc_error ignored;

	if (hc_control_group(cfg->daemon.operator_group, &operators, &ignored) < 0)
		operators = (gid_t)-1;
	return hc_link_key_load_for(cfg->cycle.key_file, operators, key, err);
}

static void publish_status(struct hc_sim *s, int64_t seq, int status, const char *msg)
{
	headcal_move_status_t m = {
	    .utime = hc_clock_utime(),
	    .robot = s->cfg.robot.name,
	    .seq = seq,
	    .status = (int8_t)status,
	    .message = (char *)msg,
	};
	uint8_t tag[HC_LINK_TAG_LEN];

	/* strictly increasing: the daemon learns a nonce only from a status newer than every one
	 * it took (docs/security.md) */
	if (m.utime <= s->last_utime)
		m.utime = s->last_utime + 1;
	s->last_utime = m.utime;
	hc_link_ctrl_stamp(&s->link, &m);
	if (s->have_key && hc_link_sign_status(&s->key, &m, tag) < 0)
		return;
	headcal_move_status_t_publish(s->lcm, s->ch_status, &m);
}

/* The controller goes idle (a move done, a stop taken), or has idled HC_LINK_IDLE_RENEW_MS: a
 * new nonce (docs/security.md). */
static void go_idle(struct hc_sim *s)
{
	s->nonce_drawn_ns = hc_clock_mono_ns();
	if (s->authenticate && hc_link_ctrl_idle(&s->link) < 0)
		logf_(s, 3, "getrandom: no new nonce; only stops are taken until the next");
}

/* While idle the controller tells its nonce (and the session it follows), twice a second: the
 * daemon sends nothing before it has heard one. A nonce idle for HC_LINK_IDLE_RENEW_MS is drawn
 * again first: a request recorded but never delivered (its daemon gone) dies with it. */
static void announce(struct hc_sim *s, int64_t now)
{
	if (now < s->next_announce_ns)
		return;
	s->next_announce_ns = now + 500000000LL;
	if (s->pending)
		return;
	if (now - s->nonce_drawn_ns >= HC_LINK_IDLE_RENEW_MS * 1000000LL)
		go_idle(s);
	publish_status(s, 0, HEADCAL_MOVE_STATUS_T_IDLE, "");
}

/* Is the request the daemon's own, fresh, and for this session? Counted and logged when not. */
static int request_trusted(struct hc_sim *s, const headcal_move_request_t *m)
{
	enum hc_link_verdict v;
	long n;

	if (!s->authenticate)
		return strcmp(m->robot, s->cfg.robot.name) == 0;
	v = s->have_key ? hc_link_ctrl_check(&s->link, &s->key, m) : HC_LINK_BAD_TAG;
	if (v == HC_LINK_OK)
		return 1;
	if (v == HC_LINK_OTHER_ROBOT)
		return 0; /* another robot's request on a shared channel name */
	n = ++s->dropped[v];
	if (n <= 20 || n % 100 == 0)
		logf_(s, 5, "move request %" PRId64 " dropped (%s; %ld so far)%s", m->seq,
		      hc_link_verdict_name(v), n, s->have_key ? "" : ": no [motion] key_file");
	return 0;
}

static void arm_timer(struct hc_sim *s, int64_t at_ns)
{
	struct itimerspec its = {0};

	if (at_ns > 0) {
		its.it_value.tv_sec = at_ns / 1000000000LL;
		its.it_value.tv_nsec = at_ns % 1000000000LL;
	}
	timerfd_settime(s->timerfd, TFD_TIMER_ABSTIME, &its, NULL);
}

static void on_move_request(const lcm_recv_buf_t *rbuf, const char *channel,
			    const headcal_move_request_t *m, void *user)
{
	struct hc_sim *s = user;
	const struct hc_robot *r = &s->cfg.robot;
	double target[HC_MAX_JOINTS] = {0};
	unsigned mask = 0;
	char why[160];
	int i, j;
	int64_t now = hc_clock_mono_ns();

	(void)rbuf;
	(void)channel;
	if (!request_trusted(s, m))
		return;
	if (hc_link_is_stop(m)) { /* a stop request: answered, so the daemon knows it took */
		hc_sim_robot_stop(s->robot, now);
		/* idle from here: a new nonce, which the answers below carry (anything recorded
		 * but not delivered before is refused from now on) */
		go_idle(s);
		if (s->pending && s->pending_seq != m->seq) {
			snprintf(why, sizeof(why), "stopped by request %" PRId64, m->seq);
			publish_status(s, s->pending_seq, HEADCAL_MOVE_STATUS_T_FAILED, why);
		}
		s->pending = 0;
		arm_timer(s, 0);
		publish_status(s, m->seq, HEADCAL_MOVE_STATUS_T_DONE, "stopped");
		logf_(s, 6, "move %" PRId64 ": stop", m->seq);
		return;
	}
	why[0] = '\0';
	for (i = 0; i < m->num_joints && !why[0]; i++) {
		for (j = 0; j < r->n_joints; j++)
			if (!strcmp(r->joint[j].name, m->joint_name[i]))
				break;
		if (j == r->n_joints) {
			snprintf(why, sizeof(why), "unknown joint '%s'", m->joint_name[i]);
		} else if (!isfinite(m->target[i])) {
			snprintf(why, sizeof(why), "joint %s: target is not a number",
				 r->joint[j].name);
		} else if (m->target[i] < r->joint[j].min - 1e-9 ||
			   m->target[i] > r->joint[j].max + 1e-9) {
			int rev = r->joint[j].type == HC_JOINT_REVOLUTE;
			double k = rev ? 180 / M_PI : 1e3;
			snprintf(why, sizeof(why),
				 "joint %s: target %.4f %s is outside [%.4f, %.4f]",
				 r->joint[j].name, m->target[i] * k, rev ? "deg" : "mm",
				 r->joint[j].min * k, r->joint[j].max * k);
		} else {
			target[j] = m->target[i];
			mask |= 1u << j;
		}
	}
	if (why[0]) {
		publish_status(s, m->seq, HEADCAL_MOVE_STATUS_T_FAILED, why);
		logf_(s, 4, "move %" PRId64 " refused: %s", m->seq, why);
		return;
	}
	if (s->pending && s->pending_seq != m->seq) {
		snprintf(why, sizeof(why), "superseded by request %" PRId64, m->seq);
		publish_status(s, s->pending_seq, HEADCAL_MOVE_STATUS_T_FAILED, why);
	}
	publish_status(s, m->seq, HEADCAL_MOVE_STATUS_T_ACCEPTED, "");
	s->pending_done_ns = hc_sim_robot_move(s->robot, target, mask, now);
	s->pending_seq = m->seq;
	s->pending = 1;
	publish_status(s, m->seq, HEADCAL_MOVE_STATUS_T_MOVING, "");
	logf_(s, 7, "move %" PRId64 ": in position in %.3f s", m->seq,
	      (double)(s->pending_done_ns - now) * 1e-9);
	arm_timer(s, s->pending_done_ns > now ? s->pending_done_ns : now + 1);
}

HC_LCM_CHECKED_HANDLER(on_move_request_raw, headcal_move_request_t, hc_lcm_decode_move_request,
		       on_move_request, &((struct hc_sim *)user_)->bad_requests)

static void on_timer(struct hc_sim *s)
{
	uint64_t n;

	if (read(s->timerfd, &n, sizeof(n)) < 0 && errno != EAGAIN)
		return;
	if (s->pending && hc_clock_mono_ns() >= s->pending_done_ns) {
		s->pending = 0;
		go_idle(s);
		publish_status(s, s->pending_seq, HEADCAL_MOVE_STATUS_T_DONE, "");
	}
}

static int controller_start(struct hc_sim *s, const char *url, struct hc_error *err)
{
	char cfg_url[320];

	if (!url || !*url) { /* the daemon's: [lcm] url and ttl, or LCM_DEFAULT_URL */
		hc_daemon_lcm_url(&s->cfg.daemon, cfg_url, sizeof(cfg_url));
		url = cfg_url;
	}
	channel(s->ch_request, sizeof(s->ch_request), s->cfg.robot.name, "MOVE_REQUEST");
	channel(s->ch_status, sizeof(s->ch_status), s->cfg.robot.name, "MOVE_STATUS");
	s->lcm = lcm_create(url && *url ? url : NULL);
	if (!s->lcm)
		return hc_error_set(err, -ENETUNREACH,
				    "LCM %s: cannot join (udpm needs a multicast route: ip route "
				    "add 224.0.0.0/4 dev lo)",
				    url && *url ? url : "default URL");
	s->sub = lcm_subscribe(s->lcm, s->ch_request, on_move_request_raw, s);
	if (!s->sub)
		return hc_error_set(err, -EIO, "LCM: cannot subscribe to %s", s->ch_request);
	s->timerfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
	if (s->timerfd < 0)
		return hc_error_set(err, -errno, "timerfd: %s", strerror(errno));
	/* the same key and rules as the daemon's ([motion] key_file, authenticate) */
	s->authenticate = s->cfg.cycle.authenticate;
	if (hc_link_ctrl_init(&s->link, s->cfg.robot.name) < 0)
		return hc_error_set(err, -EIO, "getrandom: no nonce for the controller");
	if (s->cfg.cycle.key_file[0]) {
		int rc = hc_sim_key_load(&s->cfg, &s->key, err);
		if (rc < 0)
			return rc;
		s->have_key = 1;
	} else if (s->authenticate && s->cfg.cycle.motion == HC_MOTION_LCM) {
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: [motion] mode = lcm needs key_file (the robot-controller "
		    "link key: headcal keygen FILE), or authenticate = false",
		    s->cfg.path, s->cfg.cycle.mode_line);
	}
	if (!s->authenticate)
		logf_(s, 4,
		      "the controller link is not authenticated ([motion] authenticate = "
		      "false): any sender on the LCM network can move the robot");
	return 0;
}

/* ---- the cell ---- */

static void truth_fill(struct hc_sim *s)
{
	const struct hc_robot *r = &s->cfg.robot;
	struct hc_sim_truth *t = &s->truth;
	double sum = 0;
	int j;

	snprintf(t->robot, sizeof(t->robot), "%s", r->name);
	t->seed = s->cfg.sim.seed;
	memcpy(t->head_link, s->cfg.sim.head, sizeof(t->head_link));
	/* theta = q2 + q3 + q4: the encoders see it short by the constant offsets' sum (a
	 * chain's: truth_head_chain, once its station is known) */
	for (j = HC_Q2; j <= HC_Q4 && r->kind == HC_KIN_SCARA; j++)
		sum += s->cfg.sim.joint[j].offset;
	t->head[0] = cos(sum) * t->head_link[0] - sin(sum) * t->head_link[1];
	t->head[1] = sin(sum) * t->head_link[0] + cos(sum) * t->head_link[1];
	t->head_radius = s->cfg.sim.head_radius;
	if (r->kind == HC_KIN_SCARA) {
		t->l2_nominal = r->l2;
		t->l3_nominal = r->l3;
		t->l2 = r->l2 + s->cfg.sim.l2_error;
		t->l3 = r->l3 + s->cfg.sim.l3_error;
	} else { /* a chain has no l2, l3: its geometry errors are the joints' offsets */
		t->l2_nominal = t->l3_nominal = t->l2 = t->l3 = NAN;
	}
	t->n_joints = r->n_joints;
	for (j = 0; j < r->n_joints; j++) {
		snprintf(t->joint_name[j], sizeof(t->joint_name[j]), "%s", r->joint[j].name);
		t->joint_offset[j] = s->cfg.sim.joint[j].offset;
		t->joint_sigma[j] = s->cfg.sim.joint[j].sigma;
	}
}

/* A chain's head offset in the end-link frame the encoders define: the true head offset from
 * the true end-link axis (the true chain at q + offsets), in the nominal last frame at the
 * encoders' q. A SCARA's is its offsets' sum exactly; a chain's depends a little on the pose
 * (offsets of joints that tilt the end link), so it is taken at the first planned station (q0 when
 * none). */
static void truth_head_chain(struct hc_sim *s, const double *q0)
{
	const struct hc_robot *r = &s->cfg.robot;
	const struct hc_joint *last = &r->joint[r->n_joints - 1];
	const double *q = q0;
	struct hc_robot truth;
	double q_link[HC_MAX_JOINTS], Tn[16], Tt[16], d[3], z[3], h = 0;
	int i, j;

	for (i = 0; i < s->truth.n_sensors; i++)
		if (isfinite(s->truth.sensor[i].station_s)) {
			q = s->truth.sensor[i].q_station;
			break;
		}
	hc_sim_robot_true_model(s->robot, &truth);
	for (j = 0; j < r->n_joints; j++)
		q_link[j] = q[j] + s->cfg.sim.joint[j].offset;
	hc_dh_fk(r, q, Tn);
	hc_dh_fk(&truth, q_link, Tt);
	for (j = 0; j < 3; j++) { /* the true head offset in the base frame */
		d[j] =
		    Tt[j] * truth.tool[0] + Tt[4 + j] * truth.tool[1] + Tt[8 + j] * truth.tool[2];
		z[j] = Tt[4 + j] * sin(last->alpha) + Tt[8 + j] * cos(last->alpha);
	}
	/* what the turn swings round: the offset across the true last joint's axis z_{n-1} (a
	 * tool z along it stays, and goes into the sensors' zeros: true_axis_at_head) */
	for (j = 0; j < 3; j++)
		h += d[j] * z[j];
	for (j = 0; j < 3; j++)
		d[j] -= h * z[j];
	for (i = 0; i < 2; i++) /* in the nominal last frame: its axes are Tn's columns */
		s->truth.head[i] = Tn[4 * i] * d[0] + Tn[4 * i + 1] * d[1] + Tn[4 * i + 2] * d[2];
}

/* Where the robot starts: joints at 0 (a SCARA's elbow at 90 deg, away from the sensors),
 * inside their limits. */
static void home(const struct hc_config *cfg, double *q)
{
	int j, scara = cfg->robot.kind == HC_KIN_SCARA;

	for (j = 0; j < cfg->robot.n_joints; j++) {
		const struct hc_joint *jt = &cfg->robot.joint[j];
		double v = !scara	? 0
			   : j == HC_Q1 ? cfg->planner.height
			   : j == HC_Q3 ? M_PI / 2
					: 0;

		if (v < jt->min || v > jt->max)
			v = isfinite(jt->min) && isfinite(jt->max) ? 0.5 * (jt->min + jt->max)
			    : isfinite(jt->min)			   ? jt->min
								   : jt->max;
		q[j] = v;
	}
}

struct hc_sim *hc_sim_create(const struct hc_config *cfg, const struct hc_sim_opts *opts,
			     struct hc_error *err)
{
	struct hc_sim *s;
	double q0[HC_MAX_JOINTS] = {0};
	const char *truth_path;
	int rc;

	if (cfg->robot.kind != HC_KIN_SCARA && (cfg->sim.l2_error != 0 || cfg->sim.l3_error != 0)) {
		hc_error_set(err, -EINVAL,
			     "%s: [sim] l2_error_mm and l3_error_mm are a SCARA's link lengths; a "
			     "chain's true geometry is its [sim joint N] offsets",
			     cfg->path);
		return NULL;
	}
	s = calloc(1, sizeof(*s));
	if (!s) {
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	s->cfg = *cfg;
	s->can_stop = s->timerfd = -1;
	s->log = opts ? opts->log : NULL;
	home(cfg, q0);
	s->robot = hc_sim_robot_create(&cfg->robot, &cfg->sim, q0, hc_clock_mono_ns());
	if (!s->robot) {
		hc_error_set(err, -ENOMEM, "cannot create the simulated robot");
		goto fail;
	}
	truth_fill(s);
	rc = sensors_start(s, err);
	if (rc == 0)
		rc = controller_start(s, opts ? opts->lcm_url : NULL, err);
	if (rc == 0)
		rc = encoders_start(s, err);
	if (rc < 0)
		goto fail;
	if (cfg->robot.kind != HC_KIN_SCARA)
		truth_head_chain(s, q0);
	truth_path = opts && opts->truth_path ? opts->truth_path : cfg->sim.truth_file;
	if (truth_path && *truth_path && hc_sim_truth_write(truth_path, &s->truth, err) < 0)
		goto fail;
	logf_(s, 6, "robot %s: %d encoders on %s %s, %d sensors; true head (%.4f, %.4f) mm",
	      cfg->robot.name, s->n_nodes, hc_can_backend_name(cfg->can.backend),
	      cfg->can.backend == HC_CAN_LOCAL ? cfg->can.bus : cfg->can.interface,
	      s->truth.n_sensors, s->truth.head[0] * 1e3, s->truth.head[1] * 1e3);
	return s;
fail:
	hc_sim_destroy(s);
	return NULL;
}

int hc_sim_run(struct hc_sim *s, int stop_fd)
{
	for (;;) {
		struct pollfd pfd[3] = {{.fd = stop_fd, .events = POLLIN},
					{.fd = lcm_get_fileno(s->lcm), .events = POLLIN},
					{.fd = s->timerfd, .events = POLLIN}};
		int rc = poll(pfd, 3, 100);

		if (rc < 0 && errno != EINTR)
			return -errno;
		if (pfd[0].revents & (POLLIN | POLLHUP))
			return 0;
		if (pfd[1].revents & POLLIN)
			lcm_handle(s->lcm);
		if (pfd[2].revents & POLLIN)
			on_timer(s);
		announce(s, hc_clock_mono_ns());
		rc = __atomic_load_n(&s->can_rc, __ATOMIC_ACQUIRE);
		if (rc < 0) {
			logf_(s, 3, "encoder bus failed: %s", strerror(-rc));
			return rc;
		}
	}
}

void hc_sim_destroy(struct hc_sim *s)
{
	int i;

	if (!s)
		return;
	if (s->can_started) {
		uint64_t one = 1;
		if (write(s->can_stop, &one, sizeof(one)) == (ssize_t)sizeof(one))
			pthread_join(s->can_thread, NULL);
	}
	if (s->can_stop >= 0)
		close(s->can_stop);
	hc_can_close(s->can);
	for (i = 0; i < s->n_nodes; i++)
		hc_co_node_destroy(s->nodes[i]);
	for (i = 0; i < HC_SENSOR_MAX; i++)
		hc_sensor_server_destroy(s->srv[i]);
	if (s->bad_requests)
		fprintf(stderr, "headcal sim: %ld malformed move requests dropped\n",
			s->bad_requests);
	for (i = 1; i < HC_LINK_VERDICTS; i++)
		if (s->dropped[i])
			logf_(s, 5, "%ld move requests dropped: %s", s->dropped[i],
			      hc_link_verdict_name((enum hc_link_verdict)i));
	explicit_bzero(&s->key, sizeof(s->key));
	if (s->lcm) {
		if (s->sub)
			lcm_unsubscribe(s->lcm, s->sub);
		lcm_destroy(s->lcm);
	}
	if (s->timerfd >= 0)
		close(s->timerfd);
	hc_sim_robot_destroy(s->robot);
	free(s);
}

const struct hc_sim_truth *hc_sim_truth(const struct hc_sim *s)
{
	return &s->truth;
}

struct hc_sim_robot *hc_sim_robot(struct hc_sim *s)
{
	return s->robot;
}
