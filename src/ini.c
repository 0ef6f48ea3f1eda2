/* The INI layer under every config module: inih parses; this keeps the line of every section
 * and key, refuses what inih would let through (duplicates, over-long lines, NUL bytes), and
 * applies the modules' key tables with their types and ranges. */
#include <headcal/hc_ini.h>

#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct ini_entry {
	int sec;
	int line;
	int used;
	char *key;
	char *value;
};

struct ini_section {
	char *name;
	int line;
	int claimed;
};

struct hc_ini {
	char *name;
	struct ini_section *secs;
	int nsecs, capsecs;
	struct ini_entry *ents;
	int nents, capents;
};

/* Line-counting reader over an in-memory buffer: inih calls it once per line, so the count is
 * the line inih is working on, and it lets us refuse lines inih would silently split. */
struct reader {
	const char *p, *end;
	int line;
	int bad_line; /* first line that is too long or holds a NUL byte */
	const char *bad_why;
};

static char *reader_next(char *str, int num, void *stream)
{
	struct reader *r = stream;
	const char *nl;
	size_t len;

	if (r->p >= r->end)
		return NULL;
	nl = memchr(r->p, '\n', (size_t)(r->end - r->p));
	len = nl ? (size_t)(nl - r->p) + 1 : (size_t)(r->end - r->p);
	r->line++;
	if (memchr(r->p, '\0', len) && !r->bad_line) {
		r->bad_line = r->line;
		r->bad_why = "contains a NUL byte (is this a text file?)";
	}
	if (len >= (size_t)num) {
		if (!r->bad_line) {
			r->bad_line = r->line;
			r->bad_why = "is too long";
		}
		len = (size_t)num - 1;
	}
	memcpy(str, r->p, len);
	str[len] = '\0';
	r->p = nl ? nl + 1 : r->end;
	return str;
}

struct parse_ctx {
	struct hc_ini *ini;
	struct reader *rd;
	struct hc_error *err;
	int cur_sec;
	int failed;
};

static int add_section(struct hc_ini *ini, const char *name, int line)
{
	if (ini->nsecs == ini->capsecs) {
		int cap = ini->capsecs ? 2 * ini->capsecs : 16;
		void *p = realloc(ini->secs, (size_t)cap * sizeof(*ini->secs));
		if (!p)
			return -ENOMEM;
		ini->secs = p;
		ini->capsecs = cap;
	}
	ini->secs[ini->nsecs].name = strdup(name);
	if (!ini->secs[ini->nsecs].name)
		return -ENOMEM;
	ini->secs[ini->nsecs].line = line;
	ini->secs[ini->nsecs].claimed = 0;
	return ini->nsecs++;
}

