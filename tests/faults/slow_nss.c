/* A name service that takes its time, as LDAP or sssd can: getpwuid_r waits
 * HEADCAL_SLOW_NSS_MS milliseconds, then answers as the C library does. test_watchdog loads it
 * into headcald with LD_PRELOAD to show that a connect flood with slow name lookups does not
 * keep the daemon's loop from feeding the watchdog (docs/security.md). */
#define _GNU_SOURCE /* RTLD_NEXT */
#include <dlfcn.h>
#include <pwd.h>
#include <stdlib.h>
#include <time.h>

int getpwuid_r(uid_t uid, struct passwd *pw, char *buf, size_t len, struct passwd **res)
{
	static int (*real)(uid_t, struct passwd *, char *, size_t, struct passwd **);
	const char *ms = getenv("HEADCAL_SLOW_NSS_MS");
	long v = ms ? atol(ms) : 0;

	if (!real)
		real = (int (*)(uid_t, struct passwd *, char *, size_t, struct passwd **))dlsym(
		    RTLD_NEXT, "getpwuid_r");
	if (v > 0) {
		struct timespec ts = {.tv_sec = v / 1000, .tv_nsec = (v % 1000) * 1000000L};
		nanosleep(&ts, NULL);
	}
	return real ? real(uid, pw, buf, len, res) : -1;
}
