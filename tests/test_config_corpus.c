/* The broken-config corpus: every key of every example config (the examples/ *.conf
 * files) and of tests/config-corpus/full.conf broken in turn (bad number, out of range, wrong word,
 * empty, removed, duplicated, renamed), the files truncated at every line and every byte,
 * bytes flipped at random, binary junk, huge values, very long lines, odd and many sections,
 * and the hand-written files of tests/config-corpus/ (each says what it expects on its first
 * line). Every refused config must name the file and line ("NAME:LINE: ..."); the only
 * messages without a line are for a file with no line to blame (an absent required section,
 * a file over the size limit). Nothing may crash: Check's fork mode would report it.
 *
 * The whole path runs, as headcald --check-config runs it: hc_config_parse (memory) and
 * hc_config_load (the corpus files). */
#include <check.h>
#include "harness_suite.h"
#include <dirent.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <headcal/hc_config.h>
#include <headcal/hc_ini.h>

#define MAX_LINES 512
#define MAX_BASES 16

struct base {
	char name[64];
	int n;
	char *line[MAX_LINES];
};

static struct base bases[MAX_BASES];
static int n_bases;
static struct hc_config cfg; /* large: not on the stack */
static long n_parses, n_refused;

static const char *srcdir(void)
{
	const char *d = getenv("HEADCAL_SOURCE_DIR");
	return d ? d : HEADCAL_SOURCE_DIR;
}

static char *read_file(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf;
	long n;

	ck_assert_msg(f != NULL, "%s: %s", path, strerror(errno));
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	fseek(f, 0, SEEK_SET);
	buf = malloc((size_t)n + 1);
	ck_assert_int_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
	buf[n] = '\0';
	fclose(f);
	*len = (size_t)n;
	return buf;
}

static void add_base(const char *path, const char *name)
{
	size_t len;
	char *text = read_file(path, &len), *p = text;
	struct base *b = &bases[n_bases++];

	ck_assert_int_le(n_bases, MAX_BASES);
	snprintf(b->name, sizeof(b->name), "%s", name);
	while (*p) {
		char *nl = strchr(p, '\n');
		size_t n = nl ? (size_t)(nl - p) : strlen(p);
		ck_assert_int_lt(b->n, MAX_LINES);
		b->line[b->n] = strndup(p, n);
		b->n++;
		p += n + (nl ? 1 : 0);
	}
	free(text);
}

static void load_bases(void)
{
	char path[8192];
	DIR *d;
	struct dirent *e;
	char *names[MAX_BASES];
	int n = 0, i;

	if (n_bases)
		return;
	snprintf(path, sizeof(path), "%s/examples", srcdir());
	d = opendir(path);
	ck_assert_msg(d != NULL, "%s: %s", path, strerror(errno));
	while ((e = readdir(d))) {
		size_t l = strlen(e->d_name);
		if (l > 5 && !strcmp(e->d_name + l - 5, ".conf") && n < MAX_BASES - 1)
			names[n++] = strdup(e->d_name);
	}
	closedir(d);
	/* a subdirectory with its own headcald.conf: a whole daemon config (examples/sim/) */
	d = opendir(path);
	while ((e = readdir(d))) {
		char sub[8192 + 512];
		if (e->d_name[0] == '.' || n >= MAX_BASES - 1)
			continue;
		snprintf(sub, sizeof(sub), "%s/%s/headcald.conf", path, e->d_name);
		if (access(sub, R_OK) == 0) {
			names[n] = malloc(strlen(e->d_name) + 16);
			sprintf(names[n++], "%s/headcald.conf", e->d_name);
		}
	}
	closedir(d);
	ck_assert_int_gt(n, 0);
	for (i = 0; i < n; i++) {
		snprintf(path, sizeof(path), "%s/examples/%s", srcdir(), names[i]);
		add_base(path, names[i]);
		free(names[i]);
	}
	snprintf(path, sizeof(path), "%s/tests/config-corpus/full.conf", srcdir());
	add_base(path, "full.conf");
}

