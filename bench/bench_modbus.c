/* Modbus reads per second through headcal's bus layer (request queue, bus thread, eventfd
 * completion, decoding, statistics) against a bare libmodbus loop, on the same server: the
 * simulated sensor (hc_sensor_server, a libmodbus server) in a child process on 127.0.0.1.
 * Rounds alternate between the modes; the median of each is reported, and the ratio.
 * Also resident memory before and after the layer is created and used.
 *
 *   bench_modbus [reads-per-round [rounds]]      (default 2000, 25) */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <modbus/modbus.h>

#include "hc_clock.h"
#include "hc_modbus.h"
#include "modbus_private.h"
#include "hc_sensor_server.h"

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static long rss_kb(const char *key)
{
	char line[256];
	long v = -1;
	FILE *f = fopen("/proc/self/status", "r");

	if (!f)
		return -1;
	while (fgets(line, sizeof(line), f))
		if (!strncmp(line, key, strlen(key)))
			v = atol(line + strlen(key) + 1);
	fclose(f);
	return v;
}

static double position(void *user)
{
	(void)user;
	return 0.001234;
}

static struct hc_sensors_cfg make_cfg(int port)
{
	struct hc_sensors_cfg c;

	memset(&c, 0, sizeof(c));
	c.n_buses = 1;
	snprintf(c.bus[0].name, sizeof(c.bus[0].name), "bench");
	c.bus[0].type = HC_BUS_TCP;
	snprintf(c.bus[0].host, sizeof(c.bus[0].host), "127.0.0.1");
	c.bus[0].port = port;
	c.bus[0].response_timeout_ms = 1000;
	c.bus[0].byte_timeout_ms = 100;
	c.bus[0].retries = 0;
	c.bus[0].reconnect_backoff_ms = 100;
	c.bus[0].reconnect_backoff_max_ms = 1000;
	c.n_sensors = 1;
	snprintf(c.sensor[0].name, sizeof(c.sensor[0].name), "gauge");
	c.sensor[0].unit_id = 1;
	c.sensor[0].reg = HC_REG_HOLDING;
	c.sensor[0].address = 100;
	c.sensor[0].fmt = (struct hc_sensor_format){HC_REG_INT32, HC_ORDER_CDAB, 1e-6, 0};
	c.sensor[0].axis = HC_AXIS_X;
	c.sensor[0].direction = 1;
	c.sensor[0].stroke = 0.01;
	c.sensor[0].extend_coil = -1;
	c.sensor[0].in_range_input = -1;
	c.sensor[0].probe_state = -1;
	c.sensor[0].samples = 1;
	c.sensor[0].spread_limit = 1e-3;
	return c;
}

/* The server lives in its own process so that it does not share our locks or allocator. */
static pid_t start_server(int *port)
{
	int fds[2];
	pid_t pid;

	if (pipe(fds) < 0)
		return -1;
	pid = fork();
	if (pid == 0) {
		struct hc_sensor_server_cfg sc = {
		    .bus = make_cfg(0).bus[0], .sensor = make_cfg(0).sensor[0], .read = position};
		struct hc_error err = {0};
		struct hc_sensor_server *srv;
		int p;

		prctl(PR_SET_PDEATHSIG, SIGKILL);
		srv = hc_sensor_server_create(&sc, &err);
		if (!srv) {
			fprintf(stderr, "bench_modbus: %s\n", err.msg);
			_exit(1);
		}
		p = hc_sensor_server_port(srv);
		if (write(fds[1], &p, sizeof(p)) != sizeof(p))
			_exit(1);
		for (;;)
			pause();
	}
	close(fds[1]);
	if (pid < 0 || read(fds[0], port, sizeof(*port)) != sizeof(*port)) {
		close(fds[0]);
		return -1;
	}
	close(fds[0]);
	return pid;
}

static double bare(int port, int n)
{
	modbus_t *ctx = modbus_new_tcp("127.0.0.1", port);
	struct hc_sensor_format f = {HC_REG_INT32, HC_ORDER_CDAB, 1e-6, 0};
	double t0, t, sum = 0;
	uint16_t r[2];
	int i;

	if (!ctx || modbus_connect(ctx) < 0) {
		fprintf(stderr, "bench_modbus: connect: %s\n", modbus_strerror(errno));
		exit(1);
	}
	modbus_set_response_timeout(ctx, 1, 0);
	t0 = now_s();
	for (i = 0; i < n; i++) {
		if (modbus_read_registers(ctx, 100, 2, r) != 2) {
			fprintf(stderr, "bench_modbus: read: %s\n", modbus_strerror(errno));
			exit(1);
		}
		sum += hc_sensor_raw(&f, r);
	}
	t = now_s() - t0;
	modbus_close(ctx);
	modbus_free(ctx);
	if (sum != 1234.0 * n)
		fprintf(stderr, "bench_modbus: bare loop read wrong values\n");
	return n / t;
}

