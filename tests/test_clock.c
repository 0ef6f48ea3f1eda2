/* The clocks (src/hc_clock.h): timespec and ns agree both ways, a deadline advanced by a
 * period carries into tv_sec and keeps tv_nsec in [0, 1e9) for either sign, and the readers
 * agree with clock_gettime. */
#include <check.h>
#include "harness_suite.h"
#include <stdlib.h>
#include <time.h>

#include "hc_clock.h"

START_TEST(timespec_and_ns)
{
	struct timespec t = {.tv_sec = 12, .tv_nsec = 345678901};
	struct timespec u;

	ck_assert_int_eq(hc_clock_ts_ns(&t), 12345678901LL);
	u = hc_clock_ns_ts(12345678901LL);
	ck_assert_int_eq(u.tv_sec, 12);
	ck_assert_int_eq(u.tv_nsec, 345678901);
	u = hc_clock_ns_ts(0);
	ck_assert_int_eq(u.tv_sec, 0);
	ck_assert_int_eq(u.tv_nsec, 0);
	u = hc_clock_ns_ts(HC_NS_PER_S - 1);
	ck_assert_int_eq(u.tv_sec, 0);
	ck_assert_int_eq(u.tv_nsec, 999999999);
}
END_TEST

START_TEST(deadline_increment)
{
	struct timespec t = {.tv_sec = 5, .tv_nsec = 999000000};
	int i;

	hc_clock_ts_add_ns(&t, 1000000); /* 1 ms: exactly onto the next second */
	ck_assert_int_eq(t.tv_sec, 6);
	ck_assert_int_eq(t.tv_nsec, 0);
	hc_clock_ts_add_ns(&t, 2500000000LL);
	ck_assert_int_eq(t.tv_sec, 8);
	ck_assert_int_eq(t.tv_nsec, 500000000);
	hc_clock_ts_add_ns(&t, -700000000);
	ck_assert_int_eq(t.tv_sec, 7);
	ck_assert_int_eq(t.tv_nsec, 800000000);
	hc_clock_ts_add_ns(&t, -7800000000LL);
	ck_assert_int_eq(t.tv_sec, 0);
	ck_assert_int_eq(t.tv_nsec, 0);
	/* a 10 ms period, next += period, 1000 times: 10 s on the nose */
	for (i = 0; i < 1000; i++) {
		hc_clock_ts_add_ns(&t, 10000000);
		ck_assert(t.tv_nsec >= 0 && t.tv_nsec < HC_NS_PER_S);
	}
	ck_assert_int_eq(hc_clock_ts_ns(&t), 10 * HC_NS_PER_S);
}
END_TEST

START_TEST(readers_agree)
{
	struct timespec a, r;
	int64_t mono, utime;
	double s;

	clock_gettime(CLOCK_MONOTONIC, &a);
	mono = hc_clock_mono_ns();
	s = hc_clock_mono_s();
	ck_assert(mono >= hc_clock_ts_ns(&a) && mono - hc_clock_ts_ns(&a) < HC_NS_PER_S);
	ck_assert(s * 1e9 >= (double)mono - 1e3 && s * 1e9 - (double)mono < 1e9);
	{
		struct timespec m = hc_clock_mono_ts();
		ck_assert(hc_clock_ts_ns(&m) >= mono);
	}
	clock_gettime(CLOCK_REALTIME, &r);
	utime = hc_clock_utime();
	ck_assert(utime >= hc_clock_ts_ns(&r) / 1000 &&
		  utime - hc_clock_ts_ns(&r) / 1000 < 1000000);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("clock");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, timespec_and_ns);
	tcase_add_test(tc, deadline_increment);
	tcase_add_test(tc, readers_agree);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