static const char *trimmed(const char *s, char *buf, size_t len)
{
	size_t n;

	while (isspace((unsigned char)*s))
		s++;
	n = strlen(s);
	while (n && isspace((unsigned char)s[n - 1]))
		n--;
	if (n >= len)
		n = len - 1;
	memcpy(buf, s, n);
	buf[n] = '\0';
	return buf;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
	struct parse_ctx *c = user;
	struct hc_ini *ini = c->ini;
	int line = c->rd->line;
	char buf[256];
	int i;

	if (c->failed)
		return 1;
	if (!section[0]) {
		hc_error_set(c->err, -EINVAL, "%s:%d: key '%s' outside a [section]", ini->name,
			     line, name);
		c->failed = 1;
		return 1;
	}
	if (c->cur_sec < 0 ||
	    strcmp(ini->secs[c->cur_sec].name, trimmed(section, buf, sizeof(buf)))) {
		/* Every header was registered by scan_headers(); a name that does not match one
		 * (inih cuts long names) becomes a section of its own and is refused later. */
		const char *name = trimmed(section, buf, sizeof(buf));
		c->cur_sec = hc_ini_find_section(ini, name);
		if (c->cur_sec < 0)
			c->cur_sec = add_section(ini, name, line);
		if (c->cur_sec < 0) {
			hc_error_set(c->err, -ENOMEM, "%s: out of memory", ini->name);
			c->failed = 1;
			return 1;
		}
	}
	for (i = 0; i < ini->nents; i++) {
		if (ini->ents[i].sec == c->cur_sec && !strcmp(ini->ents[i].key, name)) {
			hc_error_set(
			    c->err, -EINVAL,
			    "%s:%d: [%s] key '%s' given twice (first at line %d; an indented "
			    "line continues the previous value)",
			    ini->name, line, section, name, ini->ents[i].line);
			c->failed = 1;
			return 1;
		}
	}
	if (ini->nents == ini->capents) {
		int cap = ini->capents ? 2 * ini->capents : 64;
		void *p = realloc(ini->ents, (size_t)cap * sizeof(*ini->ents));
		if (!p) {
			hc_error_set(c->err, -ENOMEM, "%s: out of memory", ini->name);
			c->failed = 1;
			return 1;
		}
		ini->ents = p;
		ini->capents = cap;
	}
	ini->ents[ini->nents].sec = c->cur_sec;
	ini->ents[ini->nents].line = line;
	ini->ents[ini->nents].used = 0;
	ini->ents[ini->nents].key = strdup(name);
	ini->ents[ini->nents].value = strdup(value);
	if (!ini->ents[ini->nents].key || !ini->ents[ini->nents].value) {
		free(ini->ents[ini->nents].key);
		free(ini->ents[ini->nents].value);
		hc_error_set(c->err, -ENOMEM, "%s: out of memory", ini->name);
		c->failed = 1;
		return 1;
	}
	ini->nents++;
	return 1;
}

/* Section headers are found in a raw pass so that every section (even one without keys) has
 * the line of its header, and a section given twice is refused. */
static int scan_headers(struct hc_ini *ini, const char *text, size_t len, struct hc_error *err)
{
	const char *p = text, *end = text + len;
	int line = 0;

	while (p < end) {
		const char *nl = memchr(p, '\n', (size_t)(end - p));
		const char *e = nl ? nl : end;
		const char *s = p;

		line++;
		while (s < e && (*s == ' ' || *s == '\t' || *s == '\r'))
			s++;
		if (line == 1 && e - s >= 3 && !memcmp(s, "\xEF\xBB\xBF", 3))
			s += 3;
		if (s < e && *s == '[') {
			const char *close = memchr(s, ']', (size_t)(e - s));
			char name[256];
			size_t n;
			const char *a, *b;
			int i;

			if (!close)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: section header without ']'", ini->name,
						    line);
			a = s + 1;
			b = close;
			while (a < b && isspace((unsigned char)*a))
				a++;
			while (b > a && isspace((unsigned char)b[-1]))
				b--;
			n = (size_t)(b - a);
			if (n == 0)
				return hc_error_set(err, -EINVAL, "%s:%d: empty section name [ ]",
						    ini->name, line);
			if (n >= sizeof(name))
				return hc_error_set(err, -EINVAL, "%s:%d: section name is too long",
						    ini->name, line);
			memcpy(name, a, n);
			name[n] = '\0';
			for (i = 0; i < ini->nsecs; i++)
				if (!strcmp(ini->secs[i].name, name))
					return hc_error_set(
					    err, -EINVAL,
					    "%s:%d: section [%s] given twice (first at "
					    "line %d)",
					    ini->name, line, name, ini->secs[i].line);
			if (add_section(ini, name, line) < 0)
				return hc_error_set(err, -ENOMEM, "%s: out of memory", ini->name);
		}
		p = nl ? nl + 1 : end;
	}
	return 0;
}

struct hc_ini *hc_ini_parse(const char *name, const char *text, size_t len, struct hc_error *err)
{
	struct hc_ini *ini = calloc(1, sizeof(*ini));
	struct reader rd = {.p = text, .end = text + len};
	struct parse_ctx ctx = {.ini = ini, .rd = &rd, .err = err, .cur_sec = -1};
	int rc;

