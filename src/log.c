/* Logging for the programs (library modules do not log): one sanitised line per message on
 * stderr with the syslog level prefix journald reads, rate-limited on repeating fault paths. */
#include "hc_log.h"
#include "hc_clock.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static atomic_int log_level = HC_LOG_INFO;
static atomic_int log_prefix = 1;

static const char *const names[] = {"emerg",   "alert",	 "crit", "err",
				    "warning", "notice", "info", "debug"};

void hc_log_set_level(int level)
{
	atomic_store(&log_level, level);
}

int hc_log_get_level(void)
{
	return atomic_load(&log_level);
}

void hc_log_set_prefix(int on)
{
	atomic_store(&log_prefix, on);
}

const char *hc_log_level_name(int level)
{
	return level >= 0 && level <= 7 ? names[level] : "?";
}

int hc_log_level_parse(const char *name)
{
	int i;

	for (i = 0; i < 8; i++)
		if (!strcmp(name, names[i]))
			return i;
	return -1;
}

void hc_log_sanitize(char *s)
{
	for (; *s; s++)
		if ((unsigned char)*s < 0x20 || *s == 0x7f)
			*s = '?';
}

static void vlog(int level, const char *fmt, va_list ap)
{
	char line[HC_LOG_LINE_MAX];
	int n = 0;

	if (atomic_load(&log_prefix))
		n = snprintf(line, sizeof(line), "<%d>", level);
	vsnprintf(line + n, sizeof(line) - (size_t)n, fmt, ap);
	/* text from the network (a robot name, a controller's message) stays in this line */
	hc_log_sanitize(line + n);
	/* one write per line, so lines of different threads do not interleave */
	fprintf(stderr, "%s\n", line);
}

void hc_log(int level, const char *fmt, ...)
{
	va_list ap;

	if (level > atomic_load(&log_level))
		return;
	va_start(ap, fmt);
	vlog(level, fmt, ap);
	va_end(ap);
}

void hc_log_limited(struct hc_ratelimit *rl, int level, const char *fmt, ...)
{
	int64_t now;
	va_list ap;

	if (level > atomic_load(&log_level))
		return;
	now = hc_clock_mono_ns();
	if (rl->begin_ns == 0 || now - rl->begin_ns >= rl->interval_ns) {
		if (rl->suppressed)
			hc_log(HC_LOG_WARNING, "%llu similar messages suppressed",
			       (unsigned long long)rl->suppressed);
		rl->begin_ns = now;
		rl->printed = 0;
		rl->suppressed = 0;
	}
	if (rl->printed >= rl->burst) {
		rl->suppressed++;
		return;
	}
	rl->printed++;
	va_start(ap, fmt);
	vlog(level, fmt, ap);
	va_end(ap);
}
