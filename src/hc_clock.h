/* The clocks every part of headcal reads: CLOCK_MONOTONIC for intervals and deadlines (in ns,
 * or in s for humans and tests), CLOCK_REALTIME in microseconds for LCM's utime fields, and
 * the timespec arithmetic of absolute deadlines (clock_nanosleep, pthread_cond_timedwait).
 * clock_gettime only: real-time safe, any thread. */
#ifndef HC_CLOCK_H
#define HC_CLOCK_H

#include <stdint.h>
#include <time.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_NS_PER_S 1000000000LL

/* CLOCK_MONOTONIC in ns. Real-time safe. */
int64_t hc_clock_mono_ns(void);

/* CLOCK_MONOTONIC as a timespec (for absolute deadlines). Real-time safe. */
struct timespec hc_clock_mono_ts(void);

/* CLOCK_MONOTONIC in s. Real-time safe. */
double hc_clock_mono_s(void);

/* CLOCK_REALTIME in microseconds since the epoch (LCM's utime). Real-time safe. */
int64_t hc_clock_utime(void);

/* A timespec in ns. Real-time safe. */
int64_t hc_clock_ts_ns(const struct timespec *t);

/* ns (>= 0) as a timespec, tv_nsec in [0, 1e9). Real-time safe. */
struct timespec hc_clock_ns_ts(int64_t ns);

/* t += ns (either sign), tv_nsec kept in [0, 1e9): the next absolute deadline. Real-time
 * safe. */
void hc_clock_ts_add_ns(struct timespec *t, int64_t ns);

#ifdef __cplusplus
}
#endif
#endif
