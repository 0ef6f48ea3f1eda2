/* The simulated displacement sensor: a real libmodbus server on its own thread that answers as
 * the configured [sensor NAME] does, from the cell's truth, with faults injected on request. */
#define _GNU_SOURCE /* accept4 */
#include "hc_sensor_server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <modbus/modbus.h>

#define MAX_CLIENTS 8

struct hc_sensor_server {
	struct hc_sensor_server_cfg cfg;
	modbus_t *ctx;
	modbus_mapping_t *map;
	int listen_fd; /* tcp */
	int clients[MAX_CLIENTS];
	int stop_fd;
	int port;
	pthread_t thread;
	int started;
	pthread_mutex_t lock; /* faults, counters, coil state */
	struct hc_sensor_server_fault faults[HC_SENSOR_SERVER_FAULTS_MAX];
	int nfaults;
	unsigned long requests;
	int extended;
};

static int overlaps(int addr, int n, int a, int words)
{
	return addr < a + words && a < addr + n;
}

/* Take the first fault of one of the kinds in mask that this request triggers. */
static int take_fault(struct hc_sensor_server *srv, unsigned mask, int addr, int n,
		      struct hc_sensor_server_fault *out)
{
	int i, found = 0;

	pthread_mutex_lock(&srv->lock);
	for (i = 0; i < srv->nfaults; i++) {
		struct hc_sensor_server_fault *f = &srv->faults[i];
		int at = f->address < 0 ? srv->cfg.sensor.address : f->address;
		int value_fault =
		    f->kind == HC_SRV_FAULT_OUT_OF_STROKE || f->kind == HC_SRV_FAULT_INVALID;

		if (!(mask & (1u << f->kind)))
			continue;
		if (!value_fault && !overlaps(addr, n, at, 1))
			continue;
		*out = *f;
		found = 1;
		if (f->count > 0 && --f->count == 0) {
			memmove(f, f + 1, (size_t)(srv->nfaults - i - 1) * sizeof(*f));
			srv->nfaults--;
		}
		break;
	}
	pthread_mutex_unlock(&srv->lock);
	return found;
}

/* The sensor's present reading (m), with the value faults applied; *valid says whether the
 * device would call it in range. */
static double reading(struct hc_sensor_server *srv, int out_of_stroke, int *valid)
{
	const struct hc_sensor_cfg *s = &srv->cfg.sensor;
	double m = srv->cfg.read ? srv->cfg.read(srv->cfg.user) : NAN;
	double dev;

	if (out_of_stroke)
		m = s->stroke_min + 1.25 * s->stroke + s->fmt.offset;
	dev = m - s->fmt.offset;
	*valid =
	    isfinite(m) && dev >= s->stroke_min - 1e-9 && dev <= s->stroke_min + s->stroke + 1e-9;
	return m;
}

static void refresh_register(struct hc_sensor_server *srv, int out_of_stroke)
{
	const struct hc_sensor_cfg *s = &srv->cfg.sensor;
	uint16_t *tab =
	    s->reg == HC_REG_HOLDING ? srv->map->tab_registers : srv->map->tab_input_registers;
	int valid;
	double m = reading(srv, out_of_stroke, &valid);
	int rc = hc_sensor_encode(&s->fmt, m, tab + s->address);

	if (rc < 0) {
		/* beyond what the type holds, or no reading: the type's limit, as gauges do */
		double raw = (m - s->fmt.offset) / s->fmt.scale;
		static const double lo[] = {INT16_MIN, 0, INT32_MIN, 0, -3.4e38};
		static const double hi[] = {INT16_MAX, UINT16_MAX, INT32_MAX, UINT32_MAX, 3.4e38};
		hc_sensor_raw_encode(&s->fmt,
				     isnan(raw) || raw > 0 ? hi[s->fmt.type] : lo[s->fmt.type],
				     tab + s->address);
	}
}

static void set_extended(struct hc_sensor_server *srv, int on)
{
	pthread_mutex_lock(&srv->lock);
	srv->extended = on;
	pthread_mutex_unlock(&srv->lock);
	if (srv->cfg.on_coil)
		srv->cfg.on_coil(srv->cfg.user, on);
}

