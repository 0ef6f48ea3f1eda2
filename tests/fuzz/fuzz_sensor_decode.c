/* libFuzzer: Modbus register decoding (src/sensor_decode.c): every register type and word
 * order, scales and offsets inside the config's ranges, the stroke check, and the sample
 * statistics. Properties: integer registers decode to a value inside their type and encode
 * back to the same registers; a float decodes to the same bits unless it is NaN; decode
 * returns 0 only for a finite reading inside the stroke; stats give min <= mean <= max. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_sensor.h>

static uint64_t take(const uint8_t **p, size_t *n, int bytes)
{
	uint64_t v = 0;

	while (bytes-- > 0) {
		v = v << 8 | (*n ? **p : 0);
		if (*n) {
			(*p)++;
			(*n)--;
		}
	}
	return v;
}

/* A finite double from 8 input bytes, folded into [-lim, lim]. */
static double take_double(const uint8_t **p, size_t *n, double lim)
{
	uint64_t u = take(p, n, 8);
	double d;

	memcpy(&d, &u, sizeof(d));
	if (!isfinite(d))
		return 0;
	return fmod(d, lim);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct hc_sensor_cfg s;
	struct hc_sensor_reading r;
	uint16_t regs[2], back[2];
	double vals[32];
	struct hc_sensor_sample st;
	int rc, nv, i;

	memset(&s, 0, sizeof(s));
	s.fmt.type = (enum hc_reg_type)(take(&data, &size, 1) % 5);
	s.fmt.order = (enum hc_word_order)(take(&data, &size, 1) % 4);
	s.fmt.scale = take_double(&data, &size, 1e6);
	s.fmt.offset = take_double(&data, &size, 1e3);
	s.direction = (take(&data, &size, 1) & 1) ? -1 : 1;
	s.stroke_min = take_double(&data, &size, 10);
	s.stroke = fabs(take_double(&data, &size, 10));
	regs[0] = (uint16_t)take(&data, &size, 2);
	regs[1] = (uint16_t)take(&data, &size, 2);

	rc = hc_sensor_decode(&s, regs, &r);
	if (rc == 0 && (!isfinite(r.m) || r.device_m < s.stroke_min - 1e-6 ||
			r.device_m > s.stroke_min + s.stroke + 1e-6))
		abort();
	if (rc != 0 && rc != -EDOM && rc != -ERANGE)
		abort();
	if (s.fmt.type != HC_REG_FLOAT32 && !isfinite(r.raw))
		abort();

	/* registers -> raw -> registers */
	memset(back, 0, sizeof(back));
	if (s.fmt.type != HC_REG_FLOAT32 || !isnan(r.raw)) {
		if (hc_sensor_raw_encode(&s.fmt, r.raw, back) != 0)
			abort();
		if (back[0] != regs[0] ||
		    (hc_reg_type_words(s.fmt.type) == 2 && back[1] != regs[1]))
			abort();
	}
	/* metres -> registers never writes out of the type's words, and refuses NaN */
	(void)hc_sensor_encode(&s.fmt, take_double(&data, &size, 1e12), back);
	if (s.fmt.type != HC_REG_FLOAT32 && hc_sensor_raw_encode(&s.fmt, NAN, back) != -EDOM)
		abort();

	nv = 0;
	while (size >= 8 && nv < (int)(sizeof(vals) / sizeof(vals[0])))
		vals[nv++] = take_double(&data, &size, 1e3);
	rc = hc_sensor_stats(vals, nv, s.direction, 1e-3, &st);
	if (nv < 1) {
		if (rc != -EINVAL)
			abort();
	} else {
		if (st.min > st.max || st.mean < st.min - 1e-9 * fabs(st.min) - 1e-300 ||
		    st.mean > st.max + 1e-9 * fabs(st.max) + 1e-300 || st.n != nv)
			abort();
		for (i = 0; i < nv; i++)
			if (vals[i] < st.min || vals[i] > st.max)
				abort();
	}
	return 0;
}
