/* libFuzzer: the INI layer (hc_ini_parse) and the typed table access (hc_cfg_apply) on every
 * section of whatever parsed, then the unknown-key check; plus the strict number parsers.
 * Properties checked: an error always names the input (name:line or name:), a parsed
 * document's sections have lines inside the input. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_ini.h>

struct all_types {
	double d, scaled;
	int i, e, b;
	char s[16];
	int has_d;
};

static const char *const choices[] = {"alpha", "beta", "gamma", NULL};

static const struct hc_cfg_key keys[] = {
    {.name = "d",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct all_types, d),
     .min = -1e3,
     .max = 1e3,
     .present_offset = offsetof(struct all_types, has_d)},
    {.name = "deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct all_types, scaled),
     .min = -360,
     .max = 360,
     .scale = 0.017453292519943295,
     .present_offset = -1},
    {.name = "i",
     .type = HC_CFG_INT,
     .offset = offsetof(struct all_types, i),
     .min = -5,
     .max = 70000,
     .present_offset = -1},
    {.name = "e",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct all_types, e),
     .choices = choices,
     .present_offset = -1},
    {.name = "b",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct all_types, b),
     .present_offset = -1},
    {.name = "s",
     .type = HC_CFG_STRING,
     .offset = offsetof(struct all_types, s),
     .size = sizeof(((struct all_types *)0)->s),
     .def_str = "x",
     .present_offset = -1},
    {.name = "req",
     .type = HC_CFG_STRING,
     .offset = offsetof(struct all_types, s),
     .size = sizeof(((struct all_types *)0)->s),
     .required = 0,
     .present_offset = -1},
};

static void check_error(const struct hc_error *err)
{
	if (err->code >= 0 || strncmp(err->msg, "f.conf", 6) != 0) {
		fprintf(stderr, "error without its file: code %d '%s'\n", err->code, err->msg);
		abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct hc_error err = {0};
	struct hc_ini *ini = hc_ini_parse("f.conf", (const char *)data, size, &err);
	int i, n;

	/* the number parsers take NUL-terminated strings: feed them a copy */
	if (size < 64) {
		char s[64];
		double d;
		long l;
		memcpy(s, data, size);
		s[size] = '\0';
		if (hc_parse_double(s, &d) == 0 && d != d)
			abort(); /* NaN must be refused */
		(void)hc_parse_long(s, &l);
	}
	if (!ini) {
		check_error(&err);
		return 0;
	}
	n = hc_ini_section_count(ini);
	for (i = 0; i < n; i++) {
		struct all_types t;
		struct hc_error e2 = {0};
		int line = hc_ini_section_line(ini, i);

		if (line < 1 || (size_t)line > size + 1)
			abort();
		memset(&t, 0, sizeof(t));
		if (hc_cfg_apply(ini, i, hc_ini_section_name(ini, i), keys,
				 sizeof(keys) / sizeof(keys[0]), &t, &e2) < 0)
			check_error(&e2);
		else if (t.s[sizeof(t.s) - 1] != '\0' || t.e < 0 || t.e > 2 ||
			 (t.b != 0 && t.b != 1))
			abort();
	}
	hc_error_clear(&err);
	if (hc_ini_check_all_used(ini, &err) < 0)
		check_error(&err);
	hc_ini_destroy(ini);
	return 0;
}
