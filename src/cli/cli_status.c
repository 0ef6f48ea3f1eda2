/* headcal status: one look at the daemon's cycle status. */
#include "hc_lcm_check.h"
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_cycle_status_t.h>

#include <getopt.h>
#include <stdio.h>
#include <string.h>

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, const headcal_cycle_status_t *m,
		      void *user)
{
	int *got = user;

	(void)rbuf;
	(void)ch;
	if (*got || (m->message && (!strncmp(m->message, "accepted:", 9) ||
				    !strncmp(m->message, "rejected:", 9))))
		return;
	*got = 1;
	printf("robot:    %s\nstate:    %s\nprogress: %.0f%% (step %d of %d)\nmessage:  %s\n",
	       m->robot, m->state_name, m->progress * 100, m->step, m->num_steps,
	       m->message ? m->message : "");
	if (m->fault)
		printf("fault:    %d\n", m->fault);
	if (m->drift && m->drift[0])
		printf("drift:    %s outside the control limits (headcal history)\n", m->drift);
}

HC_LCM_CHECKED_HANDLER(on_status_raw, headcal_cycle_status_t, hc_lcm_decode_cycle_status, on_status,
		       NULL)

int hc_cli_status(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, NULL, 'c'},
					     {"help", no_argument, NULL, 'h'},
					     {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	const char *path = NULL;
	char url[320], ch[96];
	int c, rc, got = 0, i;
	lcm_t *l;
	lcm_subscription_t *sub;

	while ((c = getopt_long(argc, argv, "c:h", opts, NULL)) != -1) {
		if (c == 'c') {
			path = optarg;
		} else if (c == 'h') {
			printf("usage: headcal status [--config FILE]\n");
			return HC_EXIT_OK;
		} else {
			return HC_EXIT_USAGE;
		}
	}
	rc = hc_cli_load_config(path, &cfg);
	if (rc)
		return rc;
	hc_daemon_lcm_url(&cfg.daemon, url, sizeof(url));
	l = lcm_create(url);
	if (!l) {
		fprintf(stderr, "headcal: cannot join LCM at %s\n", url);
		return HC_EXIT_FAIL;
	}
	hc_channel(ch, sizeof(ch), cfg.robot.name, "STATUS");
	sub = lcm_subscribe(l, ch, on_status_raw, &got);
	for (i = 0; i < 30 && !got; i++)
		lcm_handle_timeout(l, 100);
	if (sub)
		lcm_unsubscribe(l, sub);
	lcm_destroy(l);
	if (!got) {
		fprintf(stderr, "headcal: no status from headcald for robot %s within 3 s\n",
			cfg.robot.name);
		return HC_EXIT_FAIL;
	}
	return HC_EXIT_OK;
}