	if (!ini || !(ini->name = strdup(name ? name : "<config>"))) {
		hc_error_set(err, -ENOMEM, "out of memory");
		goto fail;
	}
	if (len > HC_INI_MAX_BYTES) {
		hc_error_set(err, -EFBIG, "%s: config is larger than %d bytes", ini->name,
			     HC_INI_MAX_BYTES);
		goto fail;
	}
	if (scan_headers(ini, text, len, err) < 0)
		goto fail;
	rc = ini_parse_stream(reader_next, &rd, handler, &ctx);
	if (rd.bad_line) {
		hc_error_set(err, -EINVAL, "%s:%d: line %s", ini->name, rd.bad_line, rd.bad_why);
		goto fail;
	}
	if (ctx.failed)
		goto fail;
	if (rc > 0) {
		hc_error_set(err, -EINVAL,
			     "%s:%d: syntax error: expected '[section]' or 'key = value'",
			     ini->name, rc);
		goto fail;
	}
	if (rc < 0) {
		hc_error_set(err, -ENOMEM, "%s: parser failed", ini->name);
		goto fail;
	}
	return ini;
fail:
	hc_ini_destroy(ini);
	return NULL;
}

struct hc_ini *hc_ini_load(const char *path, struct hc_error *err)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	size_t len = 0, cap = 0;
	struct hc_ini *ini;

	if (!f) {
		hc_error_set(err, -errno, "%s: cannot open: %s", path, strerror(errno));
		return NULL;
	}
	for (;;) {
		size_t n;
		if (len == cap) {
			char *p;
			if (cap > HC_INI_MAX_BYTES) {
				fclose(f);
				free(buf);
				hc_error_set(err, -EFBIG, "%s: config is larger than %d bytes",
					     path, HC_INI_MAX_BYTES);
				return NULL;
			}
			cap = cap ? 2 * cap : 8192;
			p = realloc(buf, cap + 1);
			if (!p) {
				fclose(f);
				free(buf);
				hc_error_set(err, -ENOMEM, "%s: out of memory", path);
				return NULL;
			}
			buf = p;
		}
		n = fread(buf + len, 1, cap - len, f);
		len += n;
		if (n == 0)
			break;
	}
	if (ferror(f)) {
		int e = errno;
		fclose(f);
		free(buf);
		hc_error_set(err, -e, "%s: read error: %s", path, strerror(e));
		return NULL;
	}
	fclose(f);
	ini = hc_ini_parse(path, buf ? buf : "", len, err);
	free(buf);
	return ini;
}

void hc_ini_destroy(struct hc_ini *ini)
{
	int i;

	if (!ini)
		return;
	for (i = 0; i < ini->nsecs; i++)
		free(ini->secs[i].name);
	for (i = 0; i < ini->nents; i++) {
		free(ini->ents[i].key);
		free(ini->ents[i].value);
	}
	free(ini->secs);
	free(ini->ents);
	free(ini->name);
	free(ini);
}

const char *hc_ini_name(const struct hc_ini *ini)
{
	return ini->name;
}

int hc_ini_section_count(const struct hc_ini *ini)
{
	return ini->nsecs;
}

const char *hc_ini_section_name(const struct hc_ini *ini, int sec)
{
	return sec >= 0 && sec < ini->nsecs ? ini->secs[sec].name : NULL;
}

int hc_ini_section_line(const struct hc_ini *ini, int sec)
{
	return sec >= 0 && sec < ini->nsecs ? ini->secs[sec].line : 0;
}

int hc_ini_find_section(const struct hc_ini *ini, const char *name)
{
	int i;

	for (i = 0; i < ini->nsecs; i++)
		if (!strcmp(ini->secs[i].name, name))
			return i;
	return -1;
}

