/* What the subcommands that follow headcald over LCM share: the config, and the cycle status
 * drawn as a progress line (status, watch; anyone may read them). */
#include "hc_lcm_check.h"
#include "hc_clock.h"
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include "hc_cycle.h"
#include <headcal/hc_daemon_cfg.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_command_t.h>
#include <lcmtypes/headcal_cycle_status_t.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int hc_cli_load_config(const char *path, struct hc_config *cfg)
{
	struct hc_error err;

	hc_error_clear(&err);
	if (hc_config_load(path ? path : HC_DEFAULT_CONFIG, cfg, &err) < 0) {
		fprintf(stderr, "headcal: %s\n", err.msg);
		return HC_EXIT_USAGE;
	}
	return 0;
}

struct answer {
	int64_t request_id;
	int got;
	char msg[512];
	/* following */
	int seen_busy, done, ok, fault;
	int64_t busy_id; /* the request of the cycle followed (0: not known yet) */
	int restarted;	 /* an idle status of another request came instead of its end */
	char state[32];	 /* the last busy state of the cycle followed */
	double last;
	headcal_cycle_status_t last_status;
	int quiet, tty;
	char last_line[256];
};

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	struct answer *a = user;

	(void)rbuf;
	(void)ch;
	a->last = hc_clock_mono_s();
	if (a->request_id && m->request_id == a->request_id && m->message &&
	    (!strncmp(m->message, "accepted:", 9) || !strncmp(m->message, "rejected:", 9))) {
		a->got = !strncmp(m->message, "accepted:", 9) ? 1 : -1;
		snprintf(a->msg, sizeof(a->msg), "%s", m->message);
		return;
	}
	if (m->message &&
	    (!strncmp(m->message, "accepted:", 9) || !strncmp(m->message, "rejected:", 9)))
		return; /* somebody else's answer */
	if (m->state != HEADCAL_CYCLE_STATUS_T_STATE_IDLE) {
		if (!a->request_id || m->request_id == a->request_id) {
			a->seen_busy = 1;
			a->busy_id = m->request_id;
			snprintf(a->state, sizeof(a->state), "%s",
				 m->state_name ? m->state_name : "");
		}
	} else if (a->seen_busy && a->busy_id && m->request_id != a->busy_id) {
		/* a cycle ends idle under its own request id, which stays until the next start:
		 * idle under another (0) before that is a new instance of the daemon, which knows
		 * nothing of the cycle followed */
		a->done = a->restarted = 1;
		return;
	} else if (a->seen_busy && (!a->request_id || m->request_id == a->request_id)) {
		a->done = 1;
		a->ok = m->fault == HEADCAL_CYCLE_STATUS_T_FAULT_NONE;
		a->fault = m->fault;
	}
	if (!a->quiet && (a->seen_busy || a->done)) {
		const int width = 30;
		int k, fill = (int)lround(m->progress * width);
		char bar[64];
		for (k = 0; k < width; k++)
			bar[k] = k < fill ? '#' : '.';
		bar[width] = '\0';
		char line[256];
		snprintf(line, sizeof(line), "[%s] %3.0f%% %-12s %.60s", bar, m->progress * 100,
			 m->state_name, m->message ? m->message : "");
		if (!strcmp(line, a->last_line) && !a->done)
			return; /* the 10 Hz repeats of one step */
		snprintf(a->last_line, sizeof(a->last_line), "%s", line);
		fprintf(stdout, "%s%s%s", a->tty ? "\r" : "", line, a->tty ? "\033[K" : "\n");
		if (a->done && a->tty)
			fputc('\n', stdout);
		fflush(stdout);
	}
}

HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t, hc_lcm_decode_cycle_status, on_status,
		       NULL)

static lcm_t *open_lcm(const struct hc_config *cfg)
{
	char url[320];
	lcm_t *l;

	hc_daemon_lcm_url(&cfg->daemon, url, sizeof(url));
	l = lcm_create(url);
	if (!l)
		fprintf(stderr, "headcal: cannot join LCM at %s\n", url);
	return l;
}

int hc_cli_follow(const struct hc_config *cfg, long long request_id, int quiet, double timeout_s)
{
	char ch_status[96];
	struct answer a;
	lcm_t *l = open_lcm(cfg);
	lcm_subscription_t *sub;
	double t0;

	if (!l)
		return HC_EXIT_FAIL;
	memset(&a, 0, sizeof(a));
	a.request_id = request_id;
	a.quiet = quiet;
	a.tty = isatty(STDOUT_FILENO);
	a.seen_busy = request_id != 0; /* a started cycle: its first idle status ends it */
	a.busy_id = request_id;
	hc_channel(ch_status, sizeof(ch_status), cfg->robot.name, "STATUS");
	sub = lcm_subscribe(l, ch_status, on_status_raw, &a);
	t0 = a.last = hc_clock_mono_s();
	while (!a.done) {
		lcm_handle_timeout(l, 200);
		if (hc_clock_mono_s() - a.last > 15.0) {
			fprintf(stderr, "headcal: no status from headcald for 15 s\n");
			break;
		}
		if (timeout_s > 0 && hc_clock_mono_s() - t0 > timeout_s) {
			fprintf(stderr, "headcal: still running after %.0f s\n", timeout_s);
			break;
		}
	}
	if (sub)
		lcm_unsubscribe(l, sub);
	lcm_destroy(l);
	if (a.restarted && !strcmp(a.state, "storing")) {
		fprintf(stderr,
			"headcal: headcald restarted while the calibration (request %lld) was "
			"storing its result: it may have been stored (a result is written whole "
			"or not at all): check headcal results, and if it is not listed run it "
			"again; the next start retracts every probe before anything moves\n",
			(long long)a.busy_id);
		return HC_EXIT_DAEMON_GONE;
	}
	if (a.restarted) {
		fprintf(
		    stderr,
		    "headcal: headcald restarted during the calibration (request %lld): the new "
		    "instance knows nothing of it. It did not finish: nothing of it is stored "
		    "half-way (headcal results lists what is stored), and the next start "
		    "retracts every probe before anything moves\n",
		    (long long)a.busy_id);
		return HC_EXIT_DAEMON_GONE;
	}
	return a.done && a.ok ? HC_EXIT_OK : HC_EXIT_FAIL;
}
