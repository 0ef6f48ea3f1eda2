/* The CANopen master: preallocated per-joint state fed by frames; the acquisition thread
 * drives it (sync_sent, rx, tick); start-up checks and configures each node over blocking SDO
 * transfers. */
#include "hc_canopen.h"
#include "hc_clock.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <linux/can/error.h>

#define MS 1000000LL

struct co_joint {
	struct hc_encoder_cfg cfg;
	struct hc_enc_state es;
	struct hc_joint_state st;
	int64_t last_hb_mono;
	int64_t last_sample_mono;
	int hb_seen;
	int have_sample;
	int64_t t_sample; /* when the position was taken: its SYNC, or its receive time */
	int awaiting;	  /* a SYNC is waiting for this joint's TPDO */
	struct hc_co_identity id;
	/* boot-ups after start-up (written by the acquisition thread) and the last one the
	 * reconfiguration thread answered: the node waits for it while they differ */
	atomic_uint boot, configured;
};

struct hc_canopen {
	struct hc_can_cfg cfg;
	int n;
	struct co_joint j[HC_CAN_MAX_ENCODERS];
	struct hc_canopen_bus bus;
	uint32_t sync;
	int64_t sync_real_ns;		   /* CLOCK_REALTIME just before the latest SYNC */
	int64_t sync_mono, prev_sync_mono; /* CLOCK_MONOTONIC of the latest two SYNCs */
	int64_t start_mono;
	int64_t period_ns;
	int started;	      /* start-up done: a boot-up now means a reboot */
	uint8_t restart[128]; /* nodes waiting for an NMT start */
	int cancel_fd;	      /* readable: SDO transfers give up (-1: none) */
	/* the one SDO transfer of start-up */
	int sdo_node, sdo_pending, sdo_done, sdo_download;
	uint16_t sdo_index;
	uint8_t sdo_sub;
	struct hc_sdo_answer sdo_ans;
};

struct hc_canopen *hc_canopen_create(const struct hc_can_cfg *cfg, struct hc_error *err)
{
	struct hc_canopen *co;
	int i;

	co = calloc(1, sizeof(*co));
	if (!co) {
		hc_error_set(err, -ENOMEM, "CANopen: out of memory");
		return NULL;
	}
	co->cfg = *cfg;
	co->n = cfg->n_encoders;
	co->period_ns = (int64_t)(cfg->sync_period_ms * 1e6);
	co->start_mono = hc_clock_mono_ns();
	co->cancel_fd = -1;
	for (i = 0; i < co->n; i++) {
		struct co_joint *j = &co->j[i];
		j->cfg = cfg->enc[i];
		j->st.nmt_state =
		    j->cfg.kind == HC_ENC_CANOPEN ? HC_NMT_UNKNOWN : HC_NMT_OPERATIONAL;
		if (j->cfg.counts_per_unit <= 0 ||
		    (j->cfg.direction != 1 && j->cfg.direction != -1)) {
			hc_error_set(err, -EINVAL, "CANopen: encoder %s: bad scale or direction",
				     j->cfg.joint);
			free(co);
			return NULL;
		}
	}
	return co;
}

void hc_canopen_destroy(struct hc_canopen *co)
{
	free(co);
}

