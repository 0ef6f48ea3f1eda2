/* The clocks and the timespec arithmetic of absolute deadlines (src/hc_clock.h), one home for
 * what every module needs: clock_gettime and integer arithmetic, nothing that blocks. */
#include "hc_clock.h"

int64_t hc_clock_ts_ns(const struct timespec *t)
{
	return (int64_t)t->tv_sec * HC_NS_PER_S + t->tv_nsec;
}

struct timespec hc_clock_ns_ts(int64_t ns)
{
	struct timespec t = {.tv_sec = (time_t)(ns / HC_NS_PER_S),
			     .tv_nsec = (long)(ns % HC_NS_PER_S)};
	return t;
}

void hc_clock_ts_add_ns(struct timespec *t, int64_t ns)
{
	int64_t sec = ns / HC_NS_PER_S, nsec = t->tv_nsec + ns % HC_NS_PER_S;

	if (nsec >= HC_NS_PER_S) {
		nsec -= HC_NS_PER_S;
		sec++;
	} else if (nsec < 0) {
		nsec += HC_NS_PER_S;
		sec--;
	}
	t->tv_sec += (time_t)sec;
	t->tv_nsec = (long)nsec;
}

int64_t hc_clock_mono_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return hc_clock_ts_ns(&t);
}

struct timespec hc_clock_mono_ts(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return t;
}

double hc_clock_mono_s(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int64_t hc_clock_utime(void)
{
	struct timespec t;

	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000LL + t.tv_nsec / 1000;
}