/* Through the layer: `per` readings per request, `depth` requests kept in flight. */
static double layered(struct hc_modbus *m, int n, int per, int depth)
{
	int submitted = 0, done = 0, reqs = n / per;
	double t0 = now_s();

	while (done < reqs) {
		struct pollfd p = {.fd = hc_modbus_fd(m), .events = POLLIN};
		struct hc_modbus_result r;

		while (submitted < reqs && submitted - done < depth &&
		       hc_modbus_submit(m, &(struct hc_modbus_request){.samples = per}) == 0)
			submitted++;
		if (poll(&p, 1, 5000) <= 0) {
			fprintf(stderr, "bench_modbus: no completion\n");
			exit(1);
		}
		while (hc_modbus_result(m, &r) == 1) {
			if (r.status < 0 || fabs(r.sample.mean - 0.001234) > 1e-12) {
				fprintf(stderr, "bench_modbus: %s\n", r.msg);
				exit(1);
			}
			done++;
		}
	}
	return (double)reqs * per / (now_s() - t0);
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
	qsort(v, (size_t)n, sizeof(*v), cmp);
	return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

#define MODES  4
#define ROUNDS 200
#define LAT_N  5000

/* The time of one reading, request to result, alternating a bare read and a layered one on
 * the same connection to the server (load hits both alike): what the layer adds to a single
 * reading, free of how the machine's load spreads over a round. Percentiles of each. */
static void latency(struct hc_modbus *m, int port, int n)
{
	static double v[2][LAT_N], part[3][LAT_N];
	static const char *const part_name[3] = {"  submit -> bus thread starts",
						 "  the transaction on the bus thread",
						 "  bus thread done -> caller has it"};
	static const double pct[] = {0, 10, 50, 90};
	modbus_t *ctx = modbus_new_tcp("127.0.0.1", port);
	uint16_t r[2];
	int k, i, p;

	if (!ctx || modbus_connect(ctx) < 0) {
		fprintf(stderr, "bench_modbus: connect: %s\n", modbus_strerror(errno));
		exit(1);
	}
	modbus_set_response_timeout(ctx, 1, 0);
	for (k = 0; k < n; k++) {
		struct pollfd pf = {.fd = hc_modbus_fd(m), .events = POLLIN};
		struct hc_modbus_result res;
		double t0 = now_s();

		if (modbus_read_registers(ctx, 100, 2, r) != 2) {
			fprintf(stderr, "bench_modbus: read: %s\n", modbus_strerror(errno));
			exit(1);
		}
		v[0][k] = now_s() - t0;
		t0 = now_s();
		if (hc_modbus_submit(m, &(struct hc_modbus_request){.samples = 1}) < 0)
			exit(1);
		while (!hc_modbus_result(m, &res))
			if (poll(&pf, 1, 5000) <= 0) {
				fprintf(stderr, "bench_modbus: no completion\n");
				exit(1);
			}
		v[1][k] = now_s() - t0;
		/* where the layered reading's time goes, by the bus thread's own stamps: the
		 * hand-over to the bus thread, the transaction there, the hand-over back */
		part[0][k] = hc_clock_ts_ns(&res.t_start) * 1e-9 - t0;
		part[1][k] = (hc_clock_ts_ns(&res.t_end) - hc_clock_ts_ns(&res.t_start)) * 1e-9;
		part[2][k] = t0 + v[1][k] - hc_clock_ts_ns(&res.t_end) * 1e-9;
	}
	modbus_close(ctx);
	modbus_free(ctx);
	printf("one reading, request to result, %d alternating pairs (us):\n", n);
	printf("  %-42s", "");
	for (p = 0; p < 4; p++)
		printf(" %5s%-3.0f", "p", pct[p]);
	printf("\n");
	for (i = 0; i < 2; i++) {
		qsort(v[i], (size_t)n, sizeof(double), cmp);
		printf("  %-42s", i ? "layer, 1 reading/request" : "bare libmodbus loop");
		for (p = 0; p < 4; p++)
			printf(" %8.1f", v[i][(int)(pct[p] / 100 * (n - 1))] * 1e6);
		printf("\n");
	}
	printf("  %-42s", "layer - bare");
	for (p = 0; p < 4; p++) {
		int q = (int)(pct[p] / 100 * (n - 1));
		printf(" %8.1f", (v[1][q] - v[0][q]) * 1e6);
	}
	printf("\n");
	for (i = 0; i < 3; i++) {
		qsort(part[i], (size_t)n, sizeof(double), cmp);
		printf("  %-42s", part_name[i]);
		for (p = 0; p < 4; p++)
			printf(" %8.1f", part[i][(int)(pct[p] / 100 * (n - 1))] * 1e6);
		printf("\n");
	}
}

int main(int argc, char **argv)
{
	static const char *const names[MODES] = {
	    "bare libmodbus loop",
	    "layer, 1 reading/request, 1 in flight",
	    "layer, 1 reading/request, 32 queued",
	    "layer, 100 readings/request",
	};
	int n = argc > 1 ? atoi(argv[1]) : 2000;
	int rounds = argc > 2 ? atoi(argv[2]) : 25;
	double rate[MODES][ROUNDS], med[MODES], best[MODES];
	struct hc_sensors_cfg cfg;
	struct hc_error err = {0};
	struct hc_modbus *m;
	long rss0, rss1, rss2;
	int port, k, i;
	pid_t srv;

	if (n < 100 || rounds < 1 || rounds > ROUNDS) {
		fprintf(stderr, "usage: bench_modbus [reads-per-round >= 100 [rounds 1..%d]]\n",
			ROUNDS);
		return 2;
	}
	srv = start_server(&port);
	if (srv < 0) {
		fprintf(stderr, "bench_modbus: cannot start the server\n");
		return 1;
	}
	cfg = make_cfg(port);
	rss0 = rss_kb("VmRSS:");
	m = hc_modbus_create(&cfg, &err);
	if (!m) {
		fprintf(stderr, "bench_modbus: %s\n", err.msg);
		return 1;
	}
	rss1 = rss_kb("VmRSS:");
	layered(m, 1000, 1, 1); /* connect and warm up */
	bare(port, 1000);
	for (k = 0; k < rounds; k++) {
		rate[0][k] = bare(port, n);
		rate[1][k] = layered(m, n, 1, 1);
		rate[2][k] = layered(m, n, 1, 32);
		rate[3][k] = layered(m, n, 100, 1);
	}
	latency(m, port, LAT_N);
	rss2 = rss_kb("VmRSS:");
	printf("Modbus TCP reads/s, 127.0.0.1, simulated sensor in another process, %d reads x %d "
	       "rounds\n",
	       n, rounds);
	/* The machine is shared: a ratio is taken within each round (modes run back to back),
	 * and the median of those is the figure; the best round of each mode is shown too. */
	printf("  %-42s %9s %9s %13s %11s\n", "mode", "median/s", "best/s", "median ratio",
	       "best ratio");
	for (i = 0; i < MODES; i++) {
		double ratio[ROUNDS];
		for (k = 0; k < rounds; k++)
			ratio[k] = rate[i][k] / rate[0][k];
		med[i] = median(ratio, rounds);
		best[i] = rate[i][0];
		for (k = 1; k < rounds; k++)
			if (rate[i][k] > best[i])
				best[i] = rate[i][k];
		printf("  %-42s %9.0f %9.0f %13.3f %11.3f\n", names[i], median(rate[i], rounds),
		       best[i], med[i], best[i] / best[0]);
	}
	printf("resident memory: %ld kB before hc_modbus_create, %ld kB after (+%ld), %ld kB after "
	       "the runs (+%ld); peak %ld kB\n",
	       rss0, rss1, rss1 - rss0, rss2, rss2 - rss0, rss_kb("VmHWM:"));
	printf("heap: struct hc_modbus %zu bytes + completion ring %d x %zu bytes\n",
	       sizeof(struct hc_modbus), m->done_cap, sizeof(struct hc_modbus_result));
	hc_modbus_destroy(m);
	kill(srv, SIGTERM);
	waitpid(srv, NULL, 0);
	return 0;
}
