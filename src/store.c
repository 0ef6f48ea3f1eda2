/* The results store: one JSON file per calibration, written so that a crash never leaves a
 * partial result under a final name, and read back without trusting any file. */
#include "hc_store.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define TMP_PREFIX ".tmp-"

struct hc_store {
	int dirfd;
	char dir[PATH_MAX];
};

/* YYYYMMDDTHHMMSSZ-NNN */
int hc_store_valid_id(const char *s)
{
	int i;

	if (!s || strlen(s) != 20)
		return 0;
	for (i = 0; i < 20; i++) {
		char c = s[i];
		if (i == 8) {
			if (c != 'T')
				return 0;
		} else if (i == 15) {
			if (c != 'Z')
				return 0;
		} else if (i == 16) {
			if (c != '-')
				return 0;
		} else if (!isdigit((unsigned char)c)) {
			return 0;
		}
	}
	return 1;
}

static int mkdir_p(const char *dir)
{
	char buf[PATH_MAX];
	size_t i, n = strlen(dir);

	if (n == 0 || n >= sizeof(buf))
		return -ENAMETOOLONG;
	memcpy(buf, dir, n + 1);
	for (i = 1; i <= n; i++) {
		if (buf[i] != '/' && buf[i] != '\0')
			continue;
		buf[i] = '\0';
		if (mkdir(buf, 0750) < 0 && errno != EEXIST)
			return -errno;
		buf[i] = i < n ? '/' : '\0';
	}
	/* the state directory itself 0750 whatever the umask (its parents keep the umask's) */
	if (chmod(dir, 0750) < 0)
		return -errno;
	return 0;
}

struct hc_store *hc_store_open(const char *dir, struct hc_error *err)
{
	struct hc_store *s;
	DIR *d;
	struct dirent *e;
	int rc, fd;

