/* bench_can: the CAN layer on vcan (run it through tests/vcan/run-in-vm where the host has no
 * CAN). Three figures, written down in bench/can.md:
 *  1. frames per second the receive path (hc_can_recv, SocketCAN backend, kernel filters,
 *     timestamps, SO_RXQ_OVFL) takes without a drop: a paced sender at doubling rates;
 *  2. SYNC period jitter of the acquisition thread (wake-up latency against its absolute
 *     deadlines, SCHED_FIFO) with two emulated CiA 406 encoders answering, and cyclictest run
 *     right after with the same priority, period and loop count, as a ratio;
 *  3. resident memory.
 * --local DIR runs the same on the local backend (a directory bus), natively anywhere.
 * usage: bench_can [--if vcan0 | --local DIR] [--seconds 2] [--period-us 1000] [--prio 80] [--loops
 * 20000]
 *                  [--cyclictest /usr/bin/cyclictest] [--max-rate 2560000] */
#define _GNU_SOURCE
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "hc_acq.h"
#include "hc_can.h"
#include "hc_canopen.h"
#include "hc_canopen_node.h"

#define NS     1000000000LL
#define MARKER 0x7ff

static const char *ifname = "vcan0";
static enum hc_can_backend backend = HC_CAN_SOCKETCAN;
static double seconds = 2;
static int period_us = 1000, prio = 80, loops = 20000;
static long max_rate = 2560000;
static const char *cyclictest = "/usr/bin/cyclictest";

static int64_t mono(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * NS + t.tv_nsec;
}

static struct hc_can *open_can(const struct can_filter *f, int n, int rcvbuf)
{
	struct hc_can_opts o = {.backend = backend, .rcvbuf = rcvbuf};
	struct hc_error err = {0};
	struct hc_can *c;

	snprintf(o.name, sizeof(o.name), "%s", ifname);
	c = hc_can_open(&o, f, n, &err);
	if (!c) {
		fprintf(stderr, "bench_can: %s\n", err.msg);
		exit(1);
	}
	return c;
}

static void rss(const char *when)
{
	FILE *f = fopen("/proc/self/status", "r");
	char line[128];

	if (!f)
		return;
	printf("memory %-22s", when);
	while (fgets(line, sizeof(line), f))
		if (!strncmp(line, "VmRSS:", 6) || !strncmp(line, "VmHWM:", 6)) {
			line[strcspn(line, "\n")] = 0;
			printf("  %s", line);
		}
	printf("\n");
	fclose(f);
}

/* ---- 1. throughput ---- */

struct rx_thread {
	struct hc_can *can;
	atomic_llong frames;
	atomic_int markers;
	atomic_int stop;
};

static void *rx_main(void *arg)
{
	struct rx_thread *r = arg;
	struct hc_can_rx rx;
	struct sched_param sp = {.sched_priority = prio};

	/* the receive path runs where the daemon runs it: a SCHED_FIFO thread */
	pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
	while (!atomic_load(&r->stop)) {
		struct pollfd p = {.fd = hc_can_fd(r->can), .events = POLLIN};
		poll(&p, 1, 50);
		while (hc_can_recv(r->can, &rx) == 1) {
			if (rx.frame.can_id == MARKER)
				atomic_fetch_add(&r->markers, 1);
			else
				atomic_fetch_add(&r->frames, 1);
		}
	}
	return NULL;
}

