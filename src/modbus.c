/* The Modbus client for the displacement sensors: a thread per bus runs the libmodbus
 * transactions (retries, reconnect with backoff), fed by a request queue, answers on an eventfd. */
#define _GNU_SOURCE /* pthread_setname_np */
#include "hc_modbus.h"
#include "hc_clock.h"
#include "modbus_private.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

#define HC_MODBUS_STACK (256 * 1024) /* bytes of each bus thread's stack */

static const char *const exception_names[] = {
    [1] = "illegal function",
    [2] = "illegal data address",
    [3] = "illegal data value",
    [4] = "server device failure",
    [5] = "acknowledge",
    [6] = "server device busy",
    [7] = "negative acknowledge",
    [8] = "memory parity error",
    [10] = "gateway path unavailable",
    [11] = "gateway target device failed to respond",
};

const char *hc_modbus_exception_name(int code)
{
	if (code >= 1 && code <= 11 && exception_names[code])
		return exception_names[code];
	return "unknown exception";
}

int hc_modbus_errno_exception(int errnum)
{
	if (errnum < 0)
		errnum = -errnum;
	if (errnum >= EMBXILFUN && errnum <= EMBXGTAR)
		return errnum - MODBUS_ENOBASE;
	return 0;
}

const char *hc_sensor_fault_name(enum hc_sensor_fault fault)
{
	static const char *const names[] = {
	    [HC_SENSOR_OK] = "ok",
	    [HC_SENSOR_E_CONNECT] = "connect",
	    [HC_SENSOR_E_TIMEOUT] = "timeout",
	    [HC_SENSOR_E_EXCEPTION] = "exception",
	    [HC_SENSOR_E_PROTOCOL] = "protocol",
	    [HC_SENSOR_E_INVALID] = "invalid",
	    [HC_SENSOR_E_STROKE] = "stroke",
	    [HC_SENSOR_E_NOT_IN_RANGE] = "not-in-range",
	    [HC_SENSOR_E_SPREAD] = "spread",
	    [HC_SENSOR_E_PROBE] = "probe",
	};
	return (unsigned)fault <= HC_SENSOR_E_PROBE ? names[fault] : "?";
}

const char *hc_modbus_op_name(enum hc_modbus_op op)
{
	return op == HC_MODBUS_SAMPLE	 ? "sample"
	       : op == HC_MODBUS_EXTEND	 ? "extend"
	       : op == HC_MODBUS_RETRACT ? "retract"
					 : "?";
}

/* Sleep until t on the bus's condvar so that destroy can cut it short. 0, or -ECANCELED when
 * the object is stopping. Called on the bus thread. */
static int sleep_until(struct hc_modbus_bus *b, const struct timespec *t)
{
	struct hc_modbus *m = b->owner;
	int rc = 0;

	pthread_mutex_lock(&m->lock);
	while (!m->stop) {
		if (pthread_cond_timedwait(&b->cond, &m->lock, t) == ETIMEDOUT)
			break;
	}
	if (m->stop)
		rc = -ECANCELED;
	pthread_mutex_unlock(&m->lock);
	return rc;
}

static int stopping(struct hc_modbus_bus *b)
{
	int stop;

	pthread_mutex_lock(&b->owner->lock);
	stop = b->owner->stop;
	pthread_mutex_unlock(&b->owner->lock);
	return stop;
}

static int sleep_ms(struct hc_modbus_bus *b, int ms)
{
	struct timespec t;

	if (ms <= 0)
		return 0;
	t = hc_clock_mono_ts();
	hc_clock_ts_add_ns(&t, (int64_t)ms * 1000000);
	return sleep_until(b, &t);
}

/* Work on one request: the result under construction and its sensor. */
struct job {
	struct hc_modbus_bus *b;
	const struct hc_sensor_cfg *s;
	struct hc_modbus_result *res;
	const char *what; /* the transaction, for messages */
};

