/* Registers to metres and back, the pure decoding the Modbus client and the simulated sensor
 * share (every register type and word order, scale, offset, the stroke check), and sample
 * statistics. Real-time safe. */
#include <headcal/hc_sensor.h>

#include <errno.h>
#include <float.h>
#include <math.h>
#include <string.h>

/* Readings exactly at the ends of the stroke must pass despite scale rounding. */
#define STROKE_EPS 1e-9

int hc_reg_type_words(enum hc_reg_type type)
{
	return type == HC_REG_INT16 || type == HC_REG_UINT16 ? 1 : 2;
}

static uint16_t swab16(uint16_t v)
{
	return (uint16_t)((v >> 8) | (v << 8));
}

static uint32_t get32(enum hc_word_order order, const uint16_t *r)
{
	switch (order) {
	case HC_ORDER_CDAB:
		return (uint32_t)r[1] << 16 | r[0];
	case HC_ORDER_BADC:
		return (uint32_t)swab16(r[0]) << 16 | swab16(r[1]);
	case HC_ORDER_DCBA:
		return (uint32_t)swab16(r[1]) << 16 | swab16(r[0]);
	case HC_ORDER_ABCD:
	default:
		return (uint32_t)r[0] << 16 | r[1];
	}
}

static void put32(enum hc_word_order order, uint32_t v, uint16_t *r)
{
	uint16_t hi = (uint16_t)(v >> 16), lo = (uint16_t)v;

	switch (order) {
	case HC_ORDER_CDAB:
		r[0] = lo;
		r[1] = hi;
		break;
	case HC_ORDER_BADC:
		r[0] = swab16(hi);
		r[1] = swab16(lo);
		break;
	case HC_ORDER_DCBA:
		r[0] = swab16(lo);
		r[1] = swab16(hi);
		break;
	case HC_ORDER_ABCD:
	default:
		r[0] = hi;
		r[1] = lo;
		break;
	}
}

double hc_sensor_raw(const struct hc_sensor_format *fmt, const uint16_t *regs)
{
	uint32_t u;
	float f;

	switch (fmt->type) {
	case HC_REG_INT16:
		return (double)(int16_t)regs[0];
	case HC_REG_UINT16:
		return (double)regs[0];
	case HC_REG_INT32:
		return (double)(int32_t)get32(fmt->order, regs);
	case HC_REG_UINT32:
		return (double)get32(fmt->order, regs);
	case HC_REG_FLOAT32:
		u = get32(fmt->order, regs);
		memcpy(&f, &u, sizeof(f));
		return (double)f;
	}
	return NAN;
}

int hc_sensor_raw_encode(const struct hc_sensor_format *fmt, double raw, uint16_t *regs)
{
	static const double lo[] = {INT16_MIN, 0, INT32_MIN, 0};
	static const double hi[] = {INT16_MAX, UINT16_MAX, INT32_MAX, UINT32_MAX};
	double r;
	uint32_t u;
	float f;

	if (fmt->type == HC_REG_FLOAT32) {
		if (isfinite(raw) && fabs(raw) > FLT_MAX)
			return -ERANGE;
		f = (float)raw;
		memcpy(&u, &f, sizeof(u));
		put32(fmt->order, u, regs);
		return 0;
	}
	if ((unsigned)fmt->type > HC_REG_UINT32)
		return -EINVAL;
	if (isnan(raw))
		return -EDOM;
	r = nearbyint(raw);
	if (r < lo[fmt->type] || r > hi[fmt->type])
		return -ERANGE;
	switch (fmt->type) {
	case HC_REG_INT16:
		regs[0] = (uint16_t)(int16_t)r;
		break;
	case HC_REG_UINT16:
		regs[0] = (uint16_t)r;
		break;
	case HC_REG_INT32:
		put32(fmt->order, (uint32_t)(int32_t)r, regs);
		break;
	default:
		put32(fmt->order, (uint32_t)r, regs);
		break;
	}
	return 0;
}

int hc_sensor_encode(const struct hc_sensor_format *fmt, double m, uint16_t *regs)
{
	if (fmt->scale == 0)
		return -EINVAL;
	return hc_sensor_raw_encode(fmt, (m - fmt->offset) / fmt->scale, regs);
}

int hc_sensor_decode(const struct hc_sensor_cfg *s, const uint16_t *regs,
		     struct hc_sensor_reading *out)
{
	out->raw = hc_sensor_raw(&s->fmt, regs);
	out->device_m = out->raw * s->fmt.scale;
	out->m = out->device_m + s->fmt.offset;
	out->axis_m = s->direction * out->m;
	if (!isfinite(out->m))
		return -EDOM;
	if (out->device_m < s->stroke_min - STROKE_EPS ||
	    out->device_m > s->stroke_min + s->stroke + STROKE_EPS)
		return -ERANGE;
	return 0;
}

int hc_sensor_stats(const double *m, int n, int direction, double spread_limit,
		    struct hc_sensor_sample *out)
{
	double sum = 0, ss = 0;
	int i;

	memset(out, 0, sizeof(*out));
	if (n < 1)
		return -EINVAL;
	out->n = n;
	out->min = out->max = m[0];
	for (i = 0; i < n; i++) {
		sum += m[i];
		if (m[i] < out->min)
			out->min = m[i];
		if (m[i] > out->max)
			out->max = m[i];
	}
	out->mean = sum / n;
	for (i = 0; i < n; i++)
		ss += (m[i] - out->mean) * (m[i] - out->mean);
	out->stddev = n > 1 ? sqrt(ss / (n - 1)) : 0;
	out->spread = out->max - out->min;
	out->axis_m = direction * out->mean;
	if (spread_limit > 0 && out->spread > spread_limit)
		return -ERANGE;
	return 0;
}

const char *hc_reg_type_name(enum hc_reg_type type)
{
	static const char *const names[] = {"int16", "uint16", "int32", "uint32", "float32"};
	return (unsigned)type <= HC_REG_FLOAT32 ? names[type] : "?";
}

const char *hc_reg_kind_name(enum hc_reg_kind kind)
{
	return kind == HC_REG_HOLDING ? "holding" : kind == HC_REG_INPUT ? "input" : "?";
}

const char *hc_word_order_name(enum hc_word_order order)
{
	static const char *const names[] = {"ABCD", "CDAB", "BADC", "DCBA"};
	return (unsigned)order <= HC_ORDER_DCBA ? names[order] : "?";
}
