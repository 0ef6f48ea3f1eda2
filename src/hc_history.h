/* Results over time: the quantities a stored result carries (head offset, registrations) with
 * their predicted 1 sigma, and the comparison of two results that both `headcal verify` (a
 * check against the last full calibration) and `headcal history` (every result against the
 * first calibration: the control limits, drift) make. Pure functions on the JSON documents
 * of src/store.c (docs/daemon.md describes their keys); they do no I/O and never log. Any
 * thread. */
#ifndef HC_HISTORY_H
#define HC_HISTORY_H

#include <stddef.h>
#include <stdint.h>

#include <json-c/json.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_HIST_MAX_Q	 6
#define HC_HIST_NAME_MAX 24
#define HC_HIST_ID_MAX	 32

/* headcal verify's default: the false alarm rate of a whole check of an unchanged cell, all its
 * quantities together, under Gaussian errors of the predicted sigmas (docs/verify.md). */
#define HC_VERIFY_FALSE_ALARM 0.003

/* headcal history's control limits: each quantity on its own, this many combined sigma. */
#define HC_HIST_LIMIT_K 3.0

/* One quantity of a result: "tx", "ty" (the head offset, when both axes solved it),
 * "registration_x", "registration_y" (where each sensor's zero lies), and "offset_x",
 * "offset_y" (the head offset's component along each axis measured: what a one-axis check
 * compares; redundant beside tx and ty). */
struct hc_hist_quantity {
	char name[HC_HIST_NAME_MAX];
	double value, sigma; /* m */
};

/* What a stored result says for the history. */
struct hc_hist_point {
	char id[HC_HIST_ID_MAX];
	int64_t utime;			/* us since the epoch */
	int verify;			/* a check ("kind": "verify"), else a calibration */
	char reference[HC_HIST_ID_MAX]; /* a check: the calibration it checked */
	int passed;			/* a check: its verdict (1, 0); -1 for a calibration */
	double station[2];		/* m, per axis; NAN when that axis was not measured */
	int replay;			/* a replay (headcal replay --store) of replay_of */
	char replay_of[HC_HIST_ID_MAX];
	int n;
	struct hc_hist_quantity q[HC_HIST_MAX_Q];
};

/* Read a stored result. 0, or -EINVAL when it is not one (no id, no offset or axes). */
int hc_hist_point_from_json(struct json_object *result, struct hc_hist_point *p);

/* Does p's tx and ty say all that its quantity name says (an offset component)? */
int hc_hist_redundant(const struct hc_hist_point *p, const char *name);

/* The quantity called name in p, or NULL. */
const struct hc_hist_quantity *hc_hist_find(const struct hc_hist_point *p, const char *name);

/* One quantity of a comparison. */
struct hc_hist_diff {
	char name[HC_HIST_NAME_MAX];
	double value, reference; /* m */
	double difference;	 /* value - reference, m */
	double tolerance;	 /* m: tol_m, or k * sqrt(sigma^2 + reference sigma^2) */
	int within;		 /* |difference| <= tolerance */
};

struct hc_hist_compare {
	int n; /* the quantities both results carry */
	struct hc_hist_diff d[HC_HIST_MAX_Q];
	int passed; /* every one within (0 when none is shared) */
	double k;   /* the multiple of the combined sigma each tolerance is; 0 with tol_m */
};

/* The multiple k of the combined 1 sigma that n independent Gaussian quantities each stay
 * within so that all n together stay within with probability 1 - rate (Sidak): each one's
 * two-sided rate is 1 - (1 - rate)^(1/n), k its normal quantile (3.37 for 4 quantities at
 * 0.3 %). NAN unless 0 < rate < 1 and n >= 1. */
double hc_hist_sidak_k(double rate, int n);

/* Compare p with ref, quantity by quantity, over those both carry (an offset component only
 * when one of them lacks tx, ty): a difference is within tol_m when tol_m > 0, else within k
 * times the combined predicted 1 sigma of the two, k = hc_hist_sidak_k(rate, out->n) for the
 * quantities compared, so that the comparison as a whole has the false alarm rate rate
 * (headcal verify: HC_VERIFY_FALSE_ALARM); rate 0: k = HC_HIST_LIMIT_K for each quantity on
 * its own (headcal history's control limits). */
void hc_hist_compare(const struct hc_hist_point *ref, const struct hc_hist_point *p, double tol_m,
		     double rate, struct hc_hist_compare *out);

/* The names of the quantities out of tolerance, comma-separated ("" when none). */
void hc_hist_flags(const struct hc_hist_compare *c, char *buf, size_t len);

#ifdef __cplusplus
}
#endif
#endif