/* Join a base's lines, with line `at` replaced by repl (NULL: removed), or with extra
 * inserted after it (repl == the line itself). */
static char *join(const struct base *b, int at, const char *repl, const char *extra, size_t *len)
{
	size_t cap = 1, used = 0;
	char *out;
	int i;

	for (i = 0; i < b->n; i++)
		cap += strlen(b->line[i]) + 1;
	cap += (repl ? strlen(repl) : 0) + (extra ? strlen(extra) + 1 : 0) + 1;
	out = malloc(cap);
	for (i = 0; i < b->n; i++) {
		const char *l = i == at ? repl : b->line[i];
		if (l) {
			used += (size_t)sprintf(out + used, "%s\n", l);
		}
		if (i == at && extra)
			used += (size_t)sprintf(out + used, "%s\n", extra);
	}
	out[used] = '\0';
	*len = used;
	return out;
}

static int parse(const char *name, const char *text, size_t len, struct hc_error *err)
{
	hc_error_clear(err);
	n_parses++;
	return hc_config_parse(name, text, len, &cfg, err);
}

/* The line a message names ("NAME:LINE: ..."), 0 for a message that names the file only,
 * -1 for one that does not start with the file's name. */
static int msg_line(const char *name, const char *msg)
{
	size_t n = strlen(name);
	char *end;
	long line;

	if (strncmp(msg, name, n) != 0 || msg[n] != ':')
		return -1;
	line = strtol(msg + n + 1, &end, 10);
	if (end == msg + n + 1 || *end != ':')
		return 0;
	return (int)line;
}

/* Messages allowed to name the file without a line: nothing in the file to point at. */
static int lineless_ok(const char *msg)
{
	return strstr(msg, ": missing section [") != NULL ||
	       strstr(msg, ": config is larger than") != NULL;
}

/* Refused: the message names name:LINE with 1 <= LINE <= max_line (and == want when want >
 * 0), or is one of the lineless kinds. Accepted: fine when may_accept. Returns 1 if refused. */
static int check(const char *name, const char *text, size_t len, int max_line, int want,
		 int may_accept, const char *what)
{
	struct hc_error err;
	int rc = parse(name, text, len, &err), line;

	if (rc == 0) {
		ck_assert_msg(may_accept, "%s: %s was accepted", name, what);
		return 0;
	}
	n_refused++;
	ck_assert_msg(rc == err.code && rc < 0, "%s: %s: rc %d but err.code %d", name, what, rc,
		      err.code);
	line = msg_line(name, err.msg);
	ck_assert_msg(line != -1, "%s: %s: message does not name the file: '%s'", name, what,
		      err.msg);
	if (line == 0) {
		ck_assert_msg(lineless_ok(err.msg), "%s: %s: message names no line: '%s'", name,
			      what, err.msg);
		return 1;
	}
	ck_assert_msg(line >= 1 && line <= max_line, "%s: %s: line %d outside 1..%d: '%s'", name,
		      what, line, max_line, err.msg);
	if (want > 0)
		ck_assert_msg(line == want, "%s: %s: names line %d, not %d: '%s'", name, what, line,
			      want, err.msg);
	return 1;
}

/* A "key = value" line: its key, value (without an inline comment) and section kind. */
struct kv {
	char key[64], value[256], kind[32];
};

static int key_line(const struct base *b, int i, struct kv *kv)
{
	const char *l = b->line[i], *eq, *s;
	int j;

	while (*l == ' ' || *l == '\t')
		l++;
	if (!*l || *l == ';' || *l == '#' || *l == '[' || !(eq = strchr(l, '=')))
		return 0;
	snprintf(kv->key, sizeof(kv->key), "%.*s", (int)(eq - l), l);
	kv->key[strcspn(kv->key, " \t")] = '\0';
	s = eq + 1;
	while (*s == ' ' || *s == '\t')
		s++;
	snprintf(kv->value, sizeof(kv->value), "%s", s);
	{
		char *c = strstr(kv->value, " ;");
		char *t = strstr(kv->value, "\t;");
		if (t && (!c || t < c))
			c = t;
		if (c)
			*c = '\0';
		c = kv->value + strlen(kv->value);
		while (c > kv->value && (c[-1] == ' ' || c[-1] == '\t'))
			*--c = '\0';
	}
	kv->kind[0] = '\0';
	for (j = i; j >= 0; j--) {
		const char *h = b->line[j];
		if (h[0] == '[') {
			snprintf(kv->kind, sizeof(kv->kind), "%s", h + 1);
			kv->kind[strcspn(kv->kind, " ]")] = '\0';
			break;
		}
	}
	return 1;
}

