/* headcal replay: a calibration re-solved from its recorded readings with the current or
 * another config (the sensors' decoding, the kinematics, the joint errors), by the daemon's own
 * solve; the stored and the new values side by side. A stored result is never changed: --store
 * saves the replay as a new one marked as a replay of the old. */
#include "hc_cli.h"
#include <headcal/hc_config.h>
#include "hc_replay.h"
#include "hc_store.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <unistd.h>

#include <lcm/eventlog.h>
#include <lcmtypes/headcal_result_t.h>

static const char usage_text[] =
    "usage: headcal replay [--config FILE] [--state-dir D] [--json] [--store]\n"
    "                      ID|latest|RESULT.json|LOG.lcm\n\n"
    "Re-solve a calibration from the readings its result keeps (or from the result messages\n"
    "of an lcm-logger log) with this config's sensors, kinematics and joint errors, and print\n"
    "the stored and the new values side by side. --store saves the replay as a new result\n"
    "(marked \"replay_of\"); the stored one is never changed.\n";

struct opts {
	const char *config;
	int json, store;
	const char *dir;
};

static int64_t now_us(void)
{
	struct timeval tv;

	gettimeofday(&tv, NULL);
	return (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
}

static const char *str(struct json_object *o, const char *key)
{
	struct json_object *v;
	return json_object_object_get_ex(o, key, &v) ? json_object_get_string(v) : "";
}

static double diff(const struct hc_replay_quantity *q)
{
	if (isnan(q->old_v) && isnan(q->new_v))
		return 0.0;
	return q->new_v - q->old_v;
}

static void print_text(struct json_object *result, const struct hc_replay *rp,
		       const struct hc_replay_quantity *q, int n, const char *config)
{
	double worst = 0;
	int i;

	printf("replay of %s (robot %s, %s) with %s\n", str(result, "id"), str(result, "robot"),
	       str(result, "mode"), config);
	if (rp->note[0])
		printf("note: %s\n", rp->note);
	for (i = 0; i < 2; i++)
		if (rp->redecoded[i])
			printf("axis %s: readings decoded again with the config's sensor (scale "
			       "ratio %.9g)\n",
			       hc_axis_name(i), rp->scale_ratio[i]);
	printf("%-36s %20s %20s %12s\n", "QUANTITY", "STORED", "REPLAYED", "DIFFERENCE");
	for (i = 0; i < n; i++) {
		double d = diff(&q[i]);
		printf("%-36s %20.12g %20.12g %12.3e\n", q[i].name, q[i].old_v, q[i].new_v, d);
		if (isnan(d) || fabs(d) > worst)
			worst = isnan(d) ? INFINITY : fabs(d);
	}
	printf("largest difference: %.3e\n", worst);
}

static struct json_object *as_json(struct json_object *result, const struct hc_replay *rp,
				   const struct hc_replay_quantity *q, int n, const char *config)
{
	struct json_object *o = json_object_new_object(), *a = json_object_new_array();
	double worst = 0;
	int i;

	json_object_object_add(o, "replay_of", json_object_new_string(str(result, "id")));
	json_object_object_add(o, "robot", json_object_new_string(str(result, "robot")));
	json_object_object_add(o, "config", json_object_new_string(config));
	json_object_object_add(o, "note", json_object_new_string(rp->note));
	for (i = 0; i < n; i++) {
		struct json_object *e = json_object_new_object();
		double d = diff(&q[i]);
		json_object_object_add(e, "name", json_object_new_string(q[i].name));
		json_object_object_add(
		    e, "stored", isfinite(q[i].old_v) ? json_object_new_double(q[i].old_v) : NULL);
		json_object_object_add(e, "replayed",
				       isfinite(q[i].new_v) ? json_object_new_double(q[i].new_v)
							    : NULL);
		json_object_object_add(e, "difference",
				       isfinite(d) ? json_object_new_double(d) : NULL);
		json_object_array_add(a, e);
		if (isnan(d) || fabs(d) > worst)
			worst = isnan(d) ? INFINITY : fabs(d);
	}
	json_object_object_add(o, "quantities", a);
	json_object_object_add(o, "max_abs_difference",
			       isfinite(worst) ? json_object_new_double(worst) : NULL);
	return o;
}

/* Replay one result document; 0 or an exit status. */
static int replay_one(struct json_object *result, const struct hc_config *cfg,
		      const struct opts *op, struct hc_store *store, struct json_object *json_out)
{
	static struct hc_replay rp; /* 20 kB */
	static struct hc_replay_quantity q[HC_REPLAY_MAX_QUANTITIES];
	struct hc_error err;
	int n;

	hc_error_clear(&err);
	if (hc_replay_run(result, cfg, &rp, &err) < 0) {
		fprintf(stderr, "headcal replay: %s: %s\n", str(result, "id"), err.msg);
		return HC_EXIT_FAIL;
	}
	n = hc_replay_compare(result, &rp, q, HC_REPLAY_MAX_QUANTITIES);
	if (json_out)
		json_object_array_add(json_out, as_json(result, &rp, q, n, cfg->path));
	else
		print_text(result, &rp, q, n, cfg->path);
	if (op->store) {
		char id[HC_STORE_ID_MAX];
		struct json_object *doc =
		    hc_replay_document(result, &rp, str(result, "id"), cfg->path, now_us());
		if (!doc || hc_store_save(store, doc, now_us(), id, sizeof(id), &err) < 0) {
			fprintf(stderr, "headcal replay: %s\n", doc ? err.msg : "out of memory");
			json_object_put(doc);
			return HC_EXIT_FAIL;
		}
		json_object_put(doc);
		fprintf(json_out ? stderr : stdout, "stored as %s in %s (a replay of %s)\n", id,
			hc_store_dir(store), str(result, "id"));
	}
	return 0;
}

static int is_lcm_log(const char *path)
{
	unsigned char b[4];
	int fd = open(path, O_RDONLY | O_CLOEXEC), ok = 0;

	if (fd < 0)
		return 0;
	/* lcm-logger's event header opens with the sync word 0xEDA1DA01 */
	if (read(fd, b, 4) == 4)
		ok = b[0] == 0xED && b[1] == 0xA1 && b[2] == 0xDA && b[3] == 0x01;
	close(fd);
	return ok;
}

static int replay_log(const char *path, const struct hc_config *cfg, const struct opts *op,
		      struct hc_store *store, struct json_object *json_out)
{
	lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
	lcm_eventlog_event_t *ev;
	int rc = 0, found = 0;

	if (!log) {
		fprintf(stderr, "headcal replay: cannot read the LCM log %s\n", path);
		return HC_EXIT_FAIL;
	}
	while ((ev = lcm_eventlog_read_next_event(log))) {
		size_t cl = strlen(ev->channel);
		headcal_result_t msg;
		if (cl > 7 && !strcmp(ev->channel + cl - 7, "_RESULT") &&
		    !strncmp(ev->channel, "HEADCAL_", 8) &&
		    headcal_result_t_decode(ev->data, 0, ev->datalen, &msg) >= 0) {
			struct json_object *doc = hc_replay_from_lcm(&msg, cfg);
			int r = replay_one(doc, cfg, op, store, json_out);
			found++;
			if (r && !rc)
				rc = r;
			json_object_put(doc);
			headcal_result_t_decode_cleanup(&msg);
		}
		lcm_eventlog_free_event(ev);
	}
	lcm_eventlog_destroy(log);
	if (!found) {
		fprintf(stderr, "headcal replay: %s holds no headcal result messages\n", path);
		return HC_EXIT_FAIL;
	}
	return rc;
}

static struct json_object *read_json_file(const char *path)
{
	struct json_object *o = json_object_from_file(path);

	if (!o || !json_object_is_type(o, json_type_object)) {
		fprintf(stderr, "headcal replay: %s: not a result (%s)\n", path,
			json_util_get_last_err() ? json_util_get_last_err() : "not an object");
		json_object_put(o);
		return NULL;
	}
	return o;
}

int hc_cli_replay(int argc, char **argv)
{
	static const struct option longopts[] = {
	    {"config", required_argument, NULL, 'c'}, {"state-dir", required_argument, NULL, 's'},
	    {"json", no_argument, NULL, 'j'},	      {"store", no_argument, NULL, 'S'},
	    {"help", no_argument, NULL, 'h'},	      {NULL, 0, NULL, 0}};
	static struct hc_config cfg;
	struct opts op = {0};
	struct hc_store *store = NULL;
	struct json_object *result = NULL, *json_out = NULL;
	struct hc_error err;
	const char *src;
	int c, rc;

	optind = 1;
	while ((c = getopt_long(argc, argv, "c:s:jSh", longopts, NULL)) != -1) {
		if (c == 'c')
			op.config = optarg;
		else if (c == 's')
			op.dir = optarg;
		else if (c == 'j')
			op.json = 1;
		else if (c == 'S')
			op.store = 1;
		else if (c == 'h') {
			printf("%s", usage_text);
			return HC_EXIT_OK;
		} else {
			fprintf(stderr, "%s", usage_text);
			return HC_EXIT_USAGE;
		}
	}
	if (optind != argc - 1) {
		fprintf(stderr, "%s", usage_text);
		return HC_EXIT_USAGE;
	}
	src = argv[optind];
	rc = hc_cli_load_config(op.config, &cfg);
	if (rc)
		return rc;
	if (!op.dir)
		op.dir = cfg.daemon.state_dir;
	hc_error_clear(&err);
	if (!strcmp(src, "latest") || hc_store_valid_id(src) || op.store) {
		store = hc_cli_open_store(op.dir);
		if (!store)
			return HC_EXIT_FAIL;
	}
	if (op.json)
		json_out = json_object_new_array();
	if (!strcmp(src, "latest") || hc_store_valid_id(src)) {
		result = hc_store_load(store, src, &err);
		if (!result) {
			fprintf(stderr, "headcal: %s\n", err.msg);
			rc = HC_EXIT_FAIL;
		}
	} else if (access(src, R_OK) < 0) {
		fprintf(stderr, "headcal replay: %s: %s\n", src, strerror(errno));
		rc = HC_EXIT_FAIL;
	} else if (is_lcm_log(src)) {
		rc = replay_log(src, &cfg, &op, store, json_out);
	} else if (!(result = read_json_file(src))) {
		rc = HC_EXIT_FAIL;
	}
	if (result)
		rc = replay_one(result, &cfg, &op, store, json_out);
	if (json_out) {
		/* one result: one object; a log: one per result message */
		struct json_object *o = json_object_array_length(json_out) == 1
					    ? json_object_array_get_idx(json_out, 0)
					    : json_out;
		if (json_object_array_length(json_out) > 0)
			printf("%s\n",
			       json_object_to_json_string_ext(
				   o, JSON_C_TO_STRING_PRETTY | JSON_C_TO_STRING_NOSLASHESCAPE));
	}
	json_object_put(json_out);
	json_object_put(result);
	hc_store_close(store);
	return rc;
}