void hc_ini_claim_section(struct hc_ini *ini, int sec)
{
	if (sec >= 0 && sec < ini->nsecs)
		ini->secs[sec].claimed = 1;
}

const char *hc_ini_get(struct hc_ini *ini, int sec, const char *key, int *line)
{
	int i;

	if (sec < 0)
		return NULL;
	for (i = 0; i < ini->nents; i++) {
		if (ini->ents[i].sec == sec && !strcmp(ini->ents[i].key, key)) {
			ini->ents[i].used = 1;
			if (line)
				*line = ini->ents[i].line;
			return ini->ents[i].value;
		}
	}
	return NULL;
}

int hc_ini_check_all_used(const struct hc_ini *ini, struct hc_error *err)
{
	int i;

	for (i = 0; i < ini->nsecs; i++)
		if (!ini->secs[i].claimed)
			return hc_error_set(err, -EINVAL, "%s:%d: unknown section [%s]", ini->name,
					    ini->secs[i].line, ini->secs[i].name);
	for (i = 0; i < ini->nents; i++)
		if (!ini->ents[i].used)
			return hc_error_set(err, -EINVAL, "%s:%d: [%s] unknown key '%s'", ini->name,
					    ini->ents[i].line, ini->secs[ini->ents[i].sec].name,
					    ini->ents[i].key);
	return 0;
}

int hc_parse_double(const char *s, double *out)
{
	char *end;
	double v;

	if (!s || !*s)
		return -EINVAL;
	errno = 0;
	v = strtod(s, &end);
	if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v))
		return -EINVAL;
	*out = v;
	return 0;
}

int hc_parse_long(const char *s, long *out)
{
	const char *digits;
	char *end;
	long v;
	int base;

	if (!s || !*s)
		return -EINVAL;
	/* decimal, or hexadecimal with 0x (CAN ids); never octal: "0502" is 502, not 322 */
	digits = s + (*s == '-' || *s == '+');
	base = digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X') ? 16 : 10;

	errno = 0;
	v = strtol(s, &end, base);
	if (end == s || *end != '\0' || errno == ERANGE)
		return -EINVAL;
	*out = v;
	return 0;
}

static int parse_bool(const char *s, int *out)
{
	static const char *const yes[] = {"1", "yes", "true", "on"};
	static const char *const no[] = {"0", "no", "false", "off"};
	size_t i;

	for (i = 0; i < 4; i++) {
		if (!strcasecmp(s, yes[i])) {
			*out = 1;
			return 0;
		}
		if (!strcasecmp(s, no[i])) {
			*out = 0;
			return 0;
		}
	}
	return -EINVAL;
}

static void choices_list(const char *const *choices, char *buf, size_t len)
{
	size_t used = 0;
	int i;

	buf[0] = '\0';
	for (i = 0; choices[i]; i++) {
		int n = snprintf(buf + used, len - used, "%s%s", i ? "|" : "", choices[i]);
		if (n < 0 || (size_t)n >= len - used)
			break;
		used += (size_t)n;
	}
}