static int is_number(const char *v)
{
	double d;
	return hc_parse_double(v, &d) == 0;
}

/* Keys that take free text: any word is a valid value (some are checked further). */
static int free_text(const struct kv *kv)
{
	static const char *const t[] = {"robot.name",
					"modbus.host",
					"modbus.device",
					"can.interface",
					"can.bus",
					"lcm.url",
					"daemon.state_dir",
					"sim.truth_file",
					"motion.key_file",
					"daemon.operator_group",
					NULL};
	char k[128];
	int i;

	snprintf(k, sizeof(k), "%s.%s", kv->kind, kv->key);
	for (i = 0; t[i]; i++)
		if (!strcmp(k, t[i]))
			return 1;
	return 0;
}

static void with_value(const struct base *b, int i, const struct kv *kv, const char *v,
		       int may_accept, const char *what)
{
	char line[512], w[600];
	size_t len;
	char *text;

	snprintf(line, sizeof(line), "%s = %s", kv->key, v);
	text = join(b, i, line, NULL, &len);
	snprintf(w, sizeof(w), "line %d '%s' (%s)", i + 1, line, what);
	check(b->name, text, len, b->n, i + 1, may_accept, w);
	free(text);
}

START_TEST(bases_parse)
{
	struct hc_error err;
	size_t len;
	int i;

	load_bases();
	for (i = 0; i < n_bases; i++) {
		char *text = join(&bases[i], -1, NULL, NULL, &len);
		ck_assert_msg(parse(bases[i].name, text, len, &err) == 0, "%s", err.msg);
		free(text);
	}
}
END_TEST

START_TEST(each_number_broken)
{
	static const char *const bad[] = {"abc", "1.5.2", "nan",   "inf", "-inf", "1e999", "0x",
					  "",	 "1,5",	  "12abc", "- 1", "1 2",  "\"1\"", "0b101"};
	static const char *const range[] = {"1e300", "-1e300", "99999999999999999999999"};
	int b, i, k, tried = 0;

	load_bases();
	for (b = 0; b < n_bases; b++)
		for (i = 0; i < bases[b].n; i++) {
			struct kv kv;
			if (!key_line(&bases[b], i, &kv) || !is_number(kv.value))
				continue;
			for (k = 0; k < (int)(sizeof(bad) / sizeof(bad[0])); k++)
				with_value(&bases[b], i, &kv, bad[k], 0, "not a number");
			for (k = 0; k < (int)(sizeof(range) / sizeof(range[0])); k++)
				with_value(&bases[b], i, &kv, range[k], 0, "out of range");
			tried++;
		}
	ck_assert_int_gt(tried, 50);
}
END_TEST

START_TEST(each_word_broken)
{
	int b, i, tried = 0;

	load_bases();
	for (b = 0; b < n_bases; b++)
		for (i = 0; i < bases[b].n; i++) {
			struct kv kv;
			if (!key_line(&bases[b], i, &kv) || is_number(kv.value))
				continue;
			/* a word no enum, bool or reference knows; empty; control bytes */
			with_value(&bases[b], i, &kv, "no_such_choice", free_text(&kv),
				   "wrong word");
			with_value(&bases[b], i, &kv, "", free_text(&kv), "empty");
			with_value(&bases[b], i, &kv, "\x01\x7f\xff", free_text(&kv), "bytes");
			tried++;
		}
	ck_assert_int_gt(tried, 10);
}
END_TEST

