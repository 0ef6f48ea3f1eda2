/* struct hc_error: the first error recorded wins, so the message that reaches the user names
 * the root cause rather than a caller's restatement of it. */
#include <headcal/hc_error.h>

#include <stdarg.h>
#include <stdio.h>

int hc_error_set(struct hc_error *err, int code, const char *fmt, ...)
{
	va_list ap;

	if (!err || err->code)
		return code;
	err->code = code;
	va_start(ap, fmt);
	vsnprintf(err->msg, sizeof(err->msg), fmt, ap);
	va_end(ap);
	return code;
}

void hc_error_clear(struct hc_error *err)
{
	if (!err)
		return;
	err->code = 0;
	err->msg[0] = '\0';
}