static void handle(struct hc_sensor_server *srv, const uint8_t *q, int len, int *close_client)
{
	const struct hc_sensor_cfg *s = &srv->cfg.sensor;
	int hdr = modbus_get_header_length(srv->ctx);
	int fn, addr, n = 1, unit, tcp = srv->cfg.bus.type == HC_BUS_TCP;
	int words = hc_reg_type_words(s->fmt.type);
	struct hc_sensor_server_fault f;
	int prev_coil;

	if (len < hdr + 5)
		return;
	unit = q[hdr - 1];
	fn = q[hdr];
	addr = q[hdr + 1] << 8 | q[hdr + 2];
	if (fn <= 4 || fn == 15 || fn == 16)
		n = q[hdr + 3] << 8 | q[hdr + 4];
	pthread_mutex_lock(&srv->lock);
	srv->requests++;
	pthread_mutex_unlock(&srv->lock);

	/* a TCP gateway answers for a unit it does not have with exception 11 */
	if (tcp && unit != s->unit_id && unit != 0 && unit != 0xFF) {
		modbus_reply_exception(srv->ctx, q, MODBUS_EXCEPTION_GATEWAY_TARGET);
		return;
	}
	if (take_fault(srv,
		       1u << HC_SRV_FAULT_DELAY | 1u << HC_SRV_FAULT_EXCEPTION |
			   1u << HC_SRV_FAULT_CLOSE | 1u << HC_SRV_FAULT_SILENT,
		       addr, n, &f)) {
		struct pollfd p = {.fd = srv->stop_fd, .events = POLLIN};
		switch (f.kind) {
		case HC_SRV_FAULT_DELAY:
			if (poll(&p, 1, f.param) != 0)
				return; /* stopping */
			break;
		case HC_SRV_FAULT_EXCEPTION:
			modbus_reply_exception(srv->ctx, q, (unsigned)f.param);
			return;
		case HC_SRV_FAULT_CLOSE:
			*close_client = tcp;
			return;
		default:
			return;
		}
	}
	if ((fn == 3 && s->reg == HC_REG_HOLDING) || (fn == 4 && s->reg == HC_REG_INPUT)) {
		if (overlaps(addr, n, s->address, words))
			refresh_register(
			    srv, take_fault(srv, 1u << HC_SRV_FAULT_OUT_OF_STROKE, addr, n, &f));
	}
	if (fn == 2 && s->in_range_input >= 0 && overlaps(addr, n, s->in_range_input, 1)) {
		int valid;
		reading(srv, 0, &valid);
		if (take_fault(srv, 1u << HC_SRV_FAULT_INVALID, addr, n, &f))
			valid = 0;
		srv->map->tab_input_bits[s->in_range_input] = (uint8_t)valid;
	}
	/* The probe moves before the reply goes out: a client that sees the write confirmed
	 * must find the probe (and the cell's state) already changed. */
	prev_coil = s->extend_coil >= 0 ? srv->map->tab_bits[s->extend_coil] : 0;
	if (s->extend_coil >= 0) {
		int on = -1, v = q[hdr + 3] << 8 | q[hdr + 4];
		if (fn == 5 && addr == s->extend_coil && (v == 0xFF00 || v == 0))
			on = v != 0;
		else if (fn == 15 && overlaps(addr, n, s->extend_coil, 1) &&
			 len > hdr + 6 + (s->extend_coil - addr) / 8)
			on = q[hdr + 6 + (s->extend_coil - addr) / 8] >>
				 ((s->extend_coil - addr) % 8) &
			     1;
		if (on >= 0 && on != prev_coil)
			set_extended(srv, on);
	}
	modbus_reply(srv->ctx, q, len, srv->map);
	if (s->extend_coil >= 0 && srv->map->tab_bits[s->extend_coil] != prev_coil &&
	    hc_sensor_server_extended(srv) != srv->map->tab_bits[s->extend_coil])
		set_extended(srv, srv->map->tab_bits[s->extend_coil] != 0);
}

static void serve_fd(struct hc_sensor_server *srv, int fd, int *close_client)
{
	uint8_t q[MODBUS_MAX_ADU_LENGTH];
	int rc;

	modbus_set_socket(srv->ctx, fd);
	rc = modbus_receive(srv->ctx, q);
	if (rc > 0)
		handle(srv, q, rc, close_client);
	else if (rc < 0 && srv->cfg.bus.type == HC_BUS_TCP)
		*close_client = 1; /* the peer went away or sent garbage */
	else if (rc < 0)
		modbus_flush(srv->ctx);
}