int hc_cfg_apply(struct hc_ini *ini, int sec, const char *secname, const struct hc_cfg_key *keys,
		 size_t nkeys, void *target, struct hc_error *err)
{
	const char *file = hc_ini_name(ini);
	int secline = hc_ini_section_line(ini, sec);
	size_t k;

	if (sec >= 0)
		hc_ini_claim_section(ini, sec);
	for (k = 0; k < nkeys; k++) {
		const struct hc_cfg_key *d = &keys[k];
		char *dst = (char *)target + d->offset;
		double scale = d->scale != 0 ? d->scale : 1.0;
		int line = 0;
		const char *v = hc_ini_get(ini, sec, d->name, &line);

		if (!v) {
			if (d->required) {
				if (sec >= 0)
					return hc_error_set(
					    err, -EINVAL,
					    "%s:%d: [%s] missing required key '%s' (%s)", file,
					    secline, secname, d->name, d->help ? d->help : "");
				return hc_error_set(
				    err, -EINVAL, "%s: missing section [%s] with required key '%s'",
				    file, secname, d->name);
			}
			switch (d->type) {
			case HC_CFG_DOUBLE:
				*(double *)dst = d->def * scale;
				break;
			case HC_CFG_INT:
			case HC_CFG_ENUM:
			case HC_CFG_BOOL:
				*(int *)dst = (int)d->def;
				break;
			case HC_CFG_STRING:
				snprintf(dst, d->size, "%s", d->def_str ? d->def_str : "");
				break;
			}
			continue;
		}
		if (d->present_offset >= 0)
			*(int *)((char *)target + d->present_offset) = 1;
		switch (d->type) {
		case HC_CFG_DOUBLE: {
			double x;
			if (hc_parse_double(v, &x) < 0)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] %s: '%s' is not a finite number",
						    file, line, secname, d->name, v);
			if (x < d->min || x > d->max)
				return hc_error_set(
				    err, -ERANGE, "%s:%d: [%s] %s = %g is out of range [%g, %g]",
				    file, line, secname, d->name, x, d->min, d->max);
			*(double *)dst = x * scale;
			break;
		}
		case HC_CFG_INT: {
			long x;
			if (hc_parse_long(v, &x) < 0)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] %s: '%s' is not an integer", file,
						    line, secname, d->name, v);
			if ((double)x < d->min || (double)x > d->max)
				return hc_error_set(
				    err, -ERANGE, "%s:%d: [%s] %s = %ld is out of range [%g, %g]",
				    file, line, secname, d->name, x, d->min, d->max);
			*(int *)dst = (int)x;
			break;
		}
		case HC_CFG_STRING:
			if (!*v && d->required)
				return hc_error_set(err, -EINVAL, "%s:%d: [%s] %s is empty", file,
						    line, secname, d->name);
			if (strlen(v) >= d->size)
				return hc_error_set(err, -ERANGE,
						    "%s:%d: [%s] %s is longer than %zu characters",
						    file, line, secname, d->name, d->size - 1);
			memcpy(dst, v, strlen(v) + 1);
			break;
		case HC_CFG_ENUM: {
			int i;
			for (i = 0; d->choices[i]; i++)
				if (!strcmp(v, d->choices[i]))
					break;
			if (!d->choices[i]) {
				char list[256];
				choices_list(d->choices, list, sizeof(list));
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] %s: '%s' is not one of %s", file,
						    line, secname, d->name, v, list);
			}
			*(int *)dst = i;
			break;
		}
		case HC_CFG_BOOL:
			if (parse_bool(v, (int *)dst) < 0)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] %s: '%s' is not yes or no", file,
						    line, secname, d->name, v);
			break;
		}
	}
	return 0;
}

void hc_cfg_print(FILE *out, const char *secname, const struct hc_cfg_key *keys, size_t nkeys,
		  const void *target)
{
	size_t k;

	fprintf(out, "[%s]\n", secname);
	for (k = 0; k < nkeys; k++) {
		const struct hc_cfg_key *d = &keys[k];
		const char *src = (const char *)target + d->offset;
		double scale = d->scale != 0 ? d->scale : 1.0;

		switch (d->type) {
		case HC_CFG_DOUBLE:
			fprintf(out, "%s = %.10g\n", d->name, *(const double *)src / scale);
			break;
		case HC_CFG_INT:
			fprintf(out, "%s = %d\n", d->name, *(const int *)src);
			break;
		case HC_CFG_BOOL:
			fprintf(out, "%s = %s\n", d->name, *(const int *)src ? "yes" : "no");
			break;
		case HC_CFG_ENUM:
			fprintf(out, "%s = %s\n", d->name, d->choices[*(const int *)src]);
			break;
		case HC_CFG_STRING:
			fprintf(out, "%s = %s\n", d->name, src);
			break;
		}
	}
	fprintf(out, "\n");
}
