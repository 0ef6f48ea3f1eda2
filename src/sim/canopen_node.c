/* The emulated CiA 406 encoder: frames in, frames out, as a real one answers. */
#include "hc_canopen.h"
#include "hc_clock.h"
#include "hc_canopen_node.h"

#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MS	     1000000LL
#define NODE_MAX_OUT 8
#define NODE_MAX_IN  64

struct hc_co_node {
	struct hc_co_node_cfg cfg;
	int state;
	uint32_t position;
	unsigned faults;
	uint32_t syncs;
	int64_t next_hb;
	int booted;
};

struct hc_co_node *hc_co_node_create(const struct hc_co_node_cfg *cfg)
{
	struct hc_co_node *n;

	if (cfg->node_id < 1 || cfg->node_id > 127 || cfg->tpdo < 1 || cfg->tpdo > 4 ||
	    cfg->heartbeat_ms < 0) {
		errno = EINVAL;
		return NULL;
	}
	n = calloc(1, sizeof(*n));
	if (!n)
		return NULL;
	n->cfg = *cfg;
	n->state = HC_NMT_BOOTUP;
	n->next_hb = INT64_MAX;
	return n;
}

void hc_co_node_destroy(struct hc_co_node *n)
{
	free(n);
}

void hc_co_node_set_position(struct hc_co_node *n, uint32_t counts)
{
	n->position = n->cfg.range ? (uint32_t)((uint64_t)counts % n->cfg.range) : counts;
}

uint32_t hc_co_node_position(const struct hc_co_node *n)
{
	return n->position;
}

void hc_co_node_set_faults(struct hc_co_node *n, unsigned faults)
{
	n->faults = faults;
}

int hc_co_node_state(const struct hc_co_node *n)
{
	return n->state;
}

uint32_t hc_co_node_syncs(const struct hc_co_node *n)
{
	return n->syncs;
}

int hc_co_node_id(const struct hc_co_node *n)
{
	return n->cfg.node_id;
}

int hc_co_node_boot(struct hc_co_node *n, int64_t mono_ns, struct can_frame *out, int max)
{
	if (max < 1)
		return 0;
	n->booted = 1;
	hc_co_heartbeat_frame(out, n->cfg.node_id, HC_NMT_BOOTUP);
	n->state = n->cfg.autostart ? HC_NMT_OPERATIONAL : HC_NMT_PREOPERATIONAL;
	n->next_hb = n->cfg.heartbeat_ms ? mono_ns + n->cfg.heartbeat_ms * MS : INT64_MAX;
	return 1;
}

static int sdo(struct hc_co_node *n, const struct can_frame *in, struct can_frame *out)
{
	uint8_t ccs = in->data[0] >> 5;
	uint16_t index = (uint16_t)(in->data[1] | in->data[2] << 8);
	uint8_t sub = in->data[3];
	uint32_t v;

	if (in->can_dlc != 8 || (n->faults & HC_NODE_FAULT_NO_SDO))
		return 0;
	if (ccs == 4)
		return 0; /* the client aborted: nothing to answer */
	if (ccs == 1) {	  /* initiate download */
		hc_co_sdo_abort_frame(out, n->cfg.node_id, 1, index, sub, HC_SDO_ABORT_READ_ONLY);
		return 1;
	}
	if (ccs != 2) {
		hc_co_sdo_abort_frame(out, n->cfg.node_id, 1, index, sub, HC_SDO_ABORT_BAD_CS);
		return 1;
	}
	switch (index) {
	case HC_CO_OBJ_DEVICE_TYPE:
		v = 0x00020196; /* CiA 406, multi-turn absolute rotary encoder */
		break;
	case HC_CO_OBJ_RESOLUTION:
		v = n->cfg.resolution;
		break;
	case HC_CO_OBJ_RANGE:
		v = n->cfg.range;
		break;
	case HC_CO_OBJ_POSITION:
		v = n->position;
		break;
	default:
		hc_co_sdo_abort_frame(out, n->cfg.node_id, 1, index, sub, HC_SDO_ABORT_NO_OBJECT);
		return 1;
	}
	if (sub != 0) {
		hc_co_sdo_abort_frame(out, n->cfg.node_id, 1, index, sub, HC_SDO_ABORT_NO_SUBINDEX);
		return 1;
	}
	hc_co_sdo_upload_answer(out, n->cfg.node_id, index, sub, v, 4);
	return 1;
}