static void *server_main(void *arg)
{
	struct hc_sensor_server *srv = arg;
	int tcp = srv->cfg.bus.type == HC_BUS_TCP;

	for (;;) {
		struct pollfd p[MAX_CLIENTS + 2];
		int idx[MAX_CLIENTS + 2];
		int n = 0, i;

		p[n].fd = srv->stop_fd;
		p[n++].events = POLLIN;
		p[n].fd = tcp ? srv->listen_fd : modbus_get_socket(srv->ctx);
		p[n++].events = POLLIN;
		for (i = 0; tcp && i < MAX_CLIENTS; i++) {
			if (srv->clients[i] < 0)
				continue;
			idx[n] = i;
			p[n].fd = srv->clients[i];
			p[n++].events = POLLIN;
		}
		if (poll(p, (nfds_t)n, -1) < 0) {
			if (errno == EINTR)
				continue;
			break;
		}
		if (p[0].revents)
			break;
		if (!tcp) {
			int dummy = 0;
			if (p[1].revents & POLLIN)
				serve_fd(srv, p[1].fd, &dummy);
			else if (p[1].revents)
				break; /* the line is gone */
			continue;
		}
		if (p[1].revents & POLLIN) {
			int c = accept4(srv->listen_fd, NULL, NULL, SOCK_CLOEXEC);
			for (i = 0; c >= 0 && i < MAX_CLIENTS; i++) {
				if (srv->clients[i] < 0) {
					srv->clients[i] = c;
					c = -1;
				}
			}
			if (c >= 0)
				close(c); /* full */
		}
		for (i = 2; i < n; i++) {
			int close_client = 0;
			if (!p[i].revents)
				continue;
			if (p[i].revents & POLLIN)
				serve_fd(srv, p[i].fd, &close_client);
			else
				close_client = 1;
			if (close_client) {
				close(srv->clients[idx[i]]);
				srv->clients[idx[i]] = -1;
			}
		}
	}
	return NULL;
}

static int map_size(int addr, int n)
{
	return addr >= 0 ? addr + n : 0;
}

struct hc_sensor_server *hc_sensor_server_create(const struct hc_sensor_server_cfg *cfg,
						 struct hc_error *err)
{
	const struct hc_sensor_cfg *s = &cfg->sensor;
	const struct hc_modbus_bus_cfg *b = &cfg->bus;
	struct hc_sensor_server *srv = calloc(1, sizeof(*srv));
	static const char parity[] = {'N', 'E', 'O'};
	int regs, i, rc;
	sigset_t all, old;

	if (!srv) {
		hc_error_set(err, -ENOMEM, "sensor server: out of memory");
		return NULL;
	}
	srv->cfg = *cfg;
	srv->listen_fd = -1;
	for (i = 0; i < MAX_CLIENTS; i++)
		srv->clients[i] = -1;
	pthread_mutex_init(&srv->lock, NULL);
	srv->stop_fd = eventfd(0, EFD_CLOEXEC);
	if (srv->stop_fd < 0)
		goto sys_fail;
	if (b->type == HC_BUS_TCP)
		srv->ctx = modbus_new_tcp(b->host, b->port);
	else
		srv->ctx = modbus_new_rtu(b->device, b->baud, parity[b->parity], b->data_bits,
					  b->stop_bits);
	if (!srv->ctx)
		goto sys_fail;
	regs = map_size(s->address, hc_reg_type_words(s->fmt.type) + cfg->extra_registers);
	srv->map = modbus_mapping_new(map_size(s->extend_coil, 1), map_size(s->in_range_input, 1),
				      s->reg == HC_REG_HOLDING ? regs : 0,
				      s->reg == HC_REG_INPUT ? regs : 0);
	if (!srv->map)
		goto sys_fail;
	if (b->type == HC_BUS_TCP) {
		struct sockaddr_in a;
		socklen_t alen = sizeof(a);

		srv->listen_fd = modbus_tcp_listen(srv->ctx, MAX_CLIENTS);
		if (srv->listen_fd < 0) {
			hc_error_set(err, -errno, "sensor server '%s': cannot listen on %s:%d: %s",
				     s->name, b->host, b->port, modbus_strerror(errno));
			goto fail;
		}
		if (getsockname(srv->listen_fd, (struct sockaddr *)&a, &alen) < 0)
			goto sys_fail;
		srv->port = ntohs(a.sin_port);
	} else {
		modbus_set_slave(srv->ctx, s->unit_id);
		if (modbus_connect(srv->ctx) < 0) {
			hc_error_set(err, -errno, "sensor server '%s': cannot open %s: %s", s->name,
				     b->device, modbus_strerror(errno));
			goto fail;
		}
	}
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	rc = pthread_create(&srv->thread, NULL, server_main, srv);
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	if (rc) {
		errno = rc;
		goto sys_fail;
	}
	srv->started = 1;
	return srv;
sys_fail:
	hc_error_set(err, -errno, "sensor server '%s': %s", s->name, strerror(errno));
fail:
	hc_sensor_server_destroy(srv);
	return NULL;
}

