/* The headcal command's subcommands: each is int hc_cli_<name>(int argc, char **argv), argv[0]
 * being the subcommand's name, returning the process exit status. Exit status convention:
 * 0 success, 1 runtime failure, 2 usage or config error, 3 "the job cannot be done" (for
 * example an unreachable axis). The table in src/headcal/main.c lists them. */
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
int hc_cli_sim(int argc, char **argv);

#ifdef __cplusplus
}
#endif
#endif
