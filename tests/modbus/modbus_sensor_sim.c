/* modbus_sensor_sim: serve one [sensor NAME] of a config file as a simulated Modbus device
 * (hc_sensor_server), for tests and for trying a setup with mbpoll or the daemon.
 *
 *   modbus_sensor_sim CONFIG SENSOR [--port P] [--device DEV] [--value M] [--fault SPEC]...
 *
 * TCP binds the bus's host and port (--port 0: any free port); RTU opens --device (default:
 * the bus's device), e.g. one end of a socat pty pair. Prints "READY port=N" (or "READY rtu")
 * when serving. Commands on stdin, one per line: "value M" (the reading, metres; "nan": no
 * target), "fault SPEC" (kind:address:param:count, see hc_sensor_server.h), "clear"; each
 * answered "OK" or "ERROR ...". A coil write prints "COIL 0|1". Ends on SIGTERM or SIGINT. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <headcal/hc_ini.h>
#include <headcal/hc_sensor.h>
#include "hc_sensor_server.h"

static _Atomic double value = 0;

static double read_value(void *user)
{
	(void)user;
	return atomic_load(&value);
}

static void on_coil(void *user, int extended)
{
	(void)user;
	printf("COIL %d\n", extended);
	fflush(stdout);
}

static int usage(void)
{
	fprintf(stderr, "usage: modbus_sensor_sim CONFIG SENSOR [--port P] [--device DEV] "
			"[--value M] [--fault kind:address:param:count]...\n");
	return 2;
}

static int command(struct hc_sensor_server *srv, char *line)
{
	struct hc_sensor_server_fault f;
	double v;

	line[strcspn(line, "\r\n")] = '\0';
	if (!strncmp(line, "value ", 6)) {
		if (!strcmp(line + 6, "nan"))
			v = NAN;
		else if (hc_parse_double(line + 6, &v) < 0)
			return -EINVAL;
		atomic_store(&value, v);
	} else if (!strncmp(line, "fault ", 6)) {
		if (hc_sensor_server_parse_fault(line + 6, &f) < 0 ||
		    hc_sensor_server_add_fault(srv, &f) < 0)
			return -EINVAL;
	} else if (!strcmp(line, "clear")) {
		hc_sensor_server_clear_faults(srv);
	} else if (line[0]) {
		return -EINVAL;
	}
	printf("OK\n");
	fflush(stdout);
	return 0;
}

int main(int argc, char **argv)
{
	struct hc_sensor_server_cfg sc = {
	    .read = read_value, .on_coil = on_coil, .extra_registers = 16};
	struct hc_sensor_server_fault faults[HC_SENSOR_SERVER_FAULTS_MAX];
	struct hc_sensors_cfg cfg;
	struct hc_error err = {0};
	struct hc_sensor_server *srv;
	struct hc_ini *ini;
	int nfaults = 0, port = -1, i, s, sfd, rc = 0, stdin_open = 1;
	const char *device = NULL;
	char line[512];
	sigset_t sigs;

	if (argc < 3)
		return usage();
	for (i = 3; i < argc; i++) {
		double v;
		if (!strcmp(argv[i], "--port") && i + 1 < argc)
			port = atoi(argv[++i]);
		else if (!strcmp(argv[i], "--device") && i + 1 < argc)
			device = argv[++i];
		else if (!strcmp(argv[i], "--value") && i + 1 < argc &&
			 hc_parse_double(argv[i + 1], &v) == 0)
			atomic_store(&value, v), i++;
		else if (!strcmp(argv[i], "--fault") && i + 1 < argc &&
			 nfaults < HC_SENSOR_SERVER_FAULTS_MAX &&
			 hc_sensor_server_parse_fault(argv[i + 1], &faults[nfaults]) == 0)
			nfaults++, i++;
		else
			return usage();
	}
	/* the daemon's whole file may be given: read only the sensor sections */
	ini = hc_ini_load(argv[1], &err);
	if (!ini || hc_sensor_cfg_parse(ini, &cfg, &err) < 0) {
		fprintf(stderr, "modbus_sensor_sim: %s\n", err.msg);
		hc_ini_destroy(ini);
		return 1;
	}
	hc_ini_destroy(ini);
	s = hc_sensor_cfg_find(&cfg, argv[2]);
	if (s < 0) {
		fprintf(stderr, "modbus_sensor_sim: %s has no [sensor %s]\n", argv[1], argv[2]);
		return 1;
	}
	sc.sensor = cfg.sensor[s];
	sc.bus = cfg.bus[cfg.sensor[s].bus];
	if (port >= 0)
		sc.bus.port = port;
	if (device)
		snprintf(sc.bus.device, sizeof(sc.bus.device), "%s", device);

	sigemptyset(&sigs);
	sigaddset(&sigs, SIGTERM);
	sigaddset(&sigs, SIGINT);
	sigprocmask(SIG_BLOCK, &sigs, NULL);
	sfd = signalfd(-1, &sigs, SFD_CLOEXEC);
	srv = hc_sensor_server_create(&sc, &err);
	if (!srv || sfd < 0) {
		fprintf(stderr, "modbus_sensor_sim: %s\n", srv ? strerror(errno) : err.msg);
		hc_sensor_server_destroy(srv);
		return 1;
	}
	for (i = 0; i < nfaults; i++)
		hc_sensor_server_add_fault(srv, &faults[i]);
	if (sc.bus.type == HC_BUS_TCP)
		printf("READY port=%d\n", hc_sensor_server_port(srv));
	else
		printf("READY rtu %s\n", sc.bus.device);
	fflush(stdout);

	for (;;) {
		struct pollfd p[2] = {{.fd = stdin_open ? 0 : -1, .events = POLLIN},
				      {.fd = sfd, .events = POLLIN}};
		if (poll(p, 2, -1) < 0) {
			if (errno == EINTR)
				continue;
			rc = 1;
			break;
		}
		if (p[1].revents)
			break;
		if (p[0].revents) {
			ssize_t n = read(0, line, sizeof(line) - 1);
			char *at, *nl;
			if (n <= 0) {
				stdin_open = 0; /* no more commands; serve until a signal */
				continue;
			}
			line[n] = '\0';
			for (at = line; (nl = strchr(at, '\n')); at = nl + 1) {
				*nl = '\0';
				if (command(srv, at) < 0) {
					printf("ERROR %s\n", at);
					fflush(stdout);
				}
			}
		}
	}
	hc_sensor_server_destroy(srv);
	close(sfd);
	return rc;
}
