/* can_node: CiA 406 encoders emulated in their own process, for the vcan tests, the bench and
 * by hand. Each node's position follows base + step * (SYNC number), whenever it is sent or
 * read, so a test knows exactly what it must decode. Prints "READY <pid>" on stdout once its
 * socket is open; SIGTERM or SIGINT stops it (through a signalfd).
 *
 *   can_node [--local BUSDIR | --if IFACE] [--hb MS] [--autostart] [--factory]
 *            --node ID:RESOLUTION:RANGE:BASE:STEP [--node ...]
 *            [--linear-node ID:STEP_NM:BASE:STEP]
 *   --factory  power on as encoders ship (hc_co_node_factory_cfg, the EDS's defaults):
 *              heartbeat off, TPDO on a 100 ms event timer; --hb is then ignored
 *            [--stop-heartbeat NODE:SYNC] [--stop-tpdo NODE:SYNC] [--garble NODE:SYNC]
 *            [--rt PRIO]   (SCHED_FIFO, best effort: real encoders answer in microseconds)
 */
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include "hc_can.h"
#include "hc_canopen_node.h"

#define MAX_NODES 8

struct plan {
	int id;
	uint32_t base, step;
	uint32_t stop_hb_at, stop_tpdo_at, garble_at;
};

static struct plan plans[MAX_NODES];
static int nplans;

static struct plan *plan_of(int id)
{
	int i;

	for (i = 0; i < nplans; i++)
		if (plans[i].id == id)
			return &plans[i];
	return NULL;
}

static void on_sync(void *ctx, struct hc_co_node *n, uint32_t sync)
{
	struct plan *p = plan_of(hc_co_node_id(n));
	unsigned f = 0;

	(void)ctx;
	if (!p)
		return;
	hc_co_node_set_position(n, p->base + p->step * sync);
	if (p->stop_hb_at && sync >= p->stop_hb_at)
		f |= HC_NODE_FAULT_NO_HEARTBEAT;
	if (p->stop_tpdo_at && sync >= p->stop_tpdo_at)
		f |= HC_NODE_FAULT_NO_TPDO;
	if (p->garble_at && sync >= p->garble_at)
		f |= HC_NODE_FAULT_GARBLE;
	hc_co_node_set_faults(n, f);
}

static void sample(void *ctx, struct hc_co_node *n)
{
	struct plan *p = plan_of(hc_co_node_id(n));

	(void)ctx;
	if (p)
		hc_co_node_set_position(n, p->base + p->step * hc_co_node_syncs(n));
}

static int usage(void)
{
	fprintf(stderr, "usage: can_node [--local BUSDIR | --if IFACE] [--hb MS] [--autostart] "
			"[--factory] --node ID:RES:RANGE:BASE:STEP ... [--linear-node "
			"ID:STEP_NM:BASE:STEP] [--stop-heartbeat NODE:SYNC] "
			"[--stop-tpdo NODE:SYNC] [--garble NODE:SYNC]\n");
	return 2;
}

static int fault_arg(const char *s, int which)
{
	int id;
	unsigned at;
	struct plan *p;

	if (sscanf(s, "%d:%u", &id, &at) != 2 || !(p = plan_of(id)))
		return -1;
	if (which == 0)
		p->stop_hb_at = at;
	else if (which == 1)
		p->stop_tpdo_at = at;
	else
		p->garble_at = at;
	return 0;
}

int main(int argc, char **argv)
{
	struct hc_can_opts o = {.backend = HC_CAN_SOCKETCAN};
	struct hc_co_node_cfg nc[MAX_NODES];
	struct hc_co_node *nodes[MAX_NODES];
	struct hc_error err = {0};
	struct hc_can *can;
	sigset_t mask;
	int hb = 20, autostart = 0, factory = 0, i, sfd, rc;

	snprintf(o.name, sizeof(o.name), "vcan0");
	for (i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		if (!strcmp(a, "--autostart")) {
			autostart = 1;
			continue;
		}
		if (!strcmp(a, "--factory")) {
			factory = 1;
			continue;
		}
		if (!v)
			return usage();
		i++;
		if (!strcmp(a, "--local")) {
			o.backend = HC_CAN_LOCAL;
			snprintf(o.name, sizeof(o.name), "%s", v);
		} else if (!strcmp(a, "--if")) {
			snprintf(o.name, sizeof(o.name), "%s", v);
		} else if (!strcmp(a, "--rt")) {
			struct sched_param sp = {.sched_priority = atoi(v)};
			if (sched_setscheduler(0, SCHED_FIFO, &sp) < 0)
				fprintf(stderr, "can_node: SCHED_FIFO %s: %s (running without)\n",
					v, strerror(errno));
		} else if (!strcmp(a, "--hb")) {
			hb = atoi(v);
		} else if (!strcmp(a, "--node")) {
			struct plan *p = &plans[nplans];
			unsigned res, range;
			if (nplans == MAX_NODES || sscanf(v, "%d:%u:%u:%u:%u", &p->id, &res, &range,
							  &p->base, &p->step) != 5)
				return usage();
			nc[nplans] = (struct hc_co_node_cfg){
			    .node_id = p->id, .tpdo = 1, .resolution = res, .range = range};
			nplans++;
		} else if (!strcmp(a, "--linear-node")) {
			struct plan *p = &plans[nplans];
			unsigned step_nm;
			if (nplans == MAX_NODES ||
			    sscanf(v, "%d:%u:%u:%u", &p->id, &step_nm, &p->base, &p->step) != 4)
				return usage();
			nc[nplans] = (struct hc_co_node_cfg){
			    .node_id = p->id, .tpdo = 1, .linear = 1, .step_nm = step_nm};
			nplans++;
		} else if (!strcmp(a, "--stop-heartbeat")) {
			if (fault_arg(v, 0) < 0)
				return usage();
		} else if (!strcmp(a, "--stop-tpdo")) {
			if (fault_arg(v, 1) < 0)
				return usage();
		} else if (!strcmp(a, "--garble")) {
			if (fault_arg(v, 2) < 0)
				return usage();
		} else {
			return usage();
		}
	}
	if (!nplans)
		return usage();
	for (i = 0; i < nplans; i++) {
		nc[i].heartbeat_ms = hb;
		nc[i].autostart = autostart;
		if (factory) {
			struct hc_co_node_cfg f;
			hc_co_node_factory_cfg(&f, nc[i].node_id, nc[i].linear);
			nc[i].heartbeat_ms = f.heartbeat_ms;
			nc[i].tpdo_type = f.tpdo_type;
			nc[i].event_timer_ms = f.event_timer_ms;
		}
		nodes[i] = hc_co_node_create(&nc[i]);
		if (!nodes[i]) {
			fprintf(stderr, "can_node: bad node %d\n", nc[i].node_id);
			return 2;
		}
		hc_co_node_set_position(nodes[i], plans[i].base);
		hc_co_node_set_sampler(nodes[i], sample, NULL);
	}
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	sfd = signalfd(-1, &mask, SFD_CLOEXEC);
	can = hc_can_open(&o, NULL, 0, &err);
	if (!can) {
		fprintf(stderr, "can_node: %s\n", err.msg);
		return 1;
	}
	printf("READY %d\n", (int)getpid());
	fflush(stdout);
	rc = hc_co_node_run(nodes, nplans, can, sfd, on_sync, NULL);
	if (rc < 0)
		fprintf(stderr, "can_node: %s\n", strerror(-rc));
	hc_can_close(can);
	for (i = 0; i < nplans; i++)
		hc_co_node_destroy(nodes[i]);
	return rc < 0 ? 1 : 0;
}