int hc_co_node_handle(struct hc_co_node *n, const struct can_frame *in, struct can_frame *out,
		      int max)
{
	canid_t id = in->can_id;

	if (max < 1 || !n->booted || (id & (CAN_EFF_FLAG | CAN_ERR_FLAG | CAN_RTR_FLAG)))
		return 0;
	if (id == HC_CO_NMT && in->can_dlc >= 2 &&
	    (in->data[1] == 0 || in->data[1] == n->cfg.node_id)) {
		switch (in->data[0]) {
		case HC_NMT_START:
			n->state = HC_NMT_OPERATIONAL;
			return 0;
		case HC_NMT_STOP:
			n->state = HC_NMT_STOPPED;
			return 0;
		case HC_NMT_ENTER_PREOP:
			n->state = HC_NMT_PREOPERATIONAL;
			return 0;
		case HC_NMT_RESET_NODE:
		case HC_NMT_RESET_COMM:
			hc_co_heartbeat_frame(out, n->cfg.node_id, HC_NMT_BOOTUP);
			n->state = n->cfg.autostart ? HC_NMT_OPERATIONAL : HC_NMT_PREOPERATIONAL;
			return 1;
		}
		return 0;
	}
	if (id == HC_CO_SYNC) {
		n->syncs++;
		if (n->state != HC_NMT_OPERATIONAL || (n->faults & HC_NODE_FAULT_NO_TPDO))
			return 0;
		memset(out, 0, sizeof(*out));
		out->can_id = (canid_t)HC_CO_TPDO(n->cfg.tpdo, n->cfg.node_id);
		out->can_dlc = (n->faults & HC_NODE_FAULT_GARBLE) ? 2 : 4;
		out->data[0] = (uint8_t)n->position;
		out->data[1] = (uint8_t)(n->position >> 8);
		out->data[2] = (uint8_t)(n->position >> 16);
		out->data[3] = (uint8_t)(n->position >> 24);
		if (n->faults & HC_NODE_FAULT_GARBLE)
			out->data[2] = out->data[3] = 0;
		return 1;
	}
	if (id == (canid_t)HC_CO_SDO_RX(n->cfg.node_id) && n->state != HC_NMT_STOPPED)
		return sdo(n, in, out);
	return 0;
}

int hc_co_node_tick(struct hc_co_node *n, int64_t mono_ns, struct can_frame *out, int max)
{
	if (max < 1 || !n->booted || mono_ns < n->next_hb)
		return 0;
	while (n->next_hb <= mono_ns)
		n->next_hb += n->cfg.heartbeat_ms * MS;
	if (n->faults & HC_NODE_FAULT_NO_HEARTBEAT)
		return 0;
	hc_co_heartbeat_frame(out, n->cfg.node_id, (enum hc_nmt_state)n->state);
	return 1;
}

int64_t hc_co_node_next_due(const struct hc_co_node *n)
{
	return n->next_hb;
}

static int send_all(struct hc_can *can, const struct can_frame *f, int k)
{
	int i, rc;

	for (i = 0; i < k; i++) {
		rc = hc_can_send(can, &f[i]);
		if (rc < 0 && rc != -ENETDOWN && rc != -ENOSPC)
			return rc;
	}
	return 0;
}

int hc_co_node_run(struct hc_co_node **nodes, int n, struct hc_can *can, int stop_fd,
		   hc_co_node_sync_fn on_sync, void *ctx)
{
	struct can_frame out[NODE_MAX_OUT];
	int i, k, rc;

	for (i = 0; i < n; i++) {
		k = hc_co_node_boot(nodes[i], hc_clock_mono_ns(), out, NODE_MAX_OUT);
		if ((rc = send_all(can, out, k)) < 0)
			return rc;
	}
	for (;;) {
		struct pollfd pfd[2] = {{.fd = hc_can_fd(can), .events = POLLIN},
					{.fd = stop_fd, .events = POLLIN}};
		int64_t due = INT64_MAX, now = hc_clock_mono_ns();
		int timeout, nin, last_sync;
		struct hc_can_rx in[NODE_MAX_IN];

		for (i = 0; i < n; i++)
			if (hc_co_node_next_due(nodes[i]) < due)
				due = hc_co_node_next_due(nodes[i]);
		timeout = due == INT64_MAX ? 200 : due <= now ? 0 : (int)((due - now) / MS + 1);
		if (timeout > 200)
			timeout = 200; /* look again for a reopened socket now and then */
		if (hc_can_flush(can) > 0 && timeout > 1)
			timeout = 1;
		rc = poll(pfd, stop_fd >= 0 ? 2 : 1, timeout);
		if (rc < 0 && errno != EINTR)
			return -errno;
		if (stop_fd >= 0 && (pfd[1].revents & (POLLIN | POLLHUP)))
			return 0;
		/* Read what is waiting first: a real encoder samples at the SYNC it sees and has
		 * no backlog, so of several queued SYNCs (this process was not scheduled in time)
		 * only the last is answered; the others are counted. */
		nin = 0;
		while (nin < NODE_MAX_IN && (rc = hc_can_recv(can, &in[nin])) == 1)
			nin++;
		last_sync = -1;
		for (k = 0; k < nin; k++)
			if (in[k].frame.can_id == HC_CO_SYNC)
				last_sync = k;
		for (k = 0; k < nin; k++) {
			int is_sync = in[k].frame.can_id == HC_CO_SYNC;
			for (i = 0; i < n; i++) {
				int m;
				if (is_sync && on_sync)
					on_sync(ctx, nodes[i], hc_co_node_syncs(nodes[i]) + 1);
				if (is_sync && k != last_sync) {
					nodes[i]->syncs++;
					continue;
				}
				m = hc_co_node_handle(nodes[i], &in[k].frame, out, NODE_MAX_OUT);
				if ((rc = send_all(can, out, m)) < 0)
					return rc;
			}
		}
		if (nin == NODE_MAX_IN)
			rc = 0;
		if (rc < 0 && rc != -ENETDOWN)
			return rc;
		now = hc_clock_mono_ns();
		for (i = 0; i < n; i++) {
			k = hc_co_node_tick(nodes[i], now, out, NODE_MAX_OUT);
			if ((rc = send_all(can, out, k)) < 0)
				return rc;
		}
	}
}