	if (strlen(dir) >= PATH_MAX) {
		hc_error_set(err, -ENAMETOOLONG, "state directory name too long");
		return NULL;
	}
	fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (fd < 0 && errno == ENOENT) {
		rc = mkdir_p(dir);
		if (rc < 0) {
			hc_error_set(err, rc, "cannot create the state directory %s: %s", dir,
				     strerror(-rc));
			return NULL;
		}
		fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	}
	if (fd < 0) {
		hc_error_set(err, -errno, "cannot open the state directory %s: %s", dir,
			     strerror(errno));
		return NULL;
	}
	s = calloc(1, sizeof(*s));
	if (!s) {
		close(fd);
		hc_error_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	s->dirfd = fd;
	snprintf(s->dir, sizeof(s->dir), "%s", dir);

	/* temporary files are never results: a crash mid-save left them */
	d = fdopendir(dup(fd));
	if (d) {
		while ((e = readdir(d)))
			if (!strncmp(e->d_name, TMP_PREFIX, strlen(TMP_PREFIX)))
				unlinkat(fd, e->d_name, 0);
		closedir(d);
	}
	return s;
}

void hc_store_close(struct hc_store *s)
{
	if (!s)
		return;
	if (s->dirfd >= 0)
		close(s->dirfd);
	free(s);
}

const char *hc_store_dir(const struct hc_store *s)
{
	return s->dir;
}

static int write_all(int fd, const char *p, size_t n)
{
	while (n > 0) {
		ssize_t w = write(fd, p, n);
		if (w < 0) {
			if (errno == EINTR)
				continue;
			return -errno;
		}
		if (w == 0)
			return -EIO;
		p += w;
		n -= (size_t)w;
	}
	return 0;
}

static void make_id(int64_t utime, int counter, char *id, size_t len)
{
	time_t t = (time_t)(utime / 1000000);
	struct tm tm;
	char buf[96];

	gmtime_r(&t, &tm);
	snprintf(buf, sizeof(buf), "%04d%02d%02dT%02d%02d%02dZ-%03d", (tm.tm_year + 1900) % 10000,
		 tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, counter % 1000);
	size_t n = strlen(buf);

	if (n >= len)
		n = len - 1;
	memcpy(id, buf, n);
	id[n] = '\0';
}

int hc_store_save(struct hc_store *s, struct json_object *result, int64_t utime, char *id_out,
		  size_t id_len, struct hc_error *err)
{
	char id[HC_STORE_ID_MAX], name[HC_STORE_ID_MAX + 8], tmp[HC_STORE_ID_MAX + 32];
	const char *text;
	int fd, rc, counter;

	if (!json_object_is_type(result, json_type_object))
		return hc_error_set(err, -EINVAL, "a result must be a JSON object");
	snprintf(tmp, sizeof(tmp), TMP_PREFIX "%ld-%lld", (long)getpid(), (long long)utime);
	for (counter = 0; counter < 1000; counter++) {
		make_id(utime, counter, id, sizeof(id));
		snprintf(name, sizeof(name), "%s.json", id);
		if (faccessat(s->dirfd, name, F_OK, AT_SYMLINK_NOFOLLOW) < 0 && errno == ENOENT)
			break;
	}
	if (counter == 1000)
		return hc_error_set(err, -EEXIST, "%s: 1000 results within one second", s->dir);
	json_object_object_add(result, "id", json_object_new_string(id));
	text = json_object_to_json_string_ext(result, JSON_C_TO_STRING_PRETTY |
							  JSON_C_TO_STRING_NOSLASHESCAPE);
	if (!text)
		return hc_error_set(err, -ENOMEM, "cannot format the result");

	fd = openat(s->dirfd, tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
	if (fd < 0)
		return hc_error_set(err, -errno, "cannot save in %s: %s", s->dir, strerror(errno));
	/* 0640 whatever the umask: the group (operators running `headcal results`) reads it */
	rc = fchmod(fd, 0640) < 0 ? -errno : 0;
	if (rc == 0)
		rc = write_all(fd, text, strlen(text));
	if (rc == 0)
		rc = write_all(fd, "\n", 1);
	if (rc == 0 && fsync(fd) < 0)
		rc = -errno;
	if (close(fd) < 0 && rc == 0)
		rc = -errno;
	/* link, not rename: an existing result is never replaced */
	if (rc == 0 && linkat(s->dirfd, tmp, s->dirfd, name, 0) < 0)
		rc = -errno;
	unlinkat(s->dirfd, tmp, 0);
	if (rc < 0)
		return hc_error_set(err, rc,
				    "cannot save %s/%s: %s (nothing stored before is lost)", s->dir,
				    name, strerror(-rc));
	if (fsync(s->dirfd) < 0)
		return hc_error_set(err, -errno,
				    "%s/%s written, but syncing the directory failed: "
				    "%s",
				    s->dir, name, strerror(errno));
	if (id_out)
		snprintf(id_out, id_len, "%s", id);
	return 0;
}

struct json_object *hc_store_read_file(int dirfd, const char *name, struct hc_error *err)
{
	struct json_tokener *tok;
	struct json_object *obj = NULL, *idv;
	struct stat st;
	char *buf = NULL;
	size_t len = strlen(name);
	ssize_t got = 0;
	int fd;

	fd = openat(dirfd, name, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
	if (fd < 0) {
		hc_error_set(err, -errno, "%s: %s", name, strerror(errno));
		return NULL;
	}
	if (fstat(fd, &st) < 0 || !S_ISREG(st.st_mode) || st.st_size > HC_STORE_MAX_FILE) {
		hc_error_set(err, -EBADMSG, "%s: not a regular file of at most %d bytes", name,
			     HC_STORE_MAX_FILE);
		goto out;
	}
	buf = malloc((size_t)st.st_size + 1);
	if (!buf) {
		hc_error_set(err, -ENOMEM, "%s: out of memory", name);
		goto out;
	}
	while (got < st.st_size) {
		ssize_t r = read(fd, buf + got, (size_t)(st.st_size - got));
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			break;
		got += r;
	}
	if (got != st.st_size) {
		hc_error_set(err, -EIO, "%s: short read", name);
		goto out;
	}
	tok = json_tokener_new();
	if (!tok) {
		hc_error_set(err, -ENOMEM, "%s: out of memory", name);
		goto out;
	}
	obj = json_tokener_parse_ex(tok, buf, (int)got);
	if (!obj || json_tokener_get_error(tok) != json_tokener_success ||
	    json_tokener_get_parse_end(tok) < (size_t)got - 1) {
		enum json_tokener_error je = json_tokener_get_error(tok);
		hc_error_set(err, -EBADMSG, "%s: not valid JSON (%s)", name,
			     obj			   ? "trailing data"
			     : je == json_tokener_continue ? "truncated"
							   : json_tokener_error_desc(je));
		json_object_put(obj);
		obj = NULL;
	}
	json_tokener_free(tok);
	if (!obj)
		goto out;
	if (!json_object_is_type(obj, json_type_object) ||
	    !json_object_object_get_ex(obj, "id", &idv) || len < 5 ||
	    strncmp(json_object_get_string(idv), name, len - 5) != 0 ||
	    strlen(json_object_get_string(idv)) != len - 5) {
		hc_error_set(err, -EBADMSG, "%s: not a result (its id does not match the name)",
			     name);
		json_object_put(obj);
		obj = NULL;
	}
out:
	free(buf);
	close(fd);
	return obj;
}

static int cmp_entry(const void *a, const void *b)
{
	return strcmp(((const struct hc_store_entry *)a)->id,
		      ((const struct hc_store_entry *)b)->id);
}

/* Every valid result id, sorted; *n gets the count. The caller frees the array. */
static struct hc_store_entry *scan(struct hc_store *s, int *n, hc_store_skip_fn skip, void *ctx,
				   struct hc_error *err)
{
	struct hc_store_entry *v = NULL;
	int cap = 0;
	DIR *d;
	struct dirent *e;
	int fd = dup(s->dirfd);

	*n = 0;
	if (fd < 0 || !(d = fdopendir(fd))) {
		hc_error_set(err, -errno, "cannot list %s: %s", s->dir, strerror(errno));
		if (fd >= 0)
			close(fd);
		return NULL;
	}
	rewinddir(d);
	while ((e = readdir(d))) {
		size_t len = strlen(e->d_name);
		char id[HC_STORE_ID_MAX];
		struct json_object *obj, *ut;
		struct hc_error ferr;

		if (e->d_name[0] == '.' || len < 6 || strcmp(e->d_name + len - 5, ".json"))
			continue;
		if (len - 5 >= sizeof(id)) {
			if (skip)
				skip(ctx, e->d_name, "not a result name");
			continue;
		}
		memcpy(id, e->d_name, len - 5);
		id[len - 5] = '\0';
		if (!hc_store_valid_id(id)) {
			if (skip)
				skip(ctx, e->d_name, "not a result name");
			continue;
		}
		hc_error_clear(&ferr);
		obj = hc_store_read_file(s->dirfd, e->d_name, &ferr);
		if (!obj) {
			if (skip)
				skip(ctx, e->d_name, ferr.msg);
			continue;
		}
		if (*n == cap) {
			int nc = cap ? 2 * cap : 64;
			struct hc_store_entry *nv = realloc(v, (size_t)nc * sizeof(*v));
			if (!nv) {
				json_object_put(obj);
				break;
			}
			v = nv;
			cap = nc;
		}
		memset(&v[*n], 0, sizeof(v[*n]));
		snprintf(v[*n].id, sizeof(v[*n].id), "%s", id);
		if (json_object_object_get_ex(obj, "utime", &ut))
			v[*n].utime = json_object_get_int64(ut);
		(*n)++;
		json_object_put(obj);
	}
	closedir(d);
	if (*n > 1)
		qsort(v, (size_t)*n, sizeof(*v), cmp_entry);
	return v;
}

int hc_store_list(struct hc_store *s, struct hc_store_entry *out, int max, hc_store_skip_fn skip,
		  void *ctx, struct hc_error *err)
{
	int n, i;
	struct hc_store_entry *v = scan(s, &n, skip, ctx, err);

	if (!v && n == 0 && err && err->code)
		return err->code;
	for (i = 0; i < n && i < max; i++)
		out[i] = v[i];
	free(v);
	return n;
}

struct json_object *hc_store_load(struct hc_store *s, const char *id, struct hc_error *err)
{
	char name[HC_STORE_ID_MAX + 8];
	struct json_object *obj;

	if (!strcmp(id, "latest")) {
		int n, i;
		struct hc_store_entry *v = scan(s, &n, NULL, NULL, err);
		/* newest first; a file corrupted since the scan falls back to the one before */
		for (i = n - 1; i >= 0; i--) {
			snprintf(name, sizeof(name), "%s.json", v[i].id);
			obj = hc_store_read_file(s->dirfd, name, NULL);
			if (obj) {
				free(v);
				return obj;
			}
		}
		free(v);
		hc_error_set(err, -ENOENT, "no results in %s", s->dir);
		return NULL;
	}
	if (!hc_store_valid_id(id)) {
		hc_error_set(err, -EINVAL,
			     "'%s' is not a result id (YYYYMMDDTHHMMSSZ-NNN) or latest", id);
		return NULL;
	}
	snprintf(name, sizeof(name), "%s.json", id);
	obj = hc_store_read_file(s->dirfd, name, err);
	if (!obj && err && err->code == -ENOENT) {
		err->code = 0;
		hc_error_set(err, -ENOENT, "no result %s in %s", id, s->dir);
	}
	return obj;
}
