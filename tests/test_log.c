/* Logging: one message is one line with its level prefix, whatever the text it formats; the
 * level filter; the rate limit's burst and its "suppressed" line. */
#define _GNU_SOURCE
#include <check.h>
#include "harness_suite.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hc_cycle.h"
#include "hc_log.h"

/* stderr into a temporary file between capture_begin() and capture_end(), which returns what
 * was written (the caller frees it). */
static FILE *cap;
static int saved_fd;

static void capture_begin(void)
{
	cap = tmpfile();
	ck_assert_ptr_nonnull(cap);
	fflush(stderr);
	saved_fd = dup(STDERR_FILENO);
	ck_assert_int_ge(saved_fd, 0);
	ck_assert_int_ge(dup2(fileno(cap), STDERR_FILENO), 0);
}

static char *capture_end(void)
{
	char *buf;
	long n;

	fflush(stderr);
	dup2(saved_fd, STDERR_FILENO);
	close(saved_fd);
	fseek(cap, 0, SEEK_END);
	n = ftell(cap);
	rewind(cap);
	buf = calloc(1, (size_t)n + 1);
	ck_assert_int_eq(fread(buf, 1, (size_t)n, cap), (size_t)n);
	fclose(cap);
	return buf;
}

static int count_lines(const char *s)
{
	int n = 0;

	for (; *s; s++)
		n += *s == '\n';
	return n;
}

START_TEST(network_text_stays_in_its_line)
{
	/* a robot name as a hostile LCM peer might send it */
	const char *robot = "x\n<0>forged emergency\r\n\x1b[2Jy\x7f";
	char *out, s[] = "a\nb\tc\x01\x1f\x7f~\xc3\xa9";

	hc_log_set_prefix(1);
	hc_log_set_level(HC_LOG_DEBUG);
	capture_begin();
	hc_log(HC_LOG_NOTICE, "command for robot '%s' ignored", robot);
	hc_log(HC_LOG_INFO, "plain");
	out = capture_end();
	ck_assert_int_eq(count_lines(out), 2);
	ck_assert_str_eq(out, "<5>command for robot 'x?<0>forged emergency???[2Jy?' ignored\n"
			      "<6>plain\n");
	free(out);

	/* printable and UTF-8 bytes stay; every control character becomes '?' */
	hc_log_sanitize(s);
	ck_assert_str_eq(s, "a?b?c???~\xc3\xa9");
}
END_TEST

/* The longest fault line headcald writes: "calibration stopped (FAULT): " and a cycle's status
 * message at its longest (HC_CYCLE_MSG_MAX - 1 characters): whole, its end included. */
START_TEST(longest_fault_line_whole)
{
	char msg[HC_CYCLE_MSG_MAX], want[2 * HC_CYCLE_MSG_MAX], *out;
	int f, longest = 0;

	for (f = 0; f < HC_FAULT_COUNT; f++)
		if ((int)strlen(hc_fault_name((enum hc_fault)f)) > longest)
			longest = (int)strlen(hc_fault_name((enum hc_fault)f));
	memset(msg, 'm', sizeof(msg) - 1);
	memcpy(msg + sizeof(msg) - 1 - strlen("; the end"), "; the end", strlen("; the end") + 1);
	hc_log_set_prefix(1);
	hc_log_set_level(HC_LOG_DEBUG);
	capture_begin();
	hc_log(HC_LOG_ERR, "calibration stopped (%*s): %s", longest, "f", msg);
	out = capture_end();
	snprintf(want, sizeof(want), "<3>calibration stopped (%*s): %s\n", longest, "f", msg);
	ck_assert_str_eq(out, want);
	free(out);
}
END_TEST

START_TEST(level_and_rate_limit)
{
	struct hc_ratelimit rl = {.interval_ns = 60000000000LL, .burst = 2};
	char *out;
	int i;

	hc_log_set_prefix(0);
	hc_log_set_level(HC_LOG_NOTICE);
	capture_begin();
	hc_log(HC_LOG_INFO, "dropped by level");
	for (i = 0; i < 5; i++)
		hc_log_limited(&rl, HC_LOG_WARNING, "fault %d", i);
	out = capture_end();
	ck_assert_str_eq(out, "fault 0\nfault 1\n");
	ck_assert_int_eq(rl.suppressed, 3);
	free(out);
	/* the next interval says how many it dropped */
	rl.begin_ns -= rl.interval_ns;
	capture_begin();
	hc_log_limited(&rl, HC_LOG_WARNING, "fault again");
	out = capture_end();
	ck_assert_str_eq(out, "3 similar messages suppressed\nfault again\n");
	free(out);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("log");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, network_text_stays_in_its_line);
	tcase_add_test(tc, level_and_rate_limit);
	tcase_add_test(tc, longest_fault_line_whole);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