START_TEST(each_key_removed_duplicated_renamed)
{
	int b, i, tried = 0;

	load_bases();
	for (b = 0; b < n_bases; b++)
		for (i = 0; i < bases[b].n; i++) {
			struct kv kv;
			char what[128], renamed[512];
			size_t len;
			char *text;

			if (!key_line(&bases[b], i, &kv))
				continue;
			/* removed: a required key is refused naming its section; others default */
			text = join(&bases[b], i, NULL, NULL, &len);
			snprintf(what, sizeof(what), "line %d (%s) removed", i + 1, kv.key);
			check(bases[b].name, text, len, bases[b].n, 0, 1, what);
			free(text);
			/* given twice: refused at the second */
			text = join(&bases[b], i, bases[b].line[i], bases[b].line[i], &len);
			snprintf(what, sizeof(what), "line %d (%s) given twice", i + 1, kv.key);
			check(bases[b].name, text, len, bases[b].n + 1, i + 2, 0, what);
			free(text);
			/* misspelt: an unknown key */
			snprintf(renamed, sizeof(renamed), "%sx = %s", kv.key, kv.value);
			text = join(&bases[b], i, renamed, NULL, &len);
			snprintf(what, sizeof(what), "line %d (%s) misspelt", i + 1, kv.key);
			check(bases[b].name, text, len, bases[b].n, 0, 0, what);
			free(text);
			tried++;
		}
	ck_assert_int_gt(tried, 60);
}
END_TEST

START_TEST(truncated_at_every_line_and_byte)
{
	int b, k;

	load_bases();
	for (b = 0; b < n_bases; b++) {
		size_t len, cut;
		char *text = join(&bases[b], -1, NULL, NULL, &len);
		size_t at = 0;

		/* at every line: a valid prefix is accepted, any other names a line in it */
		for (k = 0; k <= bases[b].n; k++) {
			check(bases[b].name, text, at, k > 0 ? k : 1, 0, 1, "truncated at a line");
			if (k < bases[b].n)
				at += strlen(bases[b].line[k]) + 1;
		}
		/* at every byte: the last line may be cut in the middle */
		for (cut = 0; cut <= len; cut++) {
			char *copy = malloc(cut + 1); /* exact size: ASan sees any overrun */
			int lines = 1;
			size_t j;
			memcpy(copy, text, cut);
			for (j = 0; j < cut; j++)
				lines += copy[j] == '\n';
			check(bases[b].name, copy, cut, lines, 0, 1, "truncated at a byte");
			free(copy);
		}
		free(text);
	}
}
END_TEST

static unsigned long long rng_state = 0x9e3779b97f4a7c15ull;

static unsigned rnd(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return (unsigned)(rng_state >> 11);
}

START_TEST(bytes_flipped_and_junk)
{
	static const char specials[] = "\0\n\r\t []=;#\\\"\x80\xff";
	int b, k, m;

	load_bases();
	for (b = 0; b < n_bases; b++) {
		size_t len;
		char *text = join(&bases[b], -1, NULL, NULL, &len);
		for (k = 0; k < 400; k++) {
			char *copy = malloc(len);
			int lines = 1;
			size_t j;
			memcpy(copy, text, len);
			for (m = 1 + (int)(rnd() % 3); m > 0; m--) {
				size_t at = rnd() % len;
				copy[at] = rnd() & 1 ? specials[rnd() % (sizeof(specials) - 1)]
						     : (char)rnd();
			}
			for (j = 0; j < len; j++)
				lines += copy[j] == '\n';
			check(bases[b].name, copy, len, lines, 0, 1, "bytes flipped");
			free(copy);
		}
		free(text);
	}
	/* junk: random bytes, random text lines */
	for (k = 0; k < 300; k++) {
		size_t len = 1 + rnd() % 3000, j;
		char *junk = malloc(len);
		int lines = 1;
		for (j = 0; j < len; j++) {
			junk[j] = k & 1 ? (char)rnd() : (char)(" \n=[]abc01.;"[rnd() % 12]);
			lines += junk[j] == '\n';
		}
		check("junk.conf", junk, len, lines, 0, 0, "junk");
		free(junk);
	}
}
END_TEST

