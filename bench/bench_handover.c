/* The floor of a bus thread (bench/modbus.md, "The floor of two hand-overs"): what handing a
 * request to another thread and its answer back costs on this machine, with no Modbus in
 * between. A layered reading pays this on top of the bare round trip, whatever the queue.
 *
 *   build/bench_handover [rounds]            (default 20000)
 *
 * Three cases, each timed per round on CLOCK_MONOTONIC, percentiles printed:
 *   1. eventfd both ways: the caller writes the peer's eventfd and blocks reading its own, the
 *      peer blocks reading, then writes back (two wake-ups, four syscalls: the least there is);
 *   2. as the bus layer does it (src/modbus.c): a request under a mutex and a condvar signal,
 *      the answer under the mutex and an eventfd write, the caller in poll() then a read of
 *      the eventfd to clear it (two wake-ups, five syscalls);
 *   3. no wake-up: one eventfd write and read on the same thread (two syscalls). */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static void report(const char *what, double *v, int n)
{
	qsort(v, (size_t)n, sizeof(*v), cmp);
	printf("  %-52s %6.1f %6.1f %6.1f %6.1f\n", what, v[0] * 1e6, v[n / 10] * 1e6,
	       v[n / 2] * 1e6, v[n * 9 / 10] * 1e6);
}

/* case 1 */
static int to_peer, to_caller;

static void *echo(void *arg)
{
	uint64_t v;

	(void)arg;
	for (;;) {
		if (read(to_peer, &v, sizeof(v)) != sizeof(v) || v == 2)
			return NULL;
		v = 1;
		if (write(to_caller, &v, sizeof(v)) != sizeof(v))
			return NULL;
	}
}

/* case 2 */
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t cond = PTHREAD_COND_INITIALIZER;
static int queued, done, stop, efd;

static void *bus(void *arg)
{
	uint64_t one = 1;

	(void)arg;
	for (;;) {
		pthread_mutex_lock(&lock);
		while (!queued && !stop)
			pthread_cond_wait(&cond, &lock);
		if (stop) {
			pthread_mutex_unlock(&lock);
			return NULL;
		}
		queued--;
		pthread_mutex_unlock(&lock);
		pthread_mutex_lock(&lock);
		done++;
		pthread_mutex_unlock(&lock);
		if (write(efd, &one, sizeof(one)) != sizeof(one))
			return NULL;
	}
}

int main(int argc, char **argv)
{
	int n = argc > 1 ? atoi(argv[1]) : 20000, i;
	double *v;
	pthread_t t;
	uint64_t x = 1;

	if (argc > 2 || n < 100) {
		fprintf(stderr, "usage: bench_handover [rounds >= 100]\n");
		return 2;
	}
	v = calloc((size_t)n, sizeof(*v));
	to_peer = eventfd(0, EFD_CLOEXEC);
	to_caller = eventfd(0, EFD_CLOEXEC);
	efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (!v || to_peer < 0 || to_caller < 0 || efd < 0) {
		fprintf(stderr, "bench_handover: %s\n", strerror(errno));
		return 1;
	}
	printf("one round, us (%d rounds each): %27s %6s %6s %6s %6s\n", n, "", "p0", "p10", "p50",
	       "p90");

	if (pthread_create(&t, NULL, echo, NULL))
		return 1;
	for (i = 0; i < n; i++) {
		double t0 = now_s();
		x = 1;
		if (write(to_peer, &x, sizeof(x)) != sizeof(x) ||
		    read(to_caller, &x, sizeof(x)) != sizeof(x))
			return 1;
		v[i] = now_s() - t0;
	}
	x = 2;
	if (write(to_peer, &x, sizeof(x)) != sizeof(x))
		return 1;
	pthread_join(t, NULL);
	report("1. two hand-overs, eventfd both ways", v, n);

	if (pthread_create(&t, NULL, bus, NULL))
		return 1;
	for (i = 0; i < n; i++) {
		struct pollfd p = {.fd = efd, .events = POLLIN};
		double t0 = now_s();
		int got = 0;

		pthread_mutex_lock(&lock);
		queued++;
		pthread_mutex_unlock(&lock);
		pthread_cond_signal(&cond);
		while (!got) {
			if (poll(&p, 1, -1) < 0)
				return 1;
			pthread_mutex_lock(&lock);
			if (done) {
				done--;
				got = 1;
			}
			if (!done && read(efd, &x, sizeof(x)) < 0) {
				/* EAGAIN: already zero */
			}
			pthread_mutex_unlock(&lock);
		}
		v[i] = now_s() - t0;
	}
	pthread_mutex_lock(&lock);
	stop = 1;
	pthread_mutex_unlock(&lock);
	pthread_cond_signal(&cond);
	pthread_join(t, NULL);
	report("2. two hand-overs as the bus layer: condvar, eventfd", v, n);

	for (i = 0; i < n; i++) {
		double t0 = now_s();
		x = 1;
		if (write(efd, &x, sizeof(x)) != sizeof(x) || read(efd, &x, sizeof(x)) != sizeof(x))
			return 1;
		v[i] = now_s() - t0;
	}
	report("3. no hand-over: eventfd write and read, one thread", v, n);
	free(v);
	return 0;
}
