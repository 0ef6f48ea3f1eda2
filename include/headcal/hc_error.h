/* Errors: functions return 0 or a negative errno and, where the caller needs words, fill a
 * struct hc_error with one line that names what and where (file:line for config). */
#ifndef HC_ERROR_H
#define HC_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

#define HC_ERROR_MSG_MAX 512

struct hc_error {
	int code;		    /* negative errno, 0 when no error was recorded */
	char msg[HC_ERROR_MSG_MAX]; /* one line, no trailing newline */
};

/* Record an error (first one wins, so the root cause is kept); returns code. Any thread. */
int hc_error_set(struct hc_error *err, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Reset to "no error". Any thread. */
void hc_error_clear(struct hc_error *err);

#ifdef __cplusplus
}
#endif
#endif
