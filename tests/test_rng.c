/* The seeded generator (src/hc_rng.h): xoshiro256** and splitmix64 give the reference
 * implementations' numbers, and the predictor's and the simulated cell's seedings give the
 * very draws they gave before the generator had one home (src/accuracy.c and
 * src/sim/sim_model.c each had a copy): the accuracy figures and the tests depend on them. */
#include <check.h>
#include "harness_suite.h"
#include <stdlib.h>

#include "hc_rng.h"

START_TEST(reference_vectors)
{
	/* xoshiro256** from the state {1, 2, 3, 4}, as in Blackman and Vigna's
	 * xoshiro256starstar.c; splitmix64 from 0, as in their splitmix64.c */
	static const uint64_t xo[] = {11520, 0, 1509978240, 1215971899390074240ull};
	struct hc_rng g = {{1, 2, 3, 4}};
	uint64_t x = 0;
	int i;

	for (i = 0; i < 4; i++)
		ck_assert_uint_eq(hc_rng_next(&g), xo[i]);
	ck_assert_uint_eq(hc_rng_splitmix64(&x), 0xe220a8397b1dcdafull);
	ck_assert_uint_eq(hc_rng_splitmix64(&x), 0x6e789e6aa1b965f4ull);
}
END_TEST

/* The predictor's generator of (seed 42, stream 3, trial 7), as src/accuracy.c drew it. */
START_TEST(predictor_draws_unchanged)
{
	static const uint64_t want[] = {0x229802c9bd8e705full, 0xeecff891d64de84dull,
					0xd67ca3e902717cc1ull, 0xf31892e6c8d70a53ull};
	struct hc_rng g, h;
	int i;

	hc_rng_seed_trial(&g, 42, 3, 7);
	for (i = 0; i < 4; i++)
		ck_assert_uint_eq(hc_rng_next(&g), want[i]);
	hc_rng_seed_trial(&h, 42, 3, 7);
	ck_assert_double_eq(hc_rng_uniform(&h), (double)(want[0] >> 11) * 0x1.0p-53);
	hc_rng_seed_trial(&h, 42, 3, 8); /* another trial, another sequence */
	ck_assert_uint_ne(hc_rng_next(&h), want[0]);
}
END_TEST

/* The simulated cell's seeding (seed 7, stream 100: src/sim/sim_model.c) is hc_rng_seed of
 * seed * 0x100000001b3 ^ (stream + 1) * 0x9e3779b97f4a7c15. */
START_TEST(cell_draws_unchanged)
{
	static const uint64_t want[] = {0x50f6b3856bc3c39bull, 0x2161f8b9b5bd363dull,
					0x7806f06e1dcc34e5ull, 0xb40ac9daa59386aaull};
	struct hc_rng g;
	int i;

	hc_rng_seed(&g, 7 * 0x100000001b3ull ^ 101 * 0x9e3779b97f4a7c15ull);
	for (i = 0; i < 4; i++)
		ck_assert_uint_eq(hc_rng_next(&g), want[i]);
}
END_TEST

START_TEST(uniform_range)
{
	struct hc_rng g;
	double lo = 1, hi = 0, sum = 0;
	int i;

	hc_rng_seed(&g, 1);
	for (i = 0; i < 100000; i++) {
		double u = hc_rng_uniform(&g);
		ck_assert(u >= 0 && u < 1);
		lo = u < lo ? u : lo;
		hi = u > hi ? u : hi;
		sum += u;
	}
	ck_assert(lo < 1e-3 && hi > 1 - 1e-3);
	ck_assert_double_eq_tol(sum / 100000, 0.5, 0.005);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("rng");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, reference_vectors);
	tcase_add_test(tc, predictor_draws_unchanged);
	tcase_add_test(tc, cell_draws_unchanged);
	tcase_add_test(tc, uniform_range);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
