/* The seeded generator of the accuracy predictor (src/accuracy.c) and the simulated cell
 * (src/sim/sim_model.c): xoshiro256** (Blackman and Vigna), its state filled from splitmix64.
 * Each caller makes its own Gaussians from hc_rng_uniform; their
 * draws are part of what the tests and the published accuracy figures reproduce, so the
 * sequence for a given state never changes. Real-time safe, one generator per thread. */
#ifndef HC_RNG_H
#define HC_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct hc_rng {
	uint64_t s[4];
};

/* One step of splitmix64 on *x: the next 64-bit value. Also for deriving seeds. */
uint64_t hc_rng_splitmix64(uint64_t *x);

/* The state from four splitmix64 steps on x. */
void hc_rng_seed(struct hc_rng *g, uint64_t x);

/* The generator of trial `trial` of stream `stream` under seed (the predictor's: every trial
 * has its own, so that its numbers depend neither on the order of the work nor on the other
 * streams). */
void hc_rng_seed_trial(struct hc_rng *g, uint64_t seed, uint64_t stream, uint64_t trial);

/* The next 64 bits. */
uint64_t hc_rng_next(struct hc_rng *g);

/* Uniform in [0, 1): the top 53 bits of hc_rng_next. */
double hc_rng_uniform(struct hc_rng *g);

#ifdef __cplusplus
}
#endif
#endif