static int add_filter(struct can_filter *out, int max, int *n, canid_t id)
{
	canid_t mask = (id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK;
	int i;

	for (i = 0; i < *n; i++)
		if (out[i].can_id == id)
			return 0;
	if (*n == max)
		return -ENOSPC;
	out[*n].can_id = id;
	out[*n].can_mask = mask | CAN_EFF_FLAG | CAN_RTR_FLAG;
	(*n)++;
	return 0;
}

int hc_canopen_filters(const struct hc_canopen *co, struct can_filter *out, int max)
{
	int n = 0, i;

	for (i = 0; i < co->n; i++) {
		const struct hc_encoder_cfg *c = &co->j[i].cfg;
		if (add_filter(out, max, &n, c->map.can_id) < 0)
			return -ENOSPC;
		if (c->kind != HC_ENC_CANOPEN)
			continue;
		if (add_filter(out, max, &n, HC_CO_HB(c->node_id)) < 0 ||
		    add_filter(out, max, &n, HC_CO_SDO_TX(c->node_id)) < 0 ||
		    add_filter(out, max, &n, HC_CO_EMCY(c->node_id)) < 0)
			return -ENOSPC;
	}
	return n;
}

void hc_canopen_sync_sent(struct hc_canopen *co, uint32_t sync, int64_t mono_ns, int64_t real_ns)
{
	int i;

	co->prev_sync_mono = co->sync_mono;
	co->sync_mono = mono_ns;
	co->sync = sync;
	co->sync_real_ns = real_ns;
	for (i = 0; i < co->n; i++) {
		struct co_joint *j = &co->j[i];
		if (j->cfg.kind != HC_ENC_CANOPEN)
			continue;
		if (j->awaiting && j->st.nmt_state == HC_NMT_OPERATIONAL)
			j->st.missed++;
		j->awaiting = 1;
		j->st.flags &= ~HC_JS_FRESH;
	}
}

/* Rebooted after start-up and not configured again yet. */
static int reconf_waiting(const struct co_joint *j)
{
	return atomic_load_explicit(&j->boot, memory_order_relaxed) !=
	       atomic_load_explicit(&j->configured, memory_order_acquire);
}

static void sample(struct hc_canopen *co, struct co_joint *j, const struct hc_can_rx *rx,
		   int64_t mono_ns)
{
	int64_t raw, t, ts = (int64_t)rx->ts.tv_sec * 1000000000LL + rx->ts.tv_nsec;
	double pos = j->st.pos;
	int late, waiting = reconf_waiting(j);

	if (hc_raw_extract(&j->cfg.map, &rx->frame, &raw) < 0) {
		j->st.garbled++;
		return;
	}
	/* a node that started by itself with its defaults while it waits for its configuration:
	 * its frames are not fed to the decoder (a maker's mapping would step the turn count by
	 * garbage), which starts afresh from the first one after (see the boot-up in
	 * hc_canopen_rx) */
	if (!waiting)
		pos = hc_enc_update(&j->cfg, &j->es, raw);
	late = j->cfg.kind == HC_ENC_CANOPEN && co->sync && (rx->flags & HC_CAN_RX_KERNTS) &&
	       ts < co->sync_real_ns;
	/* a CiA 406 encoder latches its position at the SYNC it answers: time the sample by
	 * that SYNC, so a late frame does not fake a speed; free-running ones by receive time */
	t = j->cfg.kind == HC_ENC_CANOPEN && co->sync ? (late ? co->prev_sync_mono : co->sync_mono)
						      : ts;
	if (!waiting) {
		if (j->have_sample) {
			int64_t dt = t - j->t_sample;
			j->st.vel = dt > 0 ? (pos - j->st.pos) / ((double)dt * 1e-9) : j->st.vel;
		}
		j->t_sample = t;
		j->have_sample = 1;
		j->st.pos = pos;
	}
	j->st.raw = raw;
	j->st.ts_ns = ts;
	j->st.mono_ns = mono_ns;
	j->st.samples++;
	j->last_sample_mono = mono_ns;
	j->st.flags |= HC_JS_VALID;
	if (late) {
		j->st.sync = co->sync - 1; /* it arrived before the latest SYNC went out */
		j->st.late++;
	} else {
		j->st.sync = co->sync;
		j->awaiting = 0;
		j->st.flags |= HC_JS_FRESH;
	}
	if (waiting)
		j->st.flags &= ~HC_JS_VALID;
	if (j->es.out_of_range)
		j->st.flags |= HC_JS_OUT_OF_RANGE;
	else
		j->st.flags &= ~HC_JS_OUT_OF_RANGE;
	if (j->cfg.kind == HC_ENC_CANOPEN) {
		/* PDOs flow in operational state only (CiA 301): the TPDO says so before the
		 * next heartbeat does */
		j->st.nmt_state = HC_NMT_OPERATIONAL;
		j->st.flags |= HC_JS_OPERATIONAL;
	} else {
		j->last_hb_mono = mono_ns; /* frames are the raw encoder's sign of life */
		j->hb_seen = 1;
		j->st.flags |= HC_JS_HEARTBEAT | HC_JS_OPERATIONAL;
	}
}

int hc_canopen_rx(struct hc_canopen *co, const struct hc_can_rx *rx, int64_t mono_ns)
{
	const struct can_frame *f = &rx->frame;
	int i, node, state;

	if (f->can_id & CAN_ERR_FLAG) {
		co->bus.err_frames++;
		hc_can_err_decode(f, &co->bus.last_err);
		if (co->bus.last_err.bus_off)
			co->bus.bus_off++;
		return -1;
	}
	for (i = 0; i < co->n; i++)
		if (!(f->can_id & CAN_RTR_FLAG) &&
		    co->j[i].cfg.map.can_id == (f->can_id & (CAN_EFF_FLAG | CAN_EFF_MASK))) {
			sample(co, &co->j[i], rx, mono_ns);
			return i;
		}
	if (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
		co->bus.unexpected++;
		return -1;
	}
	if (hc_co_heartbeat_parse(f, &node, &state) == 0) {
		int found = 0;
		for (i = 0; i < co->n; i++) {
			struct co_joint *j = &co->j[i];
			if (j->cfg.kind != HC_ENC_CANOPEN || j->cfg.node_id != node)
				continue;
			found = 1;
			j->st.nmt_state = state;
			j->last_hb_mono = mono_ns;
			j->hb_seen = 1;
			j->st.flags |= HC_JS_HEARTBEAT;
			if (state == HC_NMT_OPERATIONAL)
				j->st.flags |= HC_JS_OPERATIONAL;
			else
				j->st.flags &= ~(HC_JS_OPERATIONAL | HC_JS_VALID);
			if (state == HC_NMT_BOOTUP) {
				/* it was off: the joint may have moved any number of turns, which a
				 * single-turn count cannot tell; its next position is decoded as
				 * at start-up (the turn from the limits), and no speed is taken
				 * across the outage */
				j->es.have = 0;
				j->have_sample = 0;
				j->st.vel = 0;
			}
			if (state == HC_NMT_BOOTUP && co->started) {
				unsigned b = atomic_load_explicit(&j->boot, memory_order_relaxed);
				j->st.boots++;
				/* back with its defaults: see hc_canopen_reconf_pending */
				if (j->cfg.configure)
					atomic_store_explicit(&j->boot, b + 1,
							      memory_order_release);
			}
			if (reconf_waiting(j)) {
				j->st.flags |= HC_JS_RECONFIG;
				j->st.flags &= ~(HC_JS_OPERATIONAL | HC_JS_VALID);
				continue;
			}
			/* a reboot of a node the master does not configure, or a node still or
			 * again pre-operational after our NMT start (the frame lost, or the node
			 * fell back on an error): start it again, at most once per heartbeat; a
			 * stopped node is left as it is */
			if ((state == HC_NMT_BOOTUP || state == HC_NMT_PREOPERATIONAL) &&
			    co->started && co->cfg.nmt_start)
				co->restart[node] = 1;
		}
		if (!found)
			co->bus.unexpected++;
		return -1;
	}
	if (f->can_id >= HC_CO_SDO_TX(1) && f->can_id <= HC_CO_SDO_TX(127)) {
		struct hc_sdo_answer a;
		if (co->sdo_pending && hc_co_sdo_parse(f, &a) == 0 && a.node == co->sdo_node &&
		    (a.aborted || (a.index == co->sdo_index && a.sub == co->sdo_sub &&
				   a.downloaded == co->sdo_download))) {
			co->sdo_ans = a;
			co->sdo_done = 1;
			co->sdo_pending = 0;
		}
		return -1;
	}
	if (f->can_id > HC_CO_SYNC && f->can_id <= HC_CO_EMCY(127)) {
		node = (int)(f->can_id - HC_CO_SYNC);
		for (i = 0; i < co->n; i++) {
			struct co_joint *j = &co->j[i];
			if (j->cfg.kind != HC_ENC_CANOPEN || j->cfg.node_id != node ||
			    f->can_dlc < 2)
				continue;
			j->st.emcy_code = (uint16_t)(f->data[0] | f->data[1] << 8);
			if (j->st.emcy_code)
				j->st.flags |= HC_JS_EMCY;
			else
				j->st.flags &= ~HC_JS_EMCY;
		}
		return -1;
	}
	co->bus.unexpected++;
	return -1;
}

void hc_canopen_tick(struct hc_canopen *co, int64_t mono_ns)
{
	int i;

	for (i = 0; i < co->n; i++) {
		struct co_joint *j = &co->j[i];
		int64_t tmo = (int64_t)j->cfg.heartbeat_timeout_ms * MS;
		int alive = j->hb_seen && mono_ns - j->last_hb_mono <= tmo;

		if (!alive && (j->st.flags & HC_JS_HEARTBEAT))
			j->st.hb_losses++;
		if (alive)
			j->st.flags |= HC_JS_HEARTBEAT;
		else
			j->st.flags &= ~HC_JS_HEARTBEAT;
		if (j->cfg.kind == HC_ENC_RAW && co->period_ns > 0 &&
		    mono_ns - j->last_sample_mono > co->period_ns)
			j->st.flags &= ~HC_JS_FRESH;
		if (reconf_waiting(j))
			j->st.flags |= HC_JS_RECONFIG;
		else
			j->st.flags &= ~HC_JS_RECONFIG;
		if (!j->have_sample || !alive || !(j->st.flags & HC_JS_OPERATIONAL) ||
		    (j->st.flags & HC_JS_RECONFIG) || mono_ns - j->last_sample_mono > tmo)
			j->st.flags &= ~HC_JS_VALID;
		else
			j->st.flags |= HC_JS_VALID;
	}
}

int hc_canopen_next_tx(struct hc_canopen *co, struct can_frame *out)
{
	int i;

	for (i = 0; i < co->n; i++) {
		int node = co->j[i].cfg.node_id;
		if (co->j[i].cfg.kind == HC_ENC_CANOPEN && co->restart[node]) {
			co->restart[node] = 0;
			/* a pre-operational heartbeat before a boot-up in the same batch: the
			 * reconfiguration thread starts it */
			if (reconf_waiting(&co->j[i]))
				continue;
			hc_co_nmt_frame(out, HC_NMT_START, node);
			return 1;
		}
	}
	return 0;
}

int hc_canopen_all_fresh(const struct hc_canopen *co)
{
	int i;

	for (i = 0; i < co->n; i++)
		if (co->j[i].cfg.kind == HC_ENC_CANOPEN && co->j[i].awaiting &&
		    co->j[i].st.nmt_state == HC_NMT_OPERATIONAL)
			return 0;
	return 1;
}

int hc_canopen_joint_count(const struct hc_canopen *co)
{
	return co->n;
}

void hc_canopen_joint(const struct hc_canopen *co, int i, struct hc_joint_state *out)
{
	*out = co->j[i].st;
}

int hc_canopen_joint_index(const struct hc_canopen *co, int i)
{
	return co->j[i].cfg.joint_index;
}

const char *hc_canopen_joint_name(const struct hc_canopen *co, int i)
{
	return co->j[i].cfg.joint;
}

void hc_canopen_bus(const struct hc_canopen *co, struct hc_canopen_bus *out)
{
	*out = co->bus;
}

/* 1 when the cancel fd is readable (it is left so). */
static int cancelled(const struct hc_canopen *co)
{
	struct pollfd p = {.fd = co->cancel_fd, .events = POLLIN};

	return co->cancel_fd >= 0 && poll(&p, 1, 0) == 1 && (p.revents & POLLIN);
}

/* Send req and wait for the answer to it (an upload's or a download's); -ECANCELED as soon as
 * the cancel fd is readable. */
static int sdo_transfer(struct hc_canopen *co, struct hc_can *can, const struct can_frame *req,
			int node, uint16_t index, uint8_t sub, int download, int timeout_ms,
			uint32_t *value, uint32_t *abort)
{
	int64_t deadline = hc_clock_mono_ns() + (int64_t)timeout_ms * MS;
	int rc;

	co->sdo_node = node;
	co->sdo_index = index;
	co->sdo_sub = sub;
	co->sdo_download = download;
	co->sdo_done = 0;
	if (cancelled(co))
		return -ECANCELED;
	co->sdo_pending = 1;
	rc = hc_can_send(can, req);
	if (rc < 0) {
		co->sdo_pending = 0;
		return rc;
	}
	while (!co->sdo_done) {
		struct pollfd pfd[2] = {{.fd = hc_can_fd(can), .events = POLLIN},
					{.fd = co->cancel_fd, .events = POLLIN}};
		struct hc_can_rx rx;
		int64_t left = deadline - hc_clock_mono_ns();

		if (left <= 0)
			break;
		hc_can_flush(can);
		/* a negative fd is ignored by poll; without a CAN fd only the cancel fd waits */
		if ((pfd[0].fd >= 0 || pfd[1].fd >= 0) &&
		    poll(pfd, 2, pfd[0].fd >= 0 ? (int)((left + MS - 1) / MS) : 0) < 0 &&
		    errno != EINTR)
			break;
		if (pfd[1].fd >= 0 && (pfd[1].revents & POLLIN)) {
			co->sdo_pending = 0;
			return -ECANCELED;
		}
		while ((rc = hc_can_recv(can, &rx)) == 1)
			hc_canopen_rx(co, &rx, hc_clock_mono_ns());
	}
	co->sdo_pending = 0;
	if (!co->sdo_done)
		return -ETIMEDOUT;
	if (co->sdo_ans.aborted) {
		if (abort)
			*abort = co->sdo_ans.abort_code;
		return -EPROTO;
	}
	if (value)
		*value = co->sdo_ans.value;
	return 0;
}

int hc_canopen_sdo_upload(struct hc_canopen *co, struct hc_can *can, int node, uint16_t index,
			  uint8_t sub, int timeout_ms, uint32_t *value, uint32_t *abort)
{
	struct can_frame req;

	hc_co_sdo_upload_request(&req, node, index, sub);
	return sdo_transfer(co, can, &req, node, index, sub, 0, timeout_ms, value, abort);
}

int hc_canopen_sdo_download(struct hc_canopen *co, struct hc_can *can, int node, uint16_t index,
			    uint8_t sub, uint32_t value, int size, int timeout_ms, uint32_t *abort)
{
	struct can_frame req;

	if (size < 1 || size > 4)
		return -EINVAL;
	hc_co_sdo_download_request(&req, node, index, sub, value, size);
	return sdo_transfer(co, can, &req, node, index, sub, 1, timeout_ms, NULL, abort);
}

void hc_canopen_identity(const struct hc_canopen *co, int i, struct hc_co_identity *out)
{
	*out = co->j[i].id;
}

/* One encoder's start-up transfers. */
struct sdo_job {
	struct hc_canopen *co;
	struct hc_can *can;
	const struct hc_encoder_cfg *c;
	struct hc_error *err;
};

#define SDO_UPLOAD_TRIES 3 /* see up() */

static int sdo_failed(struct sdo_job *x, int rc, int download, uint16_t index, uint8_t sub,
		      const char *what, uint32_t value, uint32_t abort)
{
	const struct hc_encoder_cfg *c = x->c;
	char val[24] = "", tries[24] = "";

	if (!download)
		snprintf(tries, sizeof(tries), ", asked %d times", SDO_UPLOAD_TRIES);
	if (download)
		snprintf(val, sizeof(val), value > 0xffff ? " = 0x%08X" : " = %u", value);
	if (rc == -ETIMEDOUT)
		return hc_error_set(
		    x->err, rc,
		    "encoder %s (node %d): no SDO answer to the %s of %04Xh:%02X "
		    "(%s)%s within %d ms%s: is the node on the bus with that node id?",
		    c->joint, c->node_id, download ? "download" : "upload", index, sub, what, val,
		    x->co->cfg.sdo_timeout_ms, tries);
	if (rc == -EPROTO)
		return hc_error_set(x->err, rc,
				    "encoder %s (node %d): SDO %s of %04Xh:%02X (%s)%s aborted, "
				    "code 0x%08X: %s",
				    c->joint, c->node_id, download ? "download" : "upload", index,
				    sub, what, val, abort, hc_co_sdo_abort_name(abort));
	return hc_error_set(x->err, rc, "encoder %s (node %d): SDO %s of %04Xh:%02X: %s", c->joint,
			    c->node_id, download ? "download" : "upload", index, sub,
			    strerror(-rc));
}

/* A read changes nothing on the node, so an upload that got no answer is asked again: one lost
 * frame (a node still booting, a full receive queue) must not stop the daemon's start. */
#define SDO_UPLOAD_TRIES 3
#define STR_(x)		 #x
#define STR(x)		 STR_(x)

static int up(struct sdo_job *x, uint16_t index, uint8_t sub, const char *what, uint32_t *v)
{
	uint32_t abort = 0;
	int rc = -ETIMEDOUT, k;

	for (k = 0; k < SDO_UPLOAD_TRIES && rc == -ETIMEDOUT; k++)
		rc = hc_canopen_sdo_upload(x->co, x->can, x->c->node_id, index, sub,
					   x->co->cfg.sdo_timeout_ms, v, &abort);
	return rc < 0 ? sdo_failed(x, rc, 0, index, sub, what, 0, abort) : 0;
}

static int down(struct sdo_job *x, uint16_t index, uint8_t sub, const char *what, uint32_t v,
		int size)
{
	uint32_t abort = 0;
	int rc = hc_canopen_sdo_download(x->co, x->can, x->c->node_id, index, sub, v, size,
					 x->co->cfg.sdo_timeout_ms, &abort);

	return rc < 0 ? sdo_failed(x, rc, 1, index, sub, what, v, abort) : 0;
}

/* Read index:sub back after writing want to it. */
static int read_back(struct sdo_job *x, uint16_t index, uint8_t sub, const char *what,
		     uint32_t want, uint32_t mask)
{
	uint32_t v = 0;
	int rc = up(x, index, sub, what, &v);

	if (rc < 0)
		return rc;
	if ((v & mask) != (want & mask))
		return hc_error_set(x->err, -EIO,
				    "encoder %s (node %d): %04Xh:%02X (%s) reads back 0x%X after "
				    "0x%X was written to it",
				    x->c->joint, x->c->node_id, index, sub, what, v, want);
	return 0;
}

static int check_value(struct sdo_job *x, uint16_t index, uint8_t sub, const char *what,
		       uint64_t want, int line, const char *key)
{
	const struct hc_encoder_cfg *c = x->c;
	uint32_t v = 0;
	int rc = up(x, index, sub, what, &v);

	if (rc < 0)
		return rc;
	if (v != want)
		return hc_error_set(x->err, -EINVAL,
				    "encoder %s (node %d): %s %04Xh = %u, but the config (line %d) "
				    "says %s = %llu",
				    c->joint, c->node_id, what, index, v, line, key,
				    (unsigned long long)want);
	return 0;
}

/* 1000h: CiA 406, and the kind of encoder the [encoder] section describes. */
static int check_device_type(struct sdo_job *x, struct co_joint *j)
{
	const struct hc_encoder_cfg *c = x->c;
	uint32_t t, type;
	const char *want;
	int rc, ok, line;

	rc = up(x, HC_CO_OBJ_DEVICE_TYPE, 0, "device type", &j->id.device_type);
	if (rc < 0)
		return rc;
	t = j->id.device_type;
	type = t >> 16;
	if (c->prismatic) {
		ok = type == HC_CIA406_LINEAR || type == HC_CIA406_LINEAR_CYC;
		want = "a linear encoder (counts_per_m)";
		line = c->line_scale;
	} else if (c->multiturn > 1) {
		ok = type == HC_CIA406_MULTI_TURN || type == HC_CIA406_SINGLE_ETC;
		want = "a multi-turn rotary encoder (multiturn > 1)";
		line = c->line_multiturn;
	} else {
		ok = type == HC_CIA406_SINGLE_TURN;
		want = "a single-turn rotary encoder (multiturn = 1)";
		line = c->line_multiturn;
	}
	if ((t & 0xffff) != HC_CO_PROFILE_406)
		return hc_error_set(
		    x->err, -EINVAL,
		    "encoder %s (node %d): device type 1000h = 0x%08X: device "
		    "profile %u, not CiA 406 (encoders): is node_id (line %d) right?",
		    c->joint, c->node_id, t, t & 0xffff, c->line_node);
	if (!ok)
		return hc_error_set(
		    x->err, -EINVAL,
		    "encoder %s (node %d): device type 1000h = 0x%08X (%s), but the "
		    "config (line %d) describes %s",
		    c->joint, c->node_id, t, hc_co_device_type_name(t), line, want);
	return 0;
}

/* 1018h:00-04; sub-indices 02h-04h are optional (CiA 301). */
static int read_identity(struct sdo_job *x, struct co_joint *j)
{
	static const char *const what[] = {"identity: highest sub-index", "vendor-ID",
					   "product code", "revision number", "serial number"};
	uint32_t n = 0, v[5] = {0};
	uint8_t k;
	int rc = up(x, HC_CO_OBJ_IDENTITY, 0, what[0], &n);

	if (rc < 0)
		return rc;
	for (k = 1; k <= 4 && k <= n; k++) {
		rc = up(x, HC_CO_OBJ_IDENTITY, k, what[k], &v[k]);
		if (rc < 0)
			return rc;
	}
	j->id.vendor_id = v[1];
	j->id.product_code = v[2];
	j->id.revision = v[3];
	j->id.serial = v[4];
	j->id.read = 1;
	return 0;
}

/* 6001h/6002h, or 6005h:01 for a linear encoder. */
static int check_scale(struct sdo_job *x)
{
	const struct hc_encoder_cfg *c = x->c;
	uint32_t step = 0;
	int rc;

	if (c->prismatic) {
		rc = up(x, HC_CO_OBJ_LINEAR_STEP, 1, "measuring step", &step);
		if (rc < 0)
			return rc;
		if (step == 0 || fabs((double)step * c->counts_per_unit / 1e9 - 1.0) > 1e-9)
			return hc_error_set(
			    x->err, -EINVAL,
			    "encoder %s (node %d): measuring step 6005h:01 = %u nm "
			    "(%.10g counts per metre), but the config (line %d) says "
			    "counts_per_m = %.10g (a step of %.6g nm)",
			    c->joint, c->node_id, step, step ? 1e9 / step : 0.0, c->line_scale,
			    c->counts_per_unit, 1e9 / c->counts_per_unit);
		return 0;
	}
	rc = check_value(x, HC_CO_OBJ_RESOLUTION, 0, "resolution (counts per revolution)",
			 (uint64_t)c->counts_per_unit, c->line_scale, "counts_per_rev");
	if (rc < 0 || c->range > UINT32_MAX)
		return rc;
	return check_value(x, HC_CO_OBJ_RANGE, 0, "total measuring range (counts)", c->range,
			   c->line_multiturn, "counts_per_rev * multiturn");
}

/* 1017h and the TPDO, in CiA 301's order for changing a PDO, each read back. */
static int configure(struct sdo_job *x)
{
	const struct hc_encoder_cfg *c = x->c;
	uint16_t comm = (uint16_t)HC_CO_OBJ_TPDO_COMM(c->tpdo);
	uint16_t map = (uint16_t)HC_CO_OBJ_TPDO_MAP(c->tpdo);
	uint32_t old = 0, want, n = 0, first = 0;
	char w_cob[32], w_type[40], w_n[48], w_map[40];
	int rc;

	snprintf(w_cob, sizeof(w_cob), "TPDO%d COB-ID", c->tpdo);
	snprintf(w_type, sizeof(w_type), "TPDO%d transmission type", c->tpdo);
	snprintf(w_n, sizeof(w_n), "TPDO%d number of mapped objects", c->tpdo);
	snprintf(w_map, sizeof(w_map), "TPDO%d first mapped object", c->tpdo);
	if ((rc = down(x, HC_CO_OBJ_HEARTBEAT, 0, "producer heartbeat time",
		       (uint32_t)c->heartbeat_ms, 2)) < 0 ||
	    (rc = read_back(x, HC_CO_OBJ_HEARTBEAT, 0, "producer heartbeat time",
			    (uint32_t)c->heartbeat_ms, 0xffff)) < 0)
		return rc;
	if ((rc = up(x, comm, 1, w_cob, &old)) < 0)
		return rc;
	/* keep the node's "no RTR" bit: a node without RTR support refuses to clear it */
	want = (uint32_t)HC_CO_TPDO(c->tpdo, c->node_id) | (old & HC_CO_COBID_NO_RTR);
	if ((rc = down(x, comm, 1, w_cob, want | HC_CO_COBID_INVALID, 4)) < 0 ||
	    (rc = down(x, comm, 2, w_type, HC_CO_TT_SYNC, 1)) < 0)
		return rc;
	if (c->map_tpdo && ((rc = down(x, map, 0, w_n, 0, 1)) < 0 ||
			    (rc = down(x, map, 1, w_map, HC_CO_MAP_POSITION, 4)) < 0 ||
			    (rc = down(x, map, 0, w_n, 1, 1)) < 0))
		return rc;
	if ((rc = down(x, comm, 1, w_cob, want, 4)) < 0 ||
	    (rc = read_back(x, comm, 1, w_cob, want, ~HC_CO_COBID_NO_RTR)) < 0 ||
	    (rc = read_back(x, comm, 2, w_type, HC_CO_TT_SYNC, 0xff)) < 0 ||
	    (rc = up(x, map, 0, w_n, &n)) < 0 ||
	    (n >= 1 && (rc = up(x, map, 1, w_map, &first)) < 0))
		return rc;
	if (n < 1 || first != HC_CO_MAP_POSITION)
		return hc_error_set(x->err, -EINVAL,
				    "encoder %s (node %d): TPDO%d maps %u objects, the first "
				    "0x%08X, but the master reads 6004h (0x%08X) at byte 0: set "
				    "map_tpdo = yes in [encoder %s] (line %d)",
				    c->joint, c->node_id, c->tpdo, n, first, HC_CO_MAP_POSITION,
				    c->joint, c->line);
	return 0;
}

/* After a reboot: the device start-up read, or the joint's results would name another one. */
static int same_device(struct sdo_job *x, const struct co_joint *j,
		       const struct hc_co_identity *was)
{
	if (!was || !was->read ||
	    (was->vendor_id == j->id.vendor_id && was->product_code == j->id.product_code &&
	     was->serial == j->id.serial))
		return 0;
	return hc_error_set(x->err, -ENODEV,
			    "encoder %s (node %d) is another device now: vendor-ID 0x%08X, "
			    "product code 0x%08X, serial number 0x%08X (at start-up 0x%08X, "
			    "0x%08X, 0x%08X); not configured: restart headcald to take it",
			    x->c->joint, x->c->node_id, j->id.vendor_id, j->id.product_code,
			    j->id.serial, was->vendor_id, was->product_code, was->serial);
}

static int startup_node(struct hc_canopen *co, struct hc_can *can, struct co_joint *j,
			const struct hc_co_identity *was, struct hc_error *err)
{
	struct sdo_job x = {.co = co, .can = can, .c = &j->cfg, .err = err};
	int rc;

	if (!j->cfg.check_sdo && !j->cfg.configure)
		return 0;
	if (j->cfg.configure && co->cfg.nmt_start) {
		/* PDO parameters are written in pre-operational (CiA 301; docs/can.md) */
		struct can_frame f;
		hc_co_nmt_frame(&f, HC_NMT_ENTER_PREOP, j->cfg.node_id);
		rc = hc_can_send(can, &f);
		if (rc < 0)
			return hc_error_set(err, rc,
					    "encoder %s (node %d): sending NMT pre-operational: %s",
					    j->cfg.joint, j->cfg.node_id, strerror(-rc));
	}
	if ((j->cfg.check_sdo && (rc = check_device_type(&x, j)) < 0) ||
	    (!j->cfg.check_sdo &&
	     (rc = up(&x, HC_CO_OBJ_DEVICE_TYPE, 0, "device type", &j->id.device_type)) < 0) ||
	    (rc = read_identity(&x, j)) < 0 || (rc = same_device(&x, j, was)) < 0)
		return rc;
	if (j->cfg.check_sdo && (rc = check_scale(&x)) < 0)
		return rc;
	if (j->cfg.configure && (rc = configure(&x)) < 0)
		return rc;
	return 0;
}

static int nmt_start(struct hc_can *can, const struct co_joint *j, struct hc_error *err)
{
	struct can_frame f;
	int rc;

	hc_co_nmt_frame(&f, HC_NMT_START, j->cfg.node_id);
	rc = hc_can_send(can, &f);
	if (rc < 0)
		return hc_error_set(err, rc, "encoder %s (node %d): sending NMT start: %s",
				    j->cfg.joint, j->cfg.node_id, strerror(-rc));
	return 0;
}

int hc_canopen_startup(struct hc_canopen *co, struct hc_can *can, struct hc_error *err)
{
	int i, rc;

	for (i = 0; i < co->n; i++) {
		if (co->j[i].cfg.kind != HC_ENC_CANOPEN)
			continue;
		rc = startup_node(co, can, &co->j[i], NULL, err);
		if (rc < 0)
			return rc;
	}
	if (co->cfg.nmt_start)
		for (i = 0; i < co->n; i++)
			if (co->j[i].cfg.kind == HC_ENC_CANOPEN &&
			    (rc = nmt_start(can, &co->j[i], err)) < 0)
				return rc;
	hc_can_flush(can);
	co->started = 1;
	co->start_mono = hc_clock_mono_ns();
	return 0;
}

int hc_canopen_reconfigure(struct hc_canopen *co, struct hc_can *can, int i,
			   const struct hc_co_identity *was, struct hc_error *err)
{
	struct co_joint *j;
	int rc;

	if (i < 0 || i >= co->n || co->j[i].cfg.kind != HC_ENC_CANOPEN)
		return hc_error_set(err, -EINVAL, "CANopen: encoder %d is not a CANopen node", i);
	j = &co->j[i];
	rc = startup_node(co, can, j, was, err);
	if (rc == 0 && co->cfg.nmt_start)
		rc = nmt_start(can, j, err);
	hc_can_flush(can);
	return rc;
}

int hc_canopen_reconf_pending(const struct hc_canopen *co, int i, uint32_t *boot)
{
	const struct co_joint *j = &co->j[i];
	unsigned b = atomic_load_explicit(&j->boot, memory_order_acquire);

	if (b == atomic_load_explicit(&j->configured, memory_order_relaxed))
		return 0;
	if (boot)
		*boot = b;
	return 1;
}

void hc_canopen_set_cancel_fd(struct hc_canopen *co, int fd)
{
	co->cancel_fd = fd;
}

void hc_canopen_reconf_done(struct hc_canopen *co, int i, uint32_t boot)
{
	atomic_store_explicit(&co->j[i].configured, boot, memory_order_release);
}
