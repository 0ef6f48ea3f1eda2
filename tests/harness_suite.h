/* Every Check suite's main(): the suite run as CK_ENV says (CK_VERBOSITY, CK_FORK, as
 * tests/CMakeLists.txt sets them) and the exit status ctest reads. Header-only, so that the
 * unit suites need not link the process harness (harness.h) for it. */
#ifndef HEADCAL_TESTS_HARNESS_SUITE_H
#define HEADCAL_TESTS_HARNESS_SUITE_H

#include <check.h>
#include <stdlib.h>

/* Run every test of s (the runner frees it): EXIT_SUCCESS when none failed, else EXIT_FAILURE. */
static inline int harness_run_suite(Suite *s)
{
	SRunner *sr = srunner_create(s);
	int failed;

	srunner_run_all(sr, CK_ENV);
	failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

#endif
