/* The user names of control-socket peers, looked up off the event loop: getpwuid_r may ask
 * LDAP or sssd and wait seconds for them, and the loop sends stops and feeds the watchdog. The
 * loop takes a name from a small cache (a short mutex, never NSS); a uid not in it is looked up
 * by a thread of its own, and named by its number until then. */
#define _GNU_SOURCE /* pthread_timedjoin_np */
#include "daemon_private.h"

#include <errno.h>
#include <grp.h>
#include <pthread.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NAMES 32

enum { FREE = 0, ASKED, KNOWN };

struct hcd_names {
	pthread_t th;
	pthread_mutex_t mu;
	pthread_cond_t cv;
	int stop, running;
	gid_t group; /* its members are looked up first */
	uint64_t clock;
	struct {
		uid_t uid;
		int state;
		uint64_t used;
		char name[HC_CONTROL_NAME_MAX];
	} e[NAMES];
};

/* The entry of uid, or a free or least recently used one (given to uid, ASKED). Locked. */
static int slot(struct hcd_names *n, uid_t uid)
{
	int i, best = 0;

	for (i = 0; i < NAMES; i++)
		if (n->e[i].state != FREE && n->e[i].uid == uid)
			return i;
	for (i = 0; i < NAMES; i++) {
		if (n->e[i].state == FREE) {
			best = i;
			break;
		}
		if (n->e[i].used < n->e[best].used)
			best = i;
	}
	n->e[best].uid = uid;
	n->e[best].state = ASKED;
	snprintf(n->e[best].name, sizeof(n->e[best].name), "%u", (unsigned)uid);
	return best;
}

static void store(struct hcd_names *n, uid_t uid, const char *name)
{
	int i;

	pthread_mutex_lock(&n->mu);
	i = slot(n, uid);
	snprintf(n->e[i].name, sizeof(n->e[i].name), "%s", name);
	n->e[i].state = KNOWN;
	n->e[i].used = ++n->clock;
	pthread_mutex_unlock(&n->mu);
}

static void prime_group(struct hcd_names *n)
{
	struct group gr, *res = NULL;
	char *buf = malloc(65536);
	size_t i;

	if (!buf)
		return;
	if (getgrgid_r(n->group, &gr, buf, 65536, &res) == 0 && res)
		for (i = 0; res->gr_mem[i] && i < NAMES / 2; i++) {
			struct passwd pw, *pr = NULL;
			char pbuf[4096];
			if (getpwnam_r(res->gr_mem[i], &pw, pbuf, sizeof(pbuf), &pr) == 0 && pr)
				store(n, pr->pw_uid, pr->pw_name);
		}
	free(buf);
}

static void *names_thread(void *arg)
{
	struct hcd_names *n = arg;

	prime_group(n);
	pthread_mutex_lock(&n->mu);
	while (!n->stop) {
		int i, asked = -1;
		for (i = 0; i < NAMES && asked < 0; i++)
			if (n->e[i].state == ASKED)
				asked = i;
		if (asked < 0) {
			pthread_cond_wait(&n->cv, &n->mu);
			continue;
		}
		{
			uid_t uid = n->e[asked].uid;
			char name[HC_CONTROL_NAME_MAX];
			pthread_mutex_unlock(&n->mu);
			hc_control_user_name(uid, name, sizeof(name)); /* may block: NSS */
			store(n, uid, name);
			pthread_mutex_lock(&n->mu);
		}
	}
	pthread_mutex_unlock(&n->mu);
	return NULL;
}

struct hcd_names *hcd_names_start(gid_t group, struct hc_error *err)
{
	struct hcd_names *n = calloc(1, sizeof(*n));
	int rc;

	if (!n) {
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	n->group = group;
	pthread_mutex_init(&n->mu, NULL);
	pthread_cond_init(&n->cv, NULL);
	rc = pthread_create(&n->th, NULL, names_thread, n);
	if (rc) {
		hc_error_set(err, -rc, "the user-name lookup thread: %s", strerror(rc));
		free(n);
		return NULL;
	}
	n->running = 1;
	return n;
}

int hcd_names_get(struct hcd_names *n, uid_t uid, char *name, size_t len)
{
	int i, known;

	if (!n) {
		snprintf(name, len, "%u", (unsigned)uid);
		return 0;
	}
	pthread_mutex_lock(&n->mu);
	i = slot(n, uid);
	known = n->e[i].state == KNOWN;
	n->e[i].used = ++n->clock;
	snprintf(name, len, "%s", n->e[i].name);
	if (!known)
		pthread_cond_signal(&n->cv);
	pthread_mutex_unlock(&n->mu);
	return known;
}

void hcd_names_stop(struct hcd_names *n)
{
	struct timespec ts;

	if (!n)
		return;
	pthread_mutex_lock(&n->mu);
	n->stop = 1;
	pthread_cond_signal(&n->cv);
	pthread_mutex_unlock(&n->mu);
	clock_gettime(CLOCK_REALTIME, &ts);
	ts.tv_sec += 1;
	/* a lookup hung in NSS does not hold up the exit: the thread and its memory are left */
	if (n->running && pthread_timedjoin_np(n->th, NULL, &ts) != 0)
		return;
	pthread_mutex_destroy(&n->mu);
	pthread_cond_destroy(&n->cv);
	free(n);
}
