/* The config file: an INI document parsed by inih that keeps the line of every section and key,
 * and table-driven typed access with range checks. Each module describes its keys in a table
 * (struct hc_cfg_key) and copies its values at create time; when every module has taken its
 * part, hc_ini_check_all_used() turns whatever nobody claimed into "unknown key" errors.
 * Every error names file:line. All functions here are init only. */
#ifndef HC_INI_H
#define HC_INI_H

#include <stddef.h>
#include <stdio.h>

#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_INI_MAX_BYTES (1 << 20) /* a config larger than this is refused */

struct hc_ini;

/* Parse a file. NULL on error (err says file:line). */
struct hc_ini *hc_ini_load(const char *path, struct hc_error *err);
/* Parse text held in memory; name is used in error messages. */
struct hc_ini *hc_ini_parse(const char *name, const char *text, size_t len, struct hc_error *err);
/* Accepts NULL. */
void hc_ini_destroy(struct hc_ini *ini);

const char *hc_ini_name(const struct hc_ini *ini);
int hc_ini_section_count(const struct hc_ini *ini);
const char *hc_ini_section_name(const struct hc_ini *ini, int sec);
int hc_ini_section_line(const struct hc_ini *ini, int sec);
/* Index of the section with exactly this name, or -1. */
int hc_ini_find_section(const struct hc_ini *ini, const char *name);
/* Mark a section as belonging to some module (unclaimed sections are errors). */
void hc_ini_claim_section(struct hc_ini *ini, int sec);
/* Raw value of key in section sec (marks it used), or NULL; *line gets its line when non-NULL. */
const char *hc_ini_get(struct hc_ini *ini, int sec, const char *key, int *line);
/* 0, or -EINVAL naming the first unclaimed section or unused key. */
int hc_ini_check_all_used(const struct hc_ini *ini, struct hc_error *err);

enum hc_cfg_type {
	HC_CFG_DOUBLE, /* stored as double, multiplied by scale (e.g. deg -> rad) */
	HC_CFG_INT,    /* stored as int */
	HC_CFG_STRING, /* stored as char[size] */
	HC_CFG_ENUM,   /* one of choices[], stored as int index */
	HC_CFG_BOOL,   /* yes/no/true/false/on/off/1/0, stored as int */
};

/* One key of a section: the config is a table (name, type, default, min, max, help). */
struct hc_cfg_key {
	const char *name;
	enum hc_cfg_type type;
	size_t offset;		    /* where the value goes in the target struct */
	size_t size;		    /* HC_CFG_STRING: buffer size */
	double def;		    /* default for numbers, bools and enums (index) */
	const char *def_str;	    /* default for strings */
	double min, max;	    /* inclusive range in the user's units */
	double scale;		    /* user units -> stored units; 0 means 1 */
	const char *const *choices; /* HC_CFG_ENUM: NULL-terminated */
	int required;		    /* a missing required key is an error */
	long present_offset;	    /* offset of an int set to 1 when the key is given, or -1 */
	const char *help;
};

/* Fill target from section sec (-1: the section is absent, defaults only). Keys not in the
 * table are left for hc_ini_check_all_used(). Returns 0 or -EINVAL with err set. */
int hc_cfg_apply(struct hc_ini *ini, int sec, const char *secname, const struct hc_cfg_key *keys,
		 size_t nkeys, void *target, struct hc_error *err);

/* Print the effective values of a table as "key = value" lines, in user units. */
void hc_cfg_print(FILE *out, const char *secname, const struct hc_cfg_key *keys, size_t nkeys,
		  const void *target);

/* Strict number parsing used by the tables: the whole string, finite. 0 or -EINVAL. */
int hc_parse_double(const char *s, double *out);
int hc_parse_long(const char *s, long *out);

#ifdef __cplusplus
}
#endif
#endif
