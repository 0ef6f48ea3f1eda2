/* The headcal command's subcommands: each is int hc_cli_<name>(int argc, char **argv), argv[0]
 * being the subcommand's name, returning the process exit status. Exit status convention:
 * 0 success, 1 runtime failure, 2 usage or config error, 3 "the job cannot be done" (for
 * example an unreachable axis). The table in src/cli/main.c lists them. */
#ifndef HC_CLI_H
#define HC_CLI_H

#ifdef __cplusplus
extern "C" {
#endif

enum { HC_EXIT_OK = 0, HC_EXIT_FAIL = 1, HC_EXIT_USAGE = 2, HC_EXIT_UNREACHABLE = 3 };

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

/* Shared by the subcommands that talk to headcald (src/cli/cli_lcm.c). */
struct hc_config;
/* Load the config (path NULL: the default), naming errors on stderr. 0 or HC_EXIT_USAGE. */
int hc_cli_load_config(const char *path, struct hc_config *cfg);
/* Send a command (HEADCAL_COMMAND_T_START ...) and wait up to timeout_ms for the daemon's
 * answer; prints it. Exit status: 0 accepted, 1 rejected or no answer. */
int hc_cli_command(const struct hc_config *cfg, int command, int repeats, int mode, int n_axes,
		   const int *axes, int timeout_ms, long long *request_id);
/* Follow the cycle status, drawing a progress line, until a cycle ends (request_id 0: any).
 * Exit status: 0 the cycle stored a result, 1 it faulted or the daemon went silent. */
int hc_cli_follow(const struct hc_config *cfg, long long request_id, int quiet, double timeout_s);

#ifdef __cplusplus
}
#endif
#endif
