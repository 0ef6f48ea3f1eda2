/* Test helper: CiA 406 encoder emulators served on their own thread over a local bus, stopped
 * through an eventfd. Header-only; not part of the library. */
#ifndef TESTS_CAN_NODE_THREAD_H
#define TESTS_CAN_NODE_THREAD_H

#include <check.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "hc_can.h"
#include "hc_canopen_node.h"

struct node_thread {
	struct hc_co_node *node[4];
	int n;
	struct hc_can *can;
	int stop_fd;
	pthread_t th;
	int rc;
	hc_co_node_sync_fn on_sync;
	void *ctx;
};

static void *node_thread_main(void *arg)
{
	struct node_thread *t = arg;

	t->rc = hc_co_node_run(t->node, t->n, t->can, t->stop_fd, t->on_sync, t->ctx);
	return NULL;
}

/* Open the node side's endpoint on bus (now, so that later endpoints see it) and serve. */
static inline void node_thread_start(struct node_thread *t, const char *bus)
{
	struct hc_can_opts o = {.backend = HC_CAN_LOCAL};
	struct hc_error err = {0};

	snprintf(o.name, sizeof(o.name), "%s", bus);
	t->can = hc_can_open(&o, NULL, 0, &err);
	ck_assert_msg(t->can != NULL, "%s", err.msg);
	t->stop_fd = eventfd(0, EFD_CLOEXEC);
	ck_assert_int_ge(t->stop_fd, 0);
	ck_assert_int_eq(pthread_create(&t->th, NULL, node_thread_main, t), 0);
}

static inline int node_thread_stop(struct node_thread *t)
{
	uint64_t one = 1;
	int i;

	ck_assert_int_eq(write(t->stop_fd, &one, sizeof(one)), sizeof(one));
	pthread_join(t->th, NULL);
	close(t->stop_fd);
	hc_can_close(t->can);
	for (i = 0; i < t->n; i++)
		hc_co_node_destroy(t->node[i]);
	return t->rc;
}

static inline char *make_bus(void)
{
	char *dir = strdup("/tmp/hc-bus-XXXXXX");

	ck_assert_ptr_nonnull(mkdtemp(dir));
	return dir;
}

static inline void remove_bus(char *dir)
{
	rmdir(dir); /* every endpoint unlinked itself; a leftover makes this fail harmlessly */
	free(dir);
}

#endif