void hc_sensor_server_destroy(struct hc_sensor_server *srv)
{
	uint64_t one = 1;
	int i;

	if (!srv)
		return;
	if (srv->started) {
		if (write(srv->stop_fd, &one, sizeof(one)) < 0) {
			/* an eventfd write of 1 does not fail */
		}
		pthread_join(srv->thread, NULL);
	}
	for (i = 0; i < MAX_CLIENTS; i++)
		if (srv->clients[i] >= 0)
			close(srv->clients[i]);
	if (srv->listen_fd >= 0)
		close(srv->listen_fd);
	if (srv->ctx) {
		if (srv->cfg.bus.type == HC_BUS_RTU)
			modbus_close(srv->ctx);
		modbus_free(srv->ctx);
	}
	modbus_mapping_free(srv->map);
	if (srv->stop_fd >= 0)
		close(srv->stop_fd);
	pthread_mutex_destroy(&srv->lock);
	free(srv);
}

int hc_sensor_server_port(const struct hc_sensor_server *srv)
{
	return srv->port;
}

int hc_sensor_server_add_fault(struct hc_sensor_server *srv,
			       const struct hc_sensor_server_fault *fault)
{
	int rc = 0;

	if ((unsigned)fault->kind > HC_SRV_FAULT_INVALID || fault->count < 0)
		return -EINVAL;
	pthread_mutex_lock(&srv->lock);
	if (srv->nfaults == HC_SENSOR_SERVER_FAULTS_MAX)
		rc = -ENOSPC;
	else
		srv->faults[srv->nfaults++] = *fault;
	pthread_mutex_unlock(&srv->lock);
	return rc;
}

void hc_sensor_server_clear_faults(struct hc_sensor_server *srv)
{
	pthread_mutex_lock(&srv->lock);
	srv->nfaults = 0;
	pthread_mutex_unlock(&srv->lock);
}

unsigned long hc_sensor_server_requests(struct hc_sensor_server *srv)
{
	unsigned long n;

	pthread_mutex_lock(&srv->lock);
	n = srv->requests;
	pthread_mutex_unlock(&srv->lock);
	return n;
}

int hc_sensor_server_extended(struct hc_sensor_server *srv)
{
	int on;

	pthread_mutex_lock(&srv->lock);
	on = srv->extended;
	pthread_mutex_unlock(&srv->lock);
	return on;
}

int hc_sensor_server_parse_fault(const char *text, struct hc_sensor_server_fault *f)
{
	static const char *const kinds[] = {"delay",  "exception", "close",
					    "silent", "stroke",	   "invalid"};
	char buf[128], *field[4] = {0}, *save = NULL, *p;
	int i, nf = 0;
	long v;

	memset(f, 0, sizeof(*f));
	f->address = -1;
	if (snprintf(buf, sizeof(buf), "%s", text) >= (int)sizeof(buf))
		return -EINVAL;
	for (p = strtok_r(buf, ":", &save); p && nf < 4; p = strtok_r(NULL, ":", &save))
		field[nf++] = p;
	if (!nf || p)
		return -EINVAL;
	for (i = 0; i < 6; i++)
		if (!strcmp(field[0], kinds[i]))
			break;
	if (i == 6)
		return -EINVAL;
	f->kind = (enum hc_sensor_server_fault_kind)i;
	if (nf > 1 && strcmp(field[1], "sensor")) {
		if (hc_parse_long(field[1], &v) < 0 || v < 0 || v > 65535)
			return -EINVAL;
		f->address = (int)v;
	}
	if (nf > 2) {
		if (hc_parse_long(field[2], &v) < 0 || v < 0 || v > 600000)
			return -EINVAL;
		f->param = (int)v;
	}
	if (nf > 3) {
		if (hc_parse_long(field[3], &v) < 0 || v < 0 || v > 1000000)
			return -EINVAL;
		f->count = (int)v;
	}
	if (f->kind == HC_SRV_FAULT_EXCEPTION && (f->param < 1 || f->param > 255))
		return -EINVAL;
	return 0;
}
