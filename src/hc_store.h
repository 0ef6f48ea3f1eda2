/* Results: one JSON file per calibration in the state directory (default /var/lib/headcal),
 * named <id>.json. A file is written under a temporary name in the same directory, fsynced,
 * linked to its final name (never replacing one) and the directory fsynced, so a crash at any
 * moment leaves every earlier result intact and never a partial one under a final name.
 * Reading never trusts a file: a corrupt or partial one is reported and skipped. Result files
 * are 0640 and a state directory the store creates 0750, whatever the umask.
 * Ids sort in time order: YYYYMMDDTHHMMSSZ-NNN (UTC, then a counter within the second).
 * Init and event-loop thread only (it does file I/O). */
#ifndef HC_STORE_H
#define HC_STORE_H

#include <stddef.h>
#include <stdint.h>

#include <json-c/json.h>

#include <headcal/hc_error.h>
#include <headcal/hc_paths.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_STORE_DEFAULT_DIR HC_STATEDIR
#define HC_STORE_ID_MAX	     32
#define HC_STORE_MAX_FILE    (16 << 20) /* a larger file is not a result */

struct hc_store;

/* One stored result, as the listing sees it. */
struct hc_store_entry {
	char id[HC_STORE_ID_MAX];
	int64_t utime; /* the result's "utime" (us since the epoch), 0 when absent */
};

/* Called for every file the listing skips: its name and why (one line). */
typedef void (*hc_store_skip_fn)(void *ctx, const char *file, const char *why);

/* Open the directory (created when missing, mode 0750). Leftover temporary files of an
 * interrupted save are removed. NULL with err on failure. */
struct hc_store *hc_store_open(const char *dir, struct hc_error *err);
/* Accepts NULL. */
void hc_store_close(struct hc_store *s);
const char *hc_store_dir(const struct hc_store *s);

/* Save result under a new id made from utime (us since the epoch); sets "id" in result and
 * writes the id to id_out. 0, or a negative errno with err naming the file and the cause
 * (ENOSPC, EROFS, EACCES ...): nothing stored before is touched. */
int hc_store_save(struct hc_store *s, struct json_object *result, int64_t utime, char *id_out,
		  size_t id_len, struct hc_error *err);

/* List the valid results, oldest first, into out[0..max-1]; returns how many there are in all
 * (may exceed max) or a negative errno. Every file skipped goes to skip (may be NULL). */
int hc_store_list(struct hc_store *s, struct hc_store_entry *out, int max, hc_store_skip_fn skip,
		  void *ctx, struct hc_error *err);

/* Load one result by id, or the newest valid one for "latest". The caller owns the object
 * (json_object_put). NULL with err: -ENOENT when there is none, -EBADMSG when corrupt. */
struct json_object *hc_store_load(struct hc_store *s, const char *id, struct hc_error *err);

/* Parse and check one result file (an object whose "id" matches the name). The object or
 * NULL with err. Any thread. */
struct json_object *hc_store_read_file(int dirfd, const char *name, struct hc_error *err);

/* Is s a well-formed id (also: safe as a file name)? */
int hc_store_valid_id(const char *s);

#ifdef __cplusplus
}
#endif
#endif