static void throughput(void)
{
	struct can_filter f[2] = {
	    {.can_id = 0x181, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
	    {.can_id = MARKER, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
	struct rx_thread r = {0};
	struct hc_can *tx = open_can(NULL, 0, 0);
	pthread_t th;
	long rate, best = 0;
	double best_got = 0;

	r.can = open_can(f, 2, 262144); /* the [can] rx_buffer_bytes default */
	{
		pthread_attr_t at;
		pthread_attr_init(&at);
		pthread_attr_setstacksize(&at, 256 * 1024);
		pthread_create(&th, &at, rx_main, &r);
		pthread_attr_destroy(&at);
	}
	printf("throughput: paced sender -> hc_can_recv on %s, %.1f s per rate, rcvbuf 262144\n",
	       ifname, seconds);
	printf("%10s %10s %10s %10s %12s\n", "rate/s", "sent", "received", "dropped", "achieved/s");
	for (rate = 10000; rate <= max_rate; rate *= 2) {
		struct hc_can_stats st0, st;
		long long f0 = atomic_load(&r.frames), sent = 0, want;
		int64_t t0 = mono(), end = t0 + (int64_t)(seconds * NS), next = t0, t1;
		int m0 = atomic_load(&r.markers);
		struct can_frame fr = {.can_id = 0x181, .can_dlc = 4};

		hc_can_get_stats(r.can, &st0);
		while ((t1 = mono()) < end) {
			struct timespec ts;
			want = (long long)((double)(t1 - t0) * rate / NS);
			while (sent < want) {
				memcpy(fr.data, &sent, 4);
				if (hc_can_send(tx, &fr) == -ENOSPC) {
					hc_can_flush(tx);
					continue;
				}
				sent++;
			}
			hc_can_flush(tx);
			next += 100000; /* 100 us ticks */
			ts.tv_sec = next / NS;
			ts.tv_nsec = next % NS;
			clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
		}
		t1 = mono();
		while (hc_can_flush(tx) > 0)
			;
		/* a marker behind the data: when it is read, everything before it was */
		fr.can_id = MARKER;
		while (atomic_load(&r.markers) == m0) {
			int64_t w = mono() + 200000000LL;
			hc_can_send(tx, &fr);
			while (atomic_load(&r.markers) == m0 && mono() < w)
				usleep(1000);
		}
		hc_can_get_stats(r.can, &st);
		{
			long long got = atomic_load(&r.frames) - f0;
			unsigned long long drops = st.rx_drops - st0.rx_drops;
			double achieved = (double)got / ((double)(t1 - t0) / NS);
			printf("%10ld %10lld %10lld %10llu %12.0f\n", rate, sent, got, drops,
			       achieved);
			fflush(stdout);
			if (drops != 0 || got != sent)
				break;
			if (achieved > best_got) {
				best = rate;
				best_got = achieved;
			}
			if (sent < (long long)(0.95 * rate * seconds)) {
				printf(
				    "(the sender cannot go faster: the receive path kept up with "
				    "all it sent)\n");
				break;
			}
		}
	}
	printf("throughput: highest drop-free rate achieved %.0f frames/s (asked %ld/s); a "
	       "saturated 1 Mbit/s bus carries about 8000 frames/s (ratio %.1f)\n",
	       best_got, best, best_got / 8000.0);
	atomic_store(&r.stop, 1);
	pthread_join(th, NULL);
	hc_can_close(r.can);
	hc_can_close(tx);
}

/* The receive path alone: fill a socket's queue (a big SO_RCVBUFFORCE buffer), then time
 * hc_can_recv draining it. This is what the layer can take, free of the sender's cost (in
 * the VM the sending side is emulated CPU too). */
static void drain_rate(void)
{
	struct can_filter f = {.can_id = 0x181,
			       .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
	struct hc_can *rx = open_can(&f, 1, 64 << 20);
	struct hc_can *tx = open_can(NULL, 0, 64 << 20);
	struct can_frame fr = {.can_id = 0x181, .can_dlc = 4};
	struct hc_can_rx r;
	struct hc_can_stats st;
	long n = 50000;
	FILE *q;

	/* a unix datagram queue holds net.unix.max_dgram_qlen frames (per network namespace:
	 * raise it there, see bench/can.md) */
	if (backend == HC_CAN_LOCAL && (q = fopen("/proc/sys/net/unix/max_dgram_qlen", "r"))) {
		long qlen = 0;
		if (fscanf(q, "%ld", &qlen) == 1 && qlen - 1 < n)
			n = qlen - 1;
		fclose(q);
	}
	long i, got = 0;
	int64_t t0, t1;

	for (i = 0; i < n; i++) {
		memcpy(fr.data, &i, 4);
		while (hc_can_send(tx, &fr) == -ENOSPC)
			hc_can_flush(tx);
	}
	while (hc_can_flush(tx) > 0)
		;
	t0 = mono();
	while (hc_can_recv(rx, &r) == 1)
		got++;
	t1 = mono();
	hc_can_get_stats(rx, &st);
	printf("drain: %ld frames queued, %ld read (%llu dropped) in %.3f s: %.0f frames/s "
	       "(%.1f x a saturated 1 Mbit/s bus)\n",
	       n, got, (unsigned long long)st.rx_drops, (double)(t1 - t0) / NS,
	       got / ((double)(t1 - t0) / NS), got / ((double)(t1 - t0) / NS) / 8000.0);
	hc_can_close(rx);
	hc_can_close(tx);
}

/* ---- 2. jitter ---- */

struct nodes_thread {
	struct hc_co_node *n[2];
	struct hc_can *can;
	int stop;
};

static void *nodes_main(void *arg)
{
	struct nodes_thread *t = arg;
	struct sched_param sp = {.sched_priority = prio > 1 ? prio - 1 : 1};

	pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
	hc_co_node_run(t->n, 2, t->can, t->stop, NULL, NULL);
	return NULL;
}

struct lat {
	double p50, p99, p999, max;
	long n;
};

static int run_cyclictest(struct lat *out)
{
	char cmd[512], *line = NULL;
	size_t cap = 0;
	FILE *p;
	static long hist[20001];
	long total = 0, sum, i, max = 0, over = 0;

	snprintf(cmd, sizeof(cmd), "%s -m -p %d -i %d -l %d -t 1 -q -h 20000 2>&1", cyclictest,
		 prio, period_us, loops);
	p = popen(cmd, "r");
	if (!p)
		return -1;
	memset(hist, 0, sizeof(hist));
	while (getline(&line, &cap, p) > 0) {
		long b, c;
		if (line[0] != '#' && sscanf(line, "%ld %ld", &b, &c) == 2 && b >= 0 &&
		    b <= 20000) {
			hist[b] += c;
			total += c;
		}
		if (!strncmp(line, "# Max Latencies:", 16))
			max = strtol(line + 16, NULL, 10);
		if (!strncmp(line, "# Histogram Overflows:", 22))
			over = strtol(line + 22, NULL, 10);
	}
	free(line);
	if (pclose(p) != 0 || total == 0)
		return -1;
	total += over; /* beyond 20 ms: above every percentile bucket, in max */
	out->n = total;
	out->max = (double)max;
	out->p50 = out->p99 = out->p999 = 0;
	for (sum = 0, i = 0; i <= 20000; i++) {
		sum += hist[i];
		if (!out->p50 && sum > 0.50 * total)
			out->p50 = i + 0.5;
		if (!out->p99 && sum > 0.99 * total)
			out->p99 = i + 0.5;
		if (!out->p999 && sum > 0.999 * total)
			out->p999 = i + 0.5;
	}
	if (!out->p50)
		out->p50 = out->max;
	if (!out->p99)
		out->p99 = out->max;
	if (!out->p999)
		out->p999 = out->max;
	return 0;
}

static void jitter(void)
{
	struct hc_can_cfg c;
	struct hc_error err = {0};
	struct hc_canopen *co;
	struct hc_can *can;
	struct hc_acq *acq;
	struct hc_acq_cfg a;
	struct hc_acq_rt rt;
	struct hc_acq_timing tm;
	struct hc_acq_snapshot s;
	struct nodes_thread nt = {0};
	struct hc_co_node_cfg n2 = {
	    .node_id = 2, .tpdo = 1, .resolution = 4096, .range = 4096, .heartbeat_ms = 100};
	struct hc_co_node_cfg n3 = {
	    .node_id = 3, .tpdo = 1, .resolution = 8192, .range = 8192 * 16, .heartbeat_ms = 100};
	struct can_filter f[32];
	pthread_t th;
	struct lat cy = {0};
	uint64_t one = 1;
	int n;

	memset(&c, 0, sizeof(c));
	c.present = 1;
	c.backend = backend;
	snprintf(c.interface, sizeof(c.interface), "%s", ifname);
	c.sync_period_ms = period_us / 1000.0;
	c.heartbeat_timeout_ms = 1000;
	c.sdo_timeout_ms = 5000;
	c.nmt_start = 1;
	c.rx_window_pct = 80;
	c.rt_priority = prio;
	c.cpu = -1;
	c.n_encoders = 2;
	hc_encoder_canopen_defaults(&c.enc[0], "q2", 2, 4096, 1);
	hc_encoder_canopen_defaults(&c.enc[1], "q3", 3, 8192, 16);
	co = hc_canopen_create(&c, &err);
	n = hc_canopen_filters(co, f, 32);
	can = open_can(f, n, 262144);
	nt.n[0] = hc_co_node_create(&n2);
	nt.n[1] = hc_co_node_create(&n3);
	nt.can = open_can(NULL, 0, 262144);
	nt.stop = eventfd(0, 0);
	{
		pthread_attr_t at;
		pthread_attr_init(&at);
		pthread_attr_setstacksize(&at, 256 * 1024);
		pthread_create(&th, &at, nodes_main, &nt);
		pthread_attr_destroy(&at);
	}
	if (hc_canopen_startup(co, can, &err) < 0) {
		fprintf(stderr, "bench_can: %s\n", err.msg);
		exit(1);
	}
	hc_acq_cfg_from_can(&a, &c);
	acq = hc_acq_create(&a, can, co, &err);
	if (!acq || hc_acq_start(acq, &rt, &err) < 0) {
		fprintf(stderr, "bench_can: %s\n", err.msg);
		exit(1);
	}
	if (rt.msg[0])
		printf("jitter: %s\n", rt.msg);
	printf("jitter: acquisition thread, SCHED_FIFO %d, period %d us, %d cycles, 2 encoders\n",
	       prio, period_us, loops);
	fflush(stdout);
	do {
		struct timespec ts = {.tv_sec = 0, .tv_nsec = 100000000};
		nanosleep(&ts, NULL);
		hc_acq_get_timing(acq, &tm);
	} while (tm.cycles < (uint64_t)loops);
	hc_acq_snapshot(acq, &s);
	rss("with the thread running");
	hc_acq_stop(acq);
	if (write(nt.stop, &one, sizeof(one)) < 0)
		perror("write");
	pthread_join(th, NULL);
	printf("jitter: snapshot: sync %u, q2 samples %llu missed %llu late %llu, q3 samples %llu "
	       "missed %llu late %llu, overruns %llu\n",
	       s.sync, (unsigned long long)s.joint[0].samples,
	       (unsigned long long)s.joint[0].missed, (unsigned long long)s.joint[0].late,
	       (unsigned long long)s.joint[1].samples, (unsigned long long)s.joint[1].missed,
	       (unsigned long long)s.joint[1].late, (unsigned long long)tm.overruns);
	printf("%-22s %8s %8s %8s %8s %8s\n", "latency (us)", "cycles", "p50", "p99", "p99.9",
	       "max");
	printf("%-22s %8llu %8.1f %8.1f %8.1f %8.1f\n", "headcal acquisition",
	       (unsigned long long)tm.cycles, tm.p50_us, tm.p99_us, tm.p999_us, tm.max_us);
	if (run_cyclictest(&cy) == 0) {
		printf("%-22s %8ld %8.1f %8.1f %8.1f %8.1f\n", "cyclictest", cy.n, cy.p50, cy.p99,
		       cy.p999, cy.max);
		printf("%-22s %8s %8.2f %8.2f %8.2f %8.2f\n", "ratio (headcal/cyc.)", "",
		       tm.p50_us / cy.p50, tm.p99_us / cy.p99, tm.p999_us / cy.p999,
		       cy.max > 0 ? tm.max_us / cy.max : 0);
	} else {
		printf("cyclictest (%s) did not run\n", cyclictest);
	}
	hc_acq_destroy(acq);
	hc_can_close(can);
	hc_can_close(nt.can);
	hc_canopen_destroy(co);
	hc_co_node_destroy(nt.n[0]);
	hc_co_node_destroy(nt.n[1]);
}

int main(int argc, char **argv)
{
	int i;

	for (i = 1; i + 1 < argc; i += 2) {
		if (!strcmp(argv[i], "--if"))
			ifname = argv[i + 1];
		else if (!strcmp(argv[i], "--local")) {
			ifname = argv[i + 1];
			backend = HC_CAN_LOCAL;
		} else if (!strcmp(argv[i], "--seconds"))
			seconds = atof(argv[i + 1]);
		else if (!strcmp(argv[i], "--period-us"))
			period_us = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--prio"))
			prio = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--loops"))
			loops = atoi(argv[i + 1]);
		else if (!strcmp(argv[i], "--cyclictest"))
			cyclictest = argv[i + 1];
		else if (!strcmp(argv[i], "--max-rate"))
			max_rate = atol(argv[i + 1]);
		else {
			fprintf(stderr, "bench_can: unknown option %s\n", argv[i]);
			return 2;
		}
	}
	rss("at start");
	drain_rate();
	throughput();
	rss("after throughput");
	jitter();
	rss("at end");
	return 0;
}