static int fail(struct job *j, enum hc_sensor_fault fault, int status, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static int fail(struct job *j, enum hc_sensor_fault fault, int status, const char *fmt, ...)
{
	struct hc_modbus_result *r = j->res;
	va_list ap;
	int n;

	r->fault = fault;
	r->status = status;
	n = snprintf(r->msg, sizeof(r->msg), "sensor '%s' (bus '%s', %s, unit %d): ", j->s->name,
		     j->b->cfg.name, j->b->endpoint, j->s->unit_id);
	if (n < 0 || (size_t)n >= sizeof(r->msg))
		return status;
	va_start(ap, fmt);
	vsnprintf(r->msg + n, sizeof(r->msg) - (size_t)n, fmt, ap);
	va_end(ap);
	return status;
}

static void bus_close(struct hc_modbus_bus *b)
{
	if (b->ctx) {
		modbus_close(b->ctx);
		modbus_free(b->ctx);
		b->ctx = NULL;
	}
	b->connected = 0;
}

static void set_timeout(modbus_t *ctx, int ms, int (*set)(modbus_t *, uint32_t, uint32_t))
{
	set(ctx, (uint32_t)(ms / 1000), (uint32_t)(ms % 1000) * 1000);
}

static void stats_add(struct hc_modbus_bus *b, uint64_t *counter)
{
	pthread_mutex_lock(&b->owner->lock);
	(*counter)++;
	b->stats.connected = b->connected;
	b->stats.backoff_ms = b->backoff_ms;
	pthread_mutex_unlock(&b->owner->lock);
}

static int open_ctx(struct hc_modbus_bus *b, const char **step)
{
	const struct hc_modbus_bus_cfg *c = &b->cfg;
	static const char parity[] = {'N', 'E', 'O'};

	*step = "cannot set up libmodbus";
	if (c->type == HC_BUS_TCP) {
		char port[16];
		snprintf(port, sizeof(port), "%d", c->port);
		b->ctx = modbus_new_tcp_pi(c->host, port);
	} else {
		b->ctx = modbus_new_rtu(c->device, c->baud, parity[c->parity], c->data_bits,
					c->stop_bits);
	}
	if (!b->ctx)
		return -errno;
	set_timeout(b->ctx, c->response_timeout_ms, modbus_set_response_timeout);
	set_timeout(b->ctx, c->byte_timeout_ms, modbus_set_byte_timeout);
	*step = c->type == HC_BUS_TCP ? "cannot connect" : "cannot open the serial port";
	if (modbus_connect(b->ctx) < 0)
		return -errno;
	if (c->type == HC_BUS_RTU) {
		*step = "cannot put the port in RS-485 mode";
		if (c->rs485 && modbus_rtu_set_serial_mode(b->ctx, MODBUS_RTU_RS485) < 0)
			return -errno;
		*step = "cannot set the RTS mode";
		if (c->rts != HC_RTS_NONE) {
			if (modbus_rtu_set_rts(b->ctx, c->rts == HC_RTS_UP
							   ? MODBUS_RTU_RTS_UP
							   : MODBUS_RTU_RTS_DOWN) < 0)
				return -errno;
			if (c->rts_delay_us >= 0 &&
			    modbus_rtu_set_rts_delay(b->ctx, c->rts_delay_us) < 0)
				return -errno;
		}
	}
	return 0;
}

/* Make sure the bus is open, waiting out the backoff of an earlier failure first. */
static int bus_connect(struct job *j)
{
	struct hc_modbus_bus *b = j->b;
	struct timespec t;
	const char *step;
	int rc;

	if (b->connected)
		return 0;
	t = hc_clock_mono_ts();
	if (hc_clock_ts_ns(&t) < hc_clock_ts_ns(&b->next_connect)) {
		rc = sleep_until(b, &b->next_connect);
		if (rc < 0)
			return fail(j, HC_SENSOR_E_CONNECT, rc, "%s: shutting down", j->what);
	}
	rc = open_ctx(b, &step);
	if (rc < 0) {
		bus_close(b);
		b->next_connect = hc_clock_mono_ts();
		hc_clock_ts_add_ns(&b->next_connect, (int64_t)b->backoff_ms * 1000000);
		fail(j, HC_SENSOR_E_CONNECT, rc, "%s: %s: %s (next attempt in %d ms)", j->what,
		     step, modbus_strerror(-rc), b->backoff_ms);
		b->backoff_ms = b->backoff_ms * 2 > b->cfg.reconnect_backoff_max_ms
				    ? b->cfg.reconnect_backoff_max_ms
				    : b->backoff_ms * 2;
		stats_add(b, &b->stats.connect_failures);
		return rc;
	}
	b->connected = 1;
	b->backoff_ms = b->cfg.reconnect_backoff_ms;
	stats_add(b, &b->stats.connects);
	return 0;
}

/* Discard what the line carries until it has been quiet for one response timeout: a device
 * that answers late (or a reply broken by noise) must not be read as the next reply. */
static void rtu_drain(struct hc_modbus_bus *b)
{
	struct pollfd p = {.fd = modbus_get_socket(b->ctx), .events = POLLIN};
	uint8_t junk[256];

	while (poll(&p, 1, b->cfg.response_timeout_ms) > 0)
		if (read(p.fd, junk, sizeof(junk)) <= 0)
			break;
}

enum xfer_kind { XFER_REGS, XFER_INPUT_BIT, XFER_READ_COIL, XFER_WRITE_COIL };

/* One Modbus transaction with retries. regs/bit receive the answer. */
static int transact(struct job *j, enum xfer_kind kind, int addr, int n, uint16_t *regs,
		    uint8_t *bit, int value)
{
	struct hc_modbus_bus *b = j->b;
	int attempts = b->cfg.retries + 1;
	int a, rc = 0;

	for (a = 0; a < attempts; a++) {
		int e, exc;

		if (a > 0) {
			if (stopping(b))
				return fail(j, HC_SENSOR_E_CONNECT, -ECANCELED, "%s: shutting down",
					    j->what);
			stats_add(b, &b->stats.retries);
		}
		rc = bus_connect(j);
		if (rc == -ECANCELED)
			return rc;
		if (rc < 0)
			continue;
		modbus_set_slave(b->ctx, j->s->unit_id);
		if (b->cfg.type == HC_BUS_RTU)
			modbus_flush(b->ctx); /* stray bytes since the last reply */
		j->res->transactions++;
		stats_add(b, &b->stats.transactions);
		switch (kind) {
		case XFER_REGS:
			rc = j->s->reg == HC_REG_HOLDING
				 ? modbus_read_registers(b->ctx, addr, n, regs)
				 : modbus_read_input_registers(b->ctx, addr, n, regs);
			break;
		case XFER_INPUT_BIT:
			rc = modbus_read_input_bits(b->ctx, addr, 1, bit);
			break;
		case XFER_READ_COIL:
			rc = modbus_read_bits(b->ctx, addr, 1, bit);
			break;
		case XFER_WRITE_COIL:
			rc = modbus_write_bit(b->ctx, addr, value);
			break;
		}
		if (rc >= 0) {
			j->res->status = 0;
			j->res->fault = HC_SENSOR_OK;
			j->res->exception = 0;
			j->res->msg[0] = '\0';
			return 0;
		}
		e = errno;
		exc = hc_modbus_errno_exception(e);
		if (exc) {
			stats_add(b, &b->stats.exceptions);
			j->res->exception = exc;
			fail(j, HC_SENSOR_E_EXCEPTION, -e, "%s: exception %d (%s): %s", j->what,
			     exc, hc_modbus_exception_name(exc), modbus_strerror(e));
			/* "busy" and "acknowledge" say: ask again later (after the first
			 * reconnect backoff, a pause the user has already chosen) */
			if ((exc == MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY ||
			     exc == MODBUS_EXCEPTION_ACKNOWLEDGE) &&
			    a + 1 < attempts) {
				if (sleep_ms(b, b->cfg.reconnect_backoff_ms) < 0)
					return -ECANCELED;
				continue;
			}
			return -e;
		}
		if (e == ETIMEDOUT) {
			stats_add(b, &b->stats.timeouts);
			fail(j, HC_SENSOR_E_TIMEOUT, -e,
			     "%s: no reply within %d ms (response_timeout_ms) after %d attempt%s",
			     j->what, b->cfg.response_timeout_ms, a + 1, a ? "s" : "");
			/* A late reply must not be taken for the next one: TCP drops the
			 * connection, RTU waits for the line to go quiet. */
			if (b->cfg.type == HC_BUS_TCP)
				bus_close(b);
			else
				rtu_drain(b);
			continue;
		}
		if (e >= EMBBADCRC && e <= EMBBADSLAVE) {
			fail(j, HC_SENSOR_E_PROTOCOL, -e, "%s: %s (attempt %d)", j->what,
			     modbus_strerror(e), a + 1);
			if (b->cfg.type == HC_BUS_TCP)
				bus_close(b);
			else
				rtu_drain(b);
			continue;
		}
		/* the connection broke (reset, closed by the peer, port gone): reopen at once */
		fail(j, HC_SENSOR_E_PROTOCOL, -e, "%s: connection lost: %s (attempt %d)", j->what,
		     modbus_strerror(e), a + 1);
		bus_close(b);
	}
	return j->res->status < 0 ? j->res->status : -EIO;
}

static void do_sample(struct job *j, int samples)
{
	const struct hc_sensor_cfg *s = j->s;
	int words = hc_reg_type_words(s->fmt.type);
	double v[HC_SENSOR_SAMPLES_MAX];
	int idx = (int)(s - j->b->owner->cfg.sensor);
	const char *what = j->b->owner->what_regs[idx];
	int i, rc;

	for (i = 0; i < samples; i++) {
		struct hc_sensor_reading rd;
		uint16_t regs[2];
		uint8_t bit = 0;

		if (i > 0 && sleep_ms(j->b, s->sample_interval_ms) < 0) {
			fail(j, HC_SENSOR_E_CONNECT, -ECANCELED, "sample: shutting down");
			return;
		}
		if (s->in_range_input >= 0) {
			j->what = j->b->owner->what_in_range[idx];
			if (transact(j, XFER_INPUT_BIT, s->in_range_input, 1, NULL, &bit, 0) < 0)
				return;
			if (!bit) {
				fail(j, HC_SENSOR_E_NOT_IN_RANGE, -ERANGE,
				     "discrete input %d says the reading is not valid (probe not "
				     "in range), reading %d of %d",
				     s->in_range_input, i + 1, samples);
				return;
			}
		}
		j->what = what;
		if (transact(j, XFER_REGS, s->address, words, regs, NULL, 0) < 0)
			return;
		rc = hc_sensor_decode(s, regs, &rd);
		if (rc == -EDOM) {
			fail(j, HC_SENSOR_E_INVALID, rc, "%s: the value is %g: no valid reading",
			     what, rd.raw);
			return;
		}
		if (rc == -ERANGE) {
			fail(j, HC_SENSOR_E_STROKE, rc,
			     "%s: reading %.6f mm (raw %g) is outside the stroke %.6f..%.6f mm",
			     what, rd.device_m * 1e3, rd.raw, s->stroke_min * 1e3,
			     (s->stroke_min + s->stroke) * 1e3);
			return;
		}
		v[i] = rd.m;
		j->res->sample.n = i + 1;
	}
	rc = hc_sensor_stats(v, samples, s->direction, s->spread_limit, &j->res->sample);
	if (rc == -ERANGE)
		fail(j, HC_SENSOR_E_SPREAD, rc,
		     "%d readings spread over %.6f mm (min %.6f, max %.6f), more than "
		     "spread_limit_m = %.6f mm",
		     samples, j->res->sample.spread * 1e3, j->res->sample.min * 1e3,
		     j->res->sample.max * 1e3, s->spread_limit * 1e3);
}

#define PROBE_POLL_MS 10 /* between reads of probe_state while the probe travels */

/* Read probe_state until it reads on or probe_timeout_ms has passed since the coil was
 * written (at t0). 0 when read back; a negative errno with the result failed otherwise. */
static int probe_read_back(struct job *j, int on, int64_t t0_ns)
{
	const struct hc_sensor_cfg *s = j->s;
	int coil = s->probe_state_kind == HC_PROBE_STATE_COIL;
	int64_t end = t0_ns + (int64_t)s->probe_timeout_ms * 1000000;
	char what[64];
	uint8_t bit = 0;
	int rc;

	snprintf(what, sizeof(what), "read %s %d (probe state)", coil ? "coil" : "discrete input",
		 s->probe_state);
	j->what = what;
	for (;;) {
		rc = transact(j, coil ? XFER_READ_COIL : XFER_INPUT_BIT, s->probe_state, 1, NULL,
			      &bit, 0);
		if (rc < 0)
			return rc;
		if (!!bit == on)
			return 0;
		if (hc_clock_mono_ns() >= end)
			break;
		if (sleep_ms(j->b, PROBE_POLL_MS) < 0)
			return fail(j, HC_SENSOR_E_CONNECT, -ECANCELED, "%s: shutting down", what);
	}
	/* the daemon passes the whole text on (hc_cycle.h, HC_CYCLE_TEXT_MAX) */
	return fail(j, HC_SENSOR_E_PROBE, -ETIMEDOUT,
		    "probe not read back %s within %.1f s: %s %d reads %d",
		    on ? "extended" : "retracted", s->probe_timeout_ms / 1e3,
		    coil ? "coil" : "discrete input", s->probe_state, bit);
}

static void do_coil(struct job *j, int on)
{
	int64_t t0;
	char what[64];

	snprintf(what, sizeof(what), "write coil %d = %d (%s probe)", j->s->extend_coil, on,
		 on ? "extend" : "retract");
	j->what = what;
	t0 = hc_clock_mono_ns();
	if (transact(j, XFER_WRITE_COIL, j->s->extend_coil, 1, NULL, NULL, on) < 0)
		return;
	if (j->s->probe_state >= 0 && probe_read_back(j, on, t0) < 0)
		return;
	j->what = what;
	if (sleep_ms(j->b, j->s->extend_settle_ms) < 0)
		fail(j, HC_SENSOR_E_CONNECT, -ECANCELED, "%s: shutting down", what);
}

static void run(struct hc_modbus_bus *b, const struct hc_modbus_request *req,
		struct hc_modbus_result *res)
{
	struct job j = {.b = b, .s = &b->owner->cfg.sensor[req->sensor], .res = res, .what = ""};

	memset(res, 0, sizeof(*res));
	res->tag = req->tag;
	res->sensor = req->sensor;
	res->op = req->op;
	res->t_start = hc_clock_mono_ts();
	if (req->op == HC_MODBUS_SAMPLE)
		do_sample(&j, req->samples > 0 ? req->samples : j.s->samples);
	else
		do_coil(&j, req->op == HC_MODBUS_EXTEND);
	res->t_end = hc_clock_mono_ts();
}

static void *bus_main(void *arg)
{
	struct hc_modbus_bus *b = arg;
	struct hc_modbus *m = b->owner;
	struct hc_modbus_result res;

	for (;;) {
		struct hc_modbus_request req;
		uint64_t one = 1;

		pthread_mutex_lock(&m->lock);
		while (!m->stop && b->count == 0)
			pthread_cond_wait(&b->cond, &m->lock);
		if (m->stop) {
			pthread_mutex_unlock(&m->lock);
			break;
		}
		req = b->queue[b->head];
		b->head = (b->head + 1) % HC_MODBUS_QUEUE_DEPTH;
		b->count--;
		b->stats.requests++;
		pthread_mutex_unlock(&m->lock);

		run(b, &req, &res);

		pthread_mutex_lock(&m->lock);
		m->done[(m->done_head + m->done_count) % m->done_cap] = res;
		m->done_count++;
		b->stats.connected = b->connected;
		b->stats.backoff_ms = b->backoff_ms;
		pthread_mutex_unlock(&m->lock);
		/* after the unlock, so that the woken caller does not find the lock taken. The
		 * counter is zeroed only under the lock with no result waiting, and every result
		 * is written after it was queued: results never wait with the counter at zero; a
		 * counter left nonzero with none waiting is a spurious wake-up (result gives 0) */
		if (write(m->efd, &one, sizeof(one)) < 0) {
			/* cannot fail for a counter far below its limit */
		}
	}
	bus_close(b);
	return NULL;
}

static void name_transactions(struct hc_modbus *m, int i)
{
	const struct hc_sensor_cfg *s = &m->cfg.sensor[i];
	int words = hc_reg_type_words(s->fmt.type);

	if (words > 1)
		snprintf(m->what_regs[i], sizeof(m->what_regs[i]), "read %s registers %d-%d",
			 hc_reg_kind_name(s->reg), s->address, s->address + words - 1);
	else
		snprintf(m->what_regs[i], sizeof(m->what_regs[i]), "read %s register %d",
			 hc_reg_kind_name(s->reg), s->address);
	snprintf(m->what_in_range[i], sizeof(m->what_in_range[i]),
		 "read discrete input %d (in range)", s->in_range_input);
}

static void endpoint(struct hc_modbus_bus *b)
{
	const struct hc_modbus_bus_cfg *c = &b->cfg;
	static const char parity[] = {'N', 'E', 'O'};

	if (c->type == HC_BUS_TCP)
		snprintf(b->endpoint, sizeof(b->endpoint), "tcp %s:%d", c->host, c->port);
	else
		snprintf(b->endpoint, sizeof(b->endpoint), "rtu %s %d %d%c%d", c->device, c->baud,
			 c->data_bits, parity[c->parity], c->stop_bits);
}

struct hc_modbus *hc_modbus_create(const struct hc_sensors_cfg *cfg, struct hc_error *err)
{
	struct hc_modbus *m = calloc(1, sizeof(*m));
	pthread_condattr_t ca;
	sigset_t all, old;
	int i, rc;

	if (!m) {
		hc_error_set(err, -ENOMEM, "modbus: out of memory");
		return NULL;
	}
	m->cfg = *cfg;
	m->efd = -1;
	for (i = 0; i < cfg->n_sensors && i < HC_SENSOR_MAX; i++)
		name_transactions(m, i);
	pthread_mutex_init(&m->lock, NULL);
	pthread_condattr_init(&ca);
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	for (i = 0; i < HC_MODBUS_BUS_MAX; i++)
		pthread_cond_init(&m->bus[i].cond, &ca);
	pthread_condattr_destroy(&ca);
	m->done_cap = cfg->n_buses * (HC_MODBUS_QUEUE_DEPTH + 1);
	if (m->done_cap < 1)
		m->done_cap = 1;
	m->done = calloc((size_t)m->done_cap, sizeof(*m->done));
	m->efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (!m->done || m->efd < 0) {
		hc_error_set(err, m->done ? -errno : -ENOMEM, "modbus: cannot set up: %s",
			     m->done ? strerror(errno) : "out of memory");
		hc_modbus_destroy(m);
		return NULL;
	}
	/* the threads must not take the daemon's signals (they come through its signalfd) */
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	for (i = 0; i < cfg->n_buses; i++) {
		struct hc_modbus_bus *b = &m->bus[i];
		pthread_attr_t attr;
		char tname[16];

		b->owner = m;
		b->index = i;
		b->cfg = cfg->bus[i];
		b->backoff_ms = b->cfg.reconnect_backoff_ms;
		endpoint(b);
		rc = pthread_attr_init(&attr);
		if (!rc) {
			/* small: with mlockall the default 8 MiB would all be locked resident */
			pthread_attr_setstacksize(&attr, HC_MODBUS_STACK);
			rc = pthread_create(&b->thread, &attr, bus_main, b);
			pthread_attr_destroy(&attr);
		}
		if (rc) {
			pthread_sigmask(SIG_SETMASK, &old, NULL);
			hc_error_set(err, -rc, "modbus bus '%s': cannot start its thread: %s",
				     b->cfg.name, strerror(rc));
			hc_modbus_destroy(m);
			return NULL;
		}
		b->started = 1;
		snprintf(tname, sizeof(tname), "mb-%s", b->cfg.name);
		pthread_setname_np(b->thread, tname);
	}
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	return m;
}

void hc_modbus_destroy(struct hc_modbus *m)
{
	int i;

	if (!m)
		return;
	pthread_mutex_lock(&m->lock);
	m->stop = 1;
	for (i = 0; i < HC_MODBUS_BUS_MAX; i++)
		pthread_cond_broadcast(&m->bus[i].cond);
	pthread_mutex_unlock(&m->lock);
	for (i = 0; i < HC_MODBUS_BUS_MAX; i++) {
		if (m->bus[i].started)
			pthread_join(m->bus[i].thread, NULL);
		pthread_cond_destroy(&m->bus[i].cond);
	}
	pthread_mutex_destroy(&m->lock);
	if (m->efd >= 0)
		close(m->efd);
	free(m->done);
	free(m);
}

int hc_modbus_fd(const struct hc_modbus *m)
{
	return m->efd;
}

const struct hc_sensors_cfg *hc_modbus_cfg(const struct hc_modbus *m)
{
	return &m->cfg;
}

int hc_modbus_submit(struct hc_modbus *m, const struct hc_modbus_request *req)
{
	const struct hc_sensor_cfg *s;
	struct hc_modbus_bus *b;
	int rc = 0;

	if (req->sensor < 0 || req->sensor >= m->cfg.n_sensors ||
	    (unsigned)req->op > HC_MODBUS_RETRACT || req->samples < 0 ||
	    req->samples > HC_SENSOR_SAMPLES_MAX)
		return -EINVAL;
	s = &m->cfg.sensor[req->sensor];
	if (req->op != HC_MODBUS_SAMPLE && s->extend_coil < 0)
		return -ENOTSUP;
	b = &m->bus[s->bus];
	pthread_mutex_lock(&m->lock);
	if (b->count == HC_MODBUS_QUEUE_DEPTH || m->outstanding == m->done_cap) {
		rc = -EAGAIN;
	} else {
		b->queue[(b->head + b->count) % HC_MODBUS_QUEUE_DEPTH] = *req;
		b->count++;
		m->outstanding++;
	}
	pthread_mutex_unlock(&m->lock);
	/* after the unlock: a bus thread woken under the lock would only block again on it */
	if (rc == 0)
		pthread_cond_signal(&b->cond);
	return rc;
}

int hc_modbus_result(struct hc_modbus *m, struct hc_modbus_result *res)
{
	int got = 0;

	pthread_mutex_lock(&m->lock);
	if (m->done_count > 0) {
		*res = m->done[m->done_head];
		m->done_head = (m->done_head + 1) % m->done_cap;
		m->done_count--;
		m->outstanding--;
		got = 1;
	}
	if (m->done_count == 0) {
		uint64_t v;
		if (read(m->efd, &v, sizeof(v)) < 0) {
			/* EAGAIN: already zero */
		}
	}
	pthread_mutex_unlock(&m->lock);
	return got;
}

int hc_modbus_wait(struct hc_modbus *m, struct hc_modbus_result *res, int timeout_ms)
{
	int64_t end = hc_clock_mono_ns() + (int64_t)(timeout_ms < 0 ? 0 : timeout_ms) * 1000000;

	for (;;) {
		struct pollfd p = {.fd = m->efd, .events = POLLIN};
		int left = -1;

		if (hc_modbus_result(m, res))
			return 1;
		if (timeout_ms >= 0) {
			left = (int)((end - hc_clock_mono_ns()) / 1000000);
			if (left <= 0)
				return 0;
		}
		if (poll(&p, 1, left) < 0 && errno != EINTR)
			return -errno;
	}
}

int hc_modbus_bus_stats(struct hc_modbus *m, int bus, struct hc_modbus_bus_stats *out)
{
	if (bus < 0 || bus >= m->cfg.n_buses)
		return -EINVAL;
	pthread_mutex_lock(&m->lock);
	*out = m->bus[bus].stats;
	pthread_mutex_unlock(&m->lock);
	return 0;
}