START_TEST(huge_values_and_long_lines)
{
	struct hc_error err;
	size_t len;
	char *text, *big;
	int b, i;

	load_bases();
	b = n_bases - 1; /* full.conf */
	for (i = 0; i < bases[b].n; i++) {
		struct kv kv;
		if (!key_line(&bases[b], i, &kv))
			continue;
		/* a value of 150 digits: still one line, far out of every range (or too long for
		 * a string key's buffer) */
		with_value(
		    &bases[b], i, &kv,
		    "1000000000000000000000000000000000000000000000000000000000000000000000000"
		    "00000000000000000000000000000000000000000000000000000000000000000000000000"
		    "0000",
		    free_text(&kv), "huge value");
	}
	/* lines longer than the parser takes: refused at that line, whatever the line is */
	for (i = 0; i < 3; i++) {
		size_t n = i == 0 ? 300 : i == 1 ? 5000 : 200000;
		big = malloc(n + 16);
		memset(big, i == 2 ? ';' : 'x', n);
		big[n] = '\0';
		if (i == 0)
			memcpy(big, "name = ", 7);
		text = join(&bases[b], 4, big, NULL, &len);
		check(bases[b].name, text, len, bases[b].n, 5, 0, "a very long line");
		free(text);
		free(big);
	}
	/* a file over the size limit: refused before parsing, naming the file */
	len = HC_INI_MAX_BYTES + 10;
	big = malloc(len);
	memset(big, '\n', len);
	ck_assert_int_eq(parse("big.conf", big, len, &err), -EFBIG);
	ck_assert_msg(strstr(err.msg, "big.conf: config is larger than"), "%s", err.msg);
	free(big);
}
END_TEST

START_TEST(odd_sections)
{
	/* headers put in place of the first [joint ...] header; NULL-terminated groups: those
	 * that must be refused, then those that may also be accepted */
	static const char *const refused[] = {
	    "[]",
	    "[ ]",
	    "[joint q2",
	    "joint q2]",
	    "[[joint q2]]",
	    "[joint]",
	    "[joint ]",
	    "[joint q9]",
	    "[JOINT q2]",
	    "[joint q2 extra]",
	    "[encoder]",
	    "[encoder nothere]",
	    "[sensor]",
	    "[modbus]",
	    "[sensor a b]",
	    "[\xc3\xa9]",
	    "[joint\x01q2]",
	    "[aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	    "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	    "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa]",
	    "[robot]",
	    "[can]",
	    NULL};
	static const char *const maybe[] = {"[joint q2]]",
					    "[joint q2] trailing",
					    "[ joint q2 ]",
					    "[\tjoint q2\t]",
					    "[joint  q2]",
					    "[joint q2] ; c",
					    NULL};
	int b, i, k, at;

	load_bases();
	for (b = 0; b < n_bases; b++) {
		/* the section to replace: a SCARA's [joint q2] or a chain's [joint 2] */
		for (at = 0; at < bases[b].n; at++)
			if (!strncmp(bases[b].line[at], "[joint q2]", 10) ||
			    !strncmp(bases[b].line[at], "[joint 2]", 9))
				break;
		ck_assert_msg(at < bases[b].n, "%s has no [joint q2] or [joint 2]", bases[b].name);
		for (k = 0; refused[k]; k++) {
			size_t len;
			char *text = join(&bases[b], at, refused[k], NULL, &len);
			check(bases[b].name, text, len, bases[b].n, 0, 0, refused[k]);
			free(text);
		}
		for (k = 0; maybe[k]; k++) {
			size_t len;
			char *text = join(&bases[b], at, maybe[k], NULL, &len);
			check(bases[b].name, text, len, bases[b].n, 0, 1, maybe[k]);
			free(text);
		}
	}
	/* many sections, many keys, too many sensors: refused at the first that is wrong */
	{
		const struct base *f = &bases[n_bases - 1];
		size_t len, cap = 400000, used;
		char *text = join(f, -1, NULL, NULL, &len), *big = malloc(cap);
		memcpy(big, text, len);
		used = len;
		for (i = 0; i < 2000; i++)
			used += (size_t)snprintf(big + used, cap - used, "[s%d]\n", i);
		check(f->name, big, used, f->n + 2000, f->n + 1, 0, "2000 sections");
		used = len;
		used += (size_t)snprintf(big + used, cap - used, "[lcm]\n");
		memcpy(big, text, len); /* [lcm] given twice: at the new header */
		check(f->name, big, used, f->n + 1, f->n + 1, 0, "[lcm] twice");
		used = len - strlen("ttl = 0\n");
		for (i = 0; i < 20000; i++)
			used += (size_t)snprintf(big + used, cap - used, "k%d = %d\n", i, i);
		check(f->name, big, used, f->n + 20000, 0, 0, "20000 keys");
		used = len;
		for (i = 0; i < 20; i++)
			used += (size_t)snprintf(big + used, cap - used,
						 "[sensor extra%d]\nbus = gw1\naxis = x\n"
						 "stroke_m = 0.01\n",
						 i);
		check(f->name, big, used, f->n + 80, 0, 0, "20 more sensors");
		free(big);
		free(text);
	}
}
END_TEST

