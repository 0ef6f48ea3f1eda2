/* Logging for the daemon and the command-line tools (library modules do not log): one line
 * per message on stderr with a syslog level prefix (<3> err .. <7> debug) that journald reads.
 * The level is checked before formatting; hc_log_limited() drops repeats of a fault path
 * beyond a burst per interval and says how many it dropped. Control characters in a message
 * are printed as '?'. Any non-real-time thread. */
#ifndef HC_LOG_H
#define HC_LOG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The longest line written (longer ones are cut): room for a fault's whole message, the cycle's
 * status (HC_CYCLE_MSG_MAX) with the words the daemon puts before it. */
#define HC_LOG_LINE_MAX 2048

enum { HC_LOG_ERR = 3, HC_LOG_WARNING = 4, HC_LOG_NOTICE = 5, HC_LOG_INFO = 6, HC_LOG_DEBUG = 7 };

/* Messages above level are dropped (default HC_LOG_INFO). */
void hc_log_set_level(int level);
int hc_log_get_level(void);
/* Prefix lines with "<N>" (default on; off for a terminal's human reader). */
void hc_log_set_prefix(int on);

void hc_log(int level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* A rate limit: at most burst messages per interval_ns. Zero-initialise, set the two limits. */
struct hc_ratelimit {
	int64_t interval_ns;
	int burst;
	int64_t begin_ns;
	int printed;
	uint64_t suppressed;
};

void hc_log_limited(struct hc_ratelimit *rl, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Replace every control character of s (newline, CR, ESC, ...) with '?', in place: what
 * hc_log() does to each message, so that text from the network can neither start a forged
 * journal line ("\n<0>...") nor a forged sd_notify assignment ("\nWATCHDOG=1"). */
void hc_log_sanitize(char *s);

/* "err", "warning", ... for a level; the level for a name, or -1. */
const char *hc_log_level_name(int level);
int hc_log_level_parse(const char *name);

#ifdef __cplusplus
}
#endif
#endif
