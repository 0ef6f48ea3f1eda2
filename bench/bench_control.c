/* The operator's command round trip: an abort and a confirm on the control socket (connect,
 * one JSON line, the answer) against the same abort on LCM (publish a command_t, wait for the
 * cycle status that answers it), the daemon and the simulated cell running as processes in a
 * private network namespace. Both are answered by the same intake and cycle (idle: "rejected:
 * no calibration is running"), so the difference is the transport. bench/control.md has the
 * method and the figures. Usage: bench_control [N] (default 300 of each) */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>

#include <headcal/hc_config.h>
#include "hc_clock.h"
#include "hc_control.h"
#include "hc_lcm_check.h"
#include "hc_sim_session.h"

struct answer {
	int64_t want;
	int got, any;
};

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct answer *a = user;

	(void)rb;
	(void)ch;
	a->any = 1;
	if (m->request_id == a->want && m->message && !strncmp(m->message, "rejected:", 9))
		a->got = 1;
}
HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t, hc_lcm_decode_cycle_status, on_status,
		       NULL)

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static void report(const char *what, double *t, int n)
{
	double sum = 0;
	int i;

	qsort(t, (size_t)n, sizeof(*t), cmp);
	for (i = 0; i < n; i++)
		sum += t[i];
	printf("%-34s n %4d  median %7.3f ms  p90 %7.3f  p99 %7.3f  max %7.3f  mean %7.3f\n", what,
	       n, t[n / 2] * 1e3, t[(int)(n * 0.9)] * 1e3, t[(int)(n * 0.99)] * 1e3, t[n - 1] * 1e3,
	       sum / n * 1e3);
}

static int socket_round_trip(const char *path, enum hc_control_command c, double *dt)
{
	struct hc_control_request q = {.command = c};
	char msg[256];
	double t0 = hc_clock_mono_s();
	int fd = hc_control_connect(path), rc;

	if (fd < 0)
		return fd;
	rc = hc_control_ask(fd, &q, 5000, msg, sizeof(msg), NULL);
	*dt = hc_clock_mono_s() - t0;
	close(fd);
	return rc == 0 ? 0 : -EPROTO; /* idle: both are refused */
}

int main(int argc, char **argv)
{
	const struct hc_cfg_override ov[] = {{"lcm", "commands", "abort"},
					     {"can", "heartbeat_timeout_ms", "5000"}};
	int n = argc > 1 ? atoi(argv[1]) : 300, i;
	struct hc_session_opts o = {0};
	struct hc_error err = {0};
	struct hc_session *s;
	char work[] = "/tmp/headcal-bench-control-XXXXXX", conf[512], url[320], ch[128];
	double *t = calloc((size_t)(n > 0 ? n : 1), sizeof(double));
	struct answer a = {0};
	lcm_t *lcm;
	lcm_subscription_t *sub;

	if (n < 10 || !t || !mkdtemp(work)) {
		fprintf(stderr, "usage: bench_control [N >= 10]\n");
		return 2;
	}
	if (hc_sim_private_net(&err) < 0) {
		fprintf(stderr, "bench_control: %s\n", err.msg);
		return 1;
	}
	snprintf(conf, sizeof(conf), "%s/examples/cell.conf", HEADCAL_SOURCE_DIR);
	o.config = conf;
	o.workdir = work;
	o.overrides = ov;
	o.n_overrides = 2;
	o.stop_fd = -1;
#ifdef HEADCAL_BENCH_HEADCAL
	o.headcal = HEADCAL_BENCH_HEADCAL;
	o.headcald = HEADCAL_BENCH_HEADCALD;
#endif
	s = hc_session_start(&o, &err);
	if (!s) {
		fprintf(stderr, "bench_control: %s\n", err.msg);
		return 1;
	}
	printf("headcald and the cell in %s; %d commands each, idle (answered: rejected)\n", work,
	       n);
	for (i = 0; i < n; i++)
		if (socket_round_trip(hc_session_path(s, "control"), HC_CONTROL_ABORT, &t[i]) < 0) {
			fprintf(stderr, "bench_control: the socket gave no answer\n");
			return 1;
		}
	report("abort, control socket", t, n);
	for (i = 0; i < n; i++)
		if (socket_round_trip(hc_session_path(s, "control"), HC_CONTROL_CONFIRM, &t[i]) < 0)
			return 1;
	report("confirm, control socket", t, n);

	hc_daemon_lcm_url(&hc_session_config(s)->daemon, url, sizeof(url));
	lcm = lcm_create(url);
	hc_channel(ch, sizeof(ch), hc_session_config(s)->robot.name, "STATUS");
	sub = lcm_subscribe(lcm, ch, on_status_raw, &a);
	hc_channel(ch, sizeof(ch), hc_session_config(s)->robot.name, "COMMAND");
	{
		/* joined: the daemon's periodic status arrives (a message sent before the join
		 * completes is lost, and would be counted as slow) */
		double t0 = hc_clock_mono_s();
		while (!a.any && hc_clock_mono_s() - t0 < 5)
			lcm_handle_timeout(lcm, 50);
	}
	for (i = 0; i < n; i++) {
		headcal_command_t m = {.utime = hc_clock_utime(),
				       .robot = (char *)hc_session_config(s)->robot.name,
				       .request_id = 1000 + i,
				       .command = HEADCAL_COMMAND_T_ABORT};
		double t0 = hc_clock_mono_s();
		a.want = m.request_id;
		a.got = 0;
		headcal_command_t_publish(lcm, ch, &m);
		while (!a.got && hc_clock_mono_s() - t0 < 5)
			lcm_handle_timeout(lcm, 50);
		t[i] = hc_clock_mono_s() - t0;
		if (!a.got) {
			fprintf(stderr, "bench_control: no LCM answer to abort %d\n", i);
			return 1;
		}
	}
	report("abort, LCM ([lcm] commands = abort)", t, n);
	lcm_unsubscribe(lcm, sub);
	lcm_destroy(lcm);
	hc_session_stop(s);
	free(t);
	return 0;
}