/* tests/config-corpus/NAME.conf: the first line is "# expect: ok" or "# expect: TEXT", TEXT
 * a part of the message (":LINE:" included, the path before it is the file's). */
START_TEST(checked_in_corpus)
{
	char dir[4096], path[8192];
	DIR *d;
	struct dirent *e;
	int n = 0;

	snprintf(dir, sizeof(dir), "%s/tests/config-corpus", srcdir());
	d = opendir(dir);
	ck_assert_ptr_nonnull(d);
	while ((e = readdir(d))) {
		size_t len, l = strlen(e->d_name);
		char *text, expect[256];
		struct hc_error err;
		int rc;

		if (l < 6 || strcmp(e->d_name + l - 5, ".conf") || !strcmp(e->d_name, "full.conf"))
			continue;
		snprintf(path, sizeof(path), "%s/%s", dir, e->d_name);
		text = read_file(path, &len);
		ck_assert_msg(sscanf(text + (strncmp(text, "\xef\xbb\xbf", 3) ? 0 : 3),
				     "# expect: %255[^\n]", expect) == 1,
			      "%s: first line must be '# expect: ...'", path);
		free(text);
		hc_error_clear(&err);
		rc = hc_config_load(path, &cfg, &err);
		if (!strcmp(expect, "ok")) {
			ck_assert_msg(rc == 0, "%s: %s", path, err.msg);
		} else {
			ck_assert_msg(rc < 0, "%s: accepted, expected '%s'", path, expect);
			ck_assert_msg(!strncmp(err.msg, path, strlen(path)) &&
					  strstr(err.msg, expect),
				      "%s: '%s' lacks the path or '%s'", path, err.msg, expect);
			ck_assert_int_gt(msg_line(path, err.msg), 0);
		}
		n++;
	}
	closedir(d);
	ck_assert_int_ge(n, 8);
}
END_TEST

static void report(void)
{
	if (n_parses)
		fprintf(stderr, "config corpus: %ld configs parsed, %ld refused\n", n_parses,
			n_refused);
}

static Suite *suite(void)
{
	Suite *s = suite_create("config_corpus");
	TCase *t = tcase_create("corpus");

	tcase_set_timeout(t, 300);
	tcase_add_test(t, bases_parse);
	tcase_add_test(t, each_number_broken);
	tcase_add_test(t, each_word_broken);
	tcase_add_test(t, each_key_removed_duplicated_renamed);
	tcase_add_test(t, truncated_at_every_line_and_byte);
	tcase_add_test(t, bytes_flipped_and_junk);
	tcase_add_test(t, huge_values_and_long_lines);
	tcase_add_test(t, odd_sections);
	tcase_add_test(t, checked_in_corpus);
	suite_add_tcase(s, t);
	return s;
}

int main(void)
{
	atexit(report);
	return harness_run_suite(suite());
}
