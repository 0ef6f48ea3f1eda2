/* cellvm-forge: what an operator who holds a link key could do, for the cell-PC VM's
 * key_private check (tests/cellvm/checks, docs/cellvm.md): sign a move request of one's own
 * with the key given and send it to the robot controller, the way headcald does
 * (docs/security.md, "Freshness without clocks"): the controller's nonce from its public
 * announcement, a new session, a stop as seq 1 and then the move as seq 2.
 *
 *   cellvm-forge --config FILE --key FILE --joint NAME --target-deg D [--wait S]
 *
 * Exit status: 0 when the controller took the move (it answered seq 2 of this session with
 * ACCEPTED, MOVING or DONE), 3 when it answered nothing within --wait seconds (default 3: it
 * dropped the request), 2 on an error (no config, no key, no announcement heard). Prints what
 * it sent and every answer of its session. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>
#include <lcmtypes/headcal_move_request_t.h>
#include <lcmtypes/headcal_move_status_t.h>

#include <headcal/hc_config.h>
#include <headcal/hc_daemon_cfg.h>
#include <headcal/hc_link.h>

struct forge {
	int64_t session, nonce;
	int answered; /* the best answer to seq 2: 0 none, 1 taken */
	int heard;
};

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const headcal_move_status_t *m,
		      void *user)
{
	struct forge *f = user;

	(void)rb;
	(void)ch;
	/* the nonce is public: no tag check (a forger without the key cannot make one) */
	if (m->nonce)
		f->nonce = m->nonce;
	f->heard = 1;
	if (m->session != f->session || m->seq == 0)
		return;
	printf("cellvm-forge: answer to seq %" PRId64 ": status %d %s\n", m->seq, m->status,
	       m->message);
	if (m->seq == 2 &&
	    (m->status == HEADCAL_MOVE_STATUS_T_ACCEPTED ||
	     m->status == HEADCAL_MOVE_STATUS_T_MOVING || m->status == HEADCAL_MOVE_STATUS_T_DONE))
		f->answered = 1;
}

static void spin(lcm_t *lc, double seconds, const struct forge *f, int stop_when_answered)
{
	double end = now_s() + seconds;

	while (now_s() < end && !(stop_when_answered && f->answered)) {
		struct pollfd p = {.fd = lcm_get_fileno(lc), .events = POLLIN};
		if (poll(&p, 1, 50) > 0)
			lcm_handle(lc);
	}
}

static int send_request(lcm_t *lc, const char *ch, const struct hc_link_key *key,
			const struct forge *f, const char *robot, int64_t seq, char *joint,
			double target)
{
	char *names[1] = {joint};
	double targets[1] = {target};
	headcal_move_request_t m = {.robot = (char *)robot,
				    .session = f->session,
				    .nonce = f->nonce,
				    .seq = seq,
				    .num_joints = joint ? 1 : 0,
				    .joint_name = joint ? names : NULL,
				    .target = joint ? targets : NULL};
	uint8_t tag[HC_LINK_TAG_LEN];
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	m.utime = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
	if (hc_link_sign_request(key, &m, tag) < 0)
		return -EMSGSIZE;
	printf("cellvm-forge: sent seq %" PRId64 " (%s) session %" PRId64 " nonce %" PRId64 "\n",
	       seq, joint ? "a move" : "a stop", f->session, f->nonce);
	return headcal_move_request_t_publish(lc, ch, &m) == 0 ? 0 : -EIO;
}

int main(int argc, char **argv)
{
	static struct hc_config cfg;
	const char *config = NULL, *key_file = NULL;
	char *joint = NULL;
	double target_deg = NAN, wait_s = 3;
	struct hc_link_key key;
	struct hc_error err;
	struct forge f = {0};
	char url[320], ch_req[128], ch_st[128];
	lcm_t *lc;
	int c, j;
	static const struct option opts[] = {
	    {"config", required_argument, NULL, 'c'}, {"key", required_argument, NULL, 'k'},
	    {"joint", required_argument, NULL, 'j'},  {"target-deg", required_argument, NULL, 't'},
	    {"wait", required_argument, NULL, 'w'},   {NULL, 0, NULL, 0}};

	while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'k':
			key_file = optarg;
			break;
		case 'j':
			joint = optarg;
			break;
		case 't':
			target_deg = atof(optarg);
			break;
		case 'w':
			wait_s = atof(optarg);
			break;
		default:
			return 2;
		}
	}
	if (!config || !key_file || !joint || !isfinite(target_deg)) {
		fprintf(stderr, "usage: cellvm-forge --config FILE --key FILE --joint NAME "
				"--target-deg D [--wait S]\n");
		return 2;
	}
	hc_error_clear(&err);
	if (hc_config_load(config, &cfg, &err) < 0 || hc_link_key_load(key_file, &key, &err) < 0) {
		fprintf(stderr, "cellvm-forge: %s\n", err.msg);
		return 2;
	}
	for (j = 0; j < cfg.robot.n_joints && strcmp(cfg.robot.joint[j].name, joint); j++)
		;
	if (j == cfg.robot.n_joints) {
		fprintf(stderr, "cellvm-forge: %s has no joint %s\n", config, joint);
		return 2;
	}
	hc_daemon_lcm_url(&cfg.daemon, url, sizeof(url));
	hc_channel(ch_req, sizeof(ch_req), cfg.robot.name, "MOVE_REQUEST");
	hc_channel(ch_st, sizeof(ch_st), cfg.robot.name, "MOVE_STATUS");
	lc = lcm_create(url);
	if (!lc) {
		fprintf(stderr, "cellvm-forge: cannot join LCM at %s\n", url);
		return 2;
	}
	headcal_move_status_t_subscribe(lc, ch_st, on_status, &f);
	if (hc_link_random(&f.session) < 0)
		return 2;
	spin(lc, 3, &f, 0); /* the announcements: twice a second */
	if (!f.heard) {
		fprintf(stderr, "cellvm-forge: no announcement on %s in 3 s\n", ch_st);
		lcm_destroy(lc);
		return 2;
	}
	/* a session's first request a stop, as the daemon's; then the move with the latest nonce */
	if (send_request(lc, ch_req, &key, &f, cfg.robot.name, 1, NULL, 0) < 0)
		return 2;
	spin(lc, 1.5, &f, 0);
	if (send_request(lc, ch_req, &key, &f, cfg.robot.name, 2, joint,
			 target_deg * (cfg.robot.joint[j].type == HC_JOINT_REVOLUTE ? M_PI / 180
										    : 1e-3)) < 0)
		return 2;
	spin(lc, wait_s, &f, 1);
	lcm_destroy(lc);
	printf("cellvm-forge: %s\n", f.answered
					 ? "the controller took the move"
					 : "no answer to the move: the controller dropped it");
	return f.answered ? 0 : 3;
}
