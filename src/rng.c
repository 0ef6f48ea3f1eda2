/* xoshiro256** and splitmix64 (src/hc_rng.h): the one generator the predictor and the
 * simulated cell draw from. */
#include "hc_rng.h"

uint64_t hc_rng_splitmix64(uint64_t *x)
{
	uint64_t z = (*x += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

void hc_rng_seed(struct hc_rng *g, uint64_t x)
{
	int i;

	for (i = 0; i < 4; i++)
		g->s[i] = hc_rng_splitmix64(&x);
}

void hc_rng_seed_trial(struct hc_rng *g, uint64_t seed, uint64_t stream, uint64_t trial)
{
	uint64_t x = seed, k;

	k = hc_rng_splitmix64(&x) ^ (stream * 0xd1b54a32d192ed03ull);
	x = k;
	k = hc_rng_splitmix64(&x) ^ (trial * 0x8cb92ba72f3d8dd7ull);
	hc_rng_seed(g, k);
}

static inline uint64_t rotl(uint64_t x, int k)
{
	return (x << k) | (x >> (64 - k));
}

uint64_t hc_rng_next(struct hc_rng *g)
{
	uint64_t *s = g->s;
	const uint64_t result = rotl(s[1] * 5, 7) * 9;
	const uint64_t t = s[1] << 17;

	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return result;
}

double hc_rng_uniform(struct hc_rng *g)
{
	return (double)(hc_rng_next(g) >> 11) * 0x1.0p-53;
}
