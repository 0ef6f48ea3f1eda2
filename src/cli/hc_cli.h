/* The headcal command's subcommands: each is int hc_cli_<name>(int argc, char **argv), argv[0]
 * being the subcommand's name, returning the process exit status. Exit status convention:
 * 0 success, 1 runtime failure, 2 usage or config error, 3 "the job cannot be done" (for
 * example an unreachable axis), 4 a check out of tolerance (headcal verify), 75 headcald went
 * away (killed, crashed, restarted) before a followed start or check ended. The table in
 * src/cli/main.c lists them. */
#ifndef HC_CLI_H
#define HC_CLI_H

#ifdef __cplusplus
extern "C" {
#endif

enum {
	HC_EXIT_OK = 0,
	HC_EXIT_FAIL = 1,
	HC_EXIT_USAGE = 2,
	HC_EXIT_UNREACHABLE = 3,
	HC_EXIT_TOLERANCE = 4,	  /* headcal verify: the check is out of tolerance */
	HC_EXIT_DAEMON_GONE = 75, /* sysexits' EX_TEMPFAIL: headcald went away (killed, crashed,
				   * restarted) before the end; nothing half-stored, try again */
	HC_EXIT_NOPERM = 77,	  /* sysexits' EX_NOPERM: not a member of the operator group */
};

struct hc_cli_command {
	const char *name;
	int (*run)(int argc, char **argv);
	const char *summary;
};

int hc_cli_plan(int argc, char **argv);
int hc_cli_map(int argc, char **argv);
/* headcal accuracy: the Monte Carlo predictor of a calibration's accuracy (docs/accuracy.md). */
int hc_cli_accuracy(int argc, char **argv);

/* The subcommands of the measurement cycle (src/cli/cli_<name>.c). */
int hc_cli_start(int argc, char **argv);
int hc_cli_abort(int argc, char **argv);
int hc_cli_confirm(int argc, char **argv);
int hc_cli_status(int argc, char **argv);
int hc_cli_watch(int argc, char **argv);
int hc_cli_results(int argc, char **argv);
int hc_cli_show(int argc, char **argv);
int hc_cli_sim(int argc, char **argv);
int hc_cli_demo(int argc, char **argv);
int hc_cli_keygen(int argc, char **argv);
/* headcal export and headcal replay: a stored result into a controller, and re-solved. */
int hc_cli_export(int argc, char **argv);
int hc_cli_replay(int argc, char **argv);
/* headcal verify: a short check of the last calibration; headcal history: results over time. */
int hc_cli_verify(int argc, char **argv);
int hc_cli_history(int argc, char **argv);

/* Shared by the subcommands that talk to headcald (src/cli/cli_lcm.c). */
struct hc_config;
/* Load the config (path NULL: the default), naming errors on stderr. 0 or HC_EXIT_USAGE. */
int hc_cli_load_config(const char *path, struct hc_config *cfg);
/* Send a request over headcald's control socket (socket_path NULL: the config's) and print the
 * answer; a followed start draws its progress (unless quiet) to the end. Exit status: 0
 * accepted (a followed start: a result was stored), 1 rejected, no daemon or a fault, 4 a
 * followed check (verify) out of tolerance, 77 not a member of the operator group
 * (src/cli/cli_control.c). */
struct hc_control_request;
int hc_cli_control(const struct hc_config *cfg, const char *socket_path,
		   const struct hc_control_request *r, int quiet);
/* Follow the cycle status, drawing a progress line, until a cycle ends (request_id 0: any).
 * Exit status: 0 the cycle stored a result, 1 it faulted or the daemon went silent. */
int hc_cli_follow(const struct hc_config *cfg, long long request_id, int quiet, double timeout_s);

/* Shared by the subcommands that read the state directory (src/cli/cli_results.c). */
struct json_object;
struct hc_store;
/* Open the store at dir: the store, or NULL with the error named on stderr. */
struct hc_store *hc_cli_open_store(const char *dir);
/* The stored result id ("latest": the newest) in the store at dir: the document (put it), or
 * NULL with the error named on stderr. */
struct json_object *hc_cli_load_result(const char *dir, const char *id);
/* The number at o's dotted path ("offset.tx_m"; o may be NULL), NAN when missing or no number. */
double hc_cli_json_num(struct json_object *o, const char *path);
/* The string at o.key, "" when missing. */
const char *hc_cli_json_str(struct json_object *o, const char *key);

/* Shared by the subcommands that send headcald a request (src/cli/cli_control.c). */
/* "x", "y" or "x,y" into axes[2] (HEADCAL_COMMAND_T_AXIS_*): how many, or -1 when malformed. */
int hc_cli_parse_axes(const char *s, int *axes);
/* Load the config at config_path (NULL: the default) and send r as hc_cli_control does: its
 * exit status, or HC_EXIT_USAGE when the config does not load. */
int hc_cli_request(const char *config_path, const char *socket_path,
		   const struct hc_control_request *r, int quiet);

#ifdef __cplusplus
}
#endif
#endif
