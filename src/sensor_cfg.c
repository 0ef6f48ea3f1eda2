/* [modbus NAME] and [sensor NAME] as config tables, with the checks a table cannot express: the
 * sensor's bus exists, RTU unit ids, register widths, a spread limit when samples > 1. */
#include <headcal/hc_sensor.h>

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const char *const bus_type_names[] = {"tcp", "rtu", NULL};
static const char *const parity_names[] = {"none", "even", "odd", NULL};
static const char *const rts_names[] = {"none", "up", "down", NULL};
static const char *const reg_kind_names[] = {"holding", "input", NULL};
static const char *const reg_type_names[] = {"int16", "uint16", "int32", "uint32", "float32", NULL};
/* "big" and "little" are the names most manuals use for ABCD and CDAB. */
static const char *const order_names[] = {"ABCD", "CDAB", "BADC", "DCBA", "big", "little", NULL};
static const char *const axis_names[] = {"x", "y", NULL};

#define BUS(f) offsetof(struct hc_modbus_bus_cfg, f)

static const struct hc_cfg_key bus_keys[] = {
    {.name = "type",
     .type = HC_CFG_ENUM,
     .offset = BUS(type),
     .choices = bus_type_names,
     .required = 1,
     .present_offset = NOKEY,
     .help = "tcp | rtu"},
    {.name = "response_timeout_ms",
     .type = HC_CFG_INT,
     .offset = BUS(response_timeout_ms),
     .def = 1000,
     .min = 1,
     .max = 60000,
     .present_offset = NOKEY,
     .help = "wait for a reply, ms (libmodbus's own default of 500 is too short for many "
	     "gauges)"},
    {.name = "byte_timeout_ms",
     .type = HC_CFG_INT,
     .offset = BUS(byte_timeout_ms),
     .def = 100,
     .min = 0,
     .max = 60000,
     .present_offset = NOKEY,
     .help = "wait between bytes of a reply, ms; 0: the whole reply within the response "
	     "timeout"},
    {.name = "retries",
     .type = HC_CFG_INT,
     .offset = BUS(retries),
     .def = 2,
     .min = 0,
     .max = 100,
     .present_offset = NOKEY,
     .help = "extra attempts of a transaction after a timeout or I/O error"},
    {.name = "reconnect_backoff_ms",
     .type = HC_CFG_INT,
     .offset = BUS(reconnect_backoff_ms),
     .def = 100,
     .min = 1,
     .max = 600000,
     .present_offset = NOKEY,
     .help = "first wait before reopening a lost connection, ms (doubles each failure)"},
    {.name = "reconnect_backoff_max_ms",
     .type = HC_CFG_INT,
     .offset = BUS(reconnect_backoff_max_ms),
     .def = 5000,
     .min = 1,
     .max = 600000,
     .present_offset = NOKEY,
     .help = "largest wait between reconnect attempts, ms"},
};

static const struct hc_cfg_key tcp_keys[] = {
    {.name = "host",
     .type = HC_CFG_STRING,
     .offset = BUS(host),
     .size = 256,
     .required = 1,
     .present_offset = NOKEY,
     .help = "address or name of the Modbus TCP device or gateway"},
    {.name = "port",
     .type = HC_CFG_INT,
     .offset = BUS(port),
     .def = 502,
     .min = 1,
     .max = 65535,
     .present_offset = NOKEY,
     .help = "TCP port"},
};

static const struct hc_cfg_key rtu_keys[] = {
    {.name = "device",
     .type = HC_CFG_STRING,
     .offset = BUS(device),
     .size = 256,
     .required = 1,
     .present_offset = NOKEY,
     .help = "serial device, e.g. /dev/ttyUSB0"},
    {.name = "baud",
     .type = HC_CFG_INT,
     .offset = BUS(baud),
     .def = 19200,
     .min = 50,
     .max = 4000000,
     .present_offset = NOKEY,
     .help = "bit rate"},
    {.name = "parity",
     .type = HC_CFG_ENUM,
     .offset = BUS(parity),
     .choices = parity_names,
     .def = HC_PARITY_EVEN,
     .present_offset = NOKEY,
     .help = "none | even | odd (Modbus's default is even)"},
    {.name = "data_bits",
     .type = HC_CFG_INT,
     .offset = BUS(data_bits),
     .def = 8,
     .min = 5,
     .max = 8,
     .present_offset = NOKEY,
     .help = "5..8 (RTU uses 8)"},
    {.name = "stop_bits",
     .type = HC_CFG_INT,
     .offset = BUS(stop_bits),
     .def = 1,
     .min = 1,
     .max = 2,
     .present_offset = NOKEY,
     .help = "1 | 2"},
    {.name = "rs485",
     .type = HC_CFG_BOOL,
     .offset = BUS(rs485),
     .def = 0,
     .present_offset = NOKEY,
     .help = "put the port in RS-485 mode (the driver drives the transmitter)"},
    {.name = "rts",
     .type = HC_CFG_ENUM,
     .offset = BUS(rts),
     .choices = rts_names,
     .def = HC_RTS_NONE,
     .present_offset = NOKEY,
     .help = "none | up | down: RTS level libmodbus sets while sending (adapters without "
	     "automatic direction control)"},
    {.name = "rts_delay_us",
     .type = HC_CFG_INT,
     .offset = BUS(rts_delay_us),
     .def = -1,
     .min = -1,
     .max = 1000000,
     .present_offset = NOKEY,
     .help = "delay before and after the RTS change, us; -1: one character time"},
};

/* Sensor keys go into this staging struct, then are checked and copied. */
struct sensor_stage {
	char bus[HC_SENSOR_NAME_MAX];
	int unit_id, reg, address, type, order, has_order;
	double scale, offset;
	int axis, direction;
	double stroke, stroke_min;
	int extend_coil, extend_settle_ms, in_range_input, samples;
	double spread_limit;
	int sample_interval_ms;
	int has_spread;
};

#define SEN(f) offsetof(struct sensor_stage, f)

static const struct hc_cfg_key sensor_keys[] = {
    {.name = "bus",
     .type = HC_CFG_STRING,
     .offset = SEN(bus),
     .size = HC_SENSOR_NAME_MAX,
     .required = 1,
     .present_offset = NOKEY,
     .help = "name of a [modbus NAME] section"},
    {.name = "unit_id",
     .type = HC_CFG_INT,
     .offset = SEN(unit_id),
     .def = 1,
     .min = 0,
     .max = 255,
     .present_offset = NOKEY,
     .help = "Modbus unit (slave) id; rtu: 1..247"},
    {.name = "register",
     .type = HC_CFG_ENUM,
     .offset = SEN(reg),
     .choices = reg_kind_names,
     .def = HC_REG_HOLDING,
     .present_offset = NOKEY,
     .help = "holding | input"},
    {.name = "address",
     .type = HC_CFG_INT,
     .offset = SEN(address),
     .min = 0,
     .max = 65535,
     .required = 1,
     .present_offset = NOKEY,
     .help = "0-based protocol address of the first register (40001 in a manual is 0)"},
    {.name = "type",
     .type = HC_CFG_ENUM,
     .offset = SEN(type),
     .choices = reg_type_names,
     .required = 1,
     .present_offset = NOKEY,
     .help = "int16 | uint16 | int32 | uint32 | float32"},
    {.name = "word_order",
     .type = HC_CFG_ENUM,
     .offset = SEN(order),
     .choices = order_names,
     .def = HC_ORDER_ABCD,
     .present_offset = SEN(has_order),
     .help = "32-bit types: ABCD (big: high word first) | CDAB (little) | BADC | DCBA"},
    {.name = "scale",
     .type = HC_CFG_DOUBLE,
     .offset = SEN(scale),
     .min = -1e6,
     .max = 1e6,
     .required = 1,
     .present_offset = NOKEY,
     .help = "metres per count (per unit for float32)"},
    {.name = "offset_m",
     .type = HC_CFG_DOUBLE,
     .offset = SEN(offset),
     .def = 0,
     .min = -100,
     .max = 100,
     .present_offset = NOKEY,
     .help = "added to the scaled value, m"},
    {.name = "axis",
     .type = HC_CFG_ENUM,
     .offset = SEN(axis),
     .choices = axis_names,
     .required = 1,
     .present_offset = NOKEY,
     .help = "base axis the sensor measures along"},
    {.name = "direction",
     .type = HC_CFG_INT,
     .offset = SEN(direction),
     .def = 1,
     .min = -1,
     .max = 1,
     .present_offset = NOKEY,
     .help = "1: the reading grows along +axis; -1: against it"},
    {.name = "stroke_m",
     .type = HC_CFG_DOUBLE,
     .offset = SEN(stroke),
     .min = 1e-6,
     .max = 10,
     .required = 1,
     .present_offset = NOKEY,
     .help = "measuring travel, m"},
    {.name = "stroke_min_m",
     .type = HC_CFG_DOUBLE,
     .offset = SEN(stroke_min),
     .def = 0,
     .min = -10,
     .max = 10,
     .present_offset = NOKEY,
     .help = "scaled reading (before offset_m) at the start of travel, m"},
    {.name = "extend_coil",
     .type = HC_CFG_INT,
     .offset = SEN(extend_coil),
     .def = -1,
     .min = 0,
     .max = 65535,
     .present_offset = NOKEY,
     .help = "coil address that extends the probe; leave out when there is none"},
    {.name = "extend_settle_ms",
     .type = HC_CFG_INT,
     .offset = SEN(extend_settle_ms),
     .def = 0,
     .min = 0,
     .max = 60000,
     .present_offset = NOKEY,
     .help = "wait after moving the probe before reading, ms"},
    {.name = "in_range_input",
     .type = HC_CFG_INT,
     .offset = SEN(in_range_input),
     .def = -1,
     .min = 0,
     .max = 65535,
     .present_offset = NOKEY,
     .help = "discrete input that is 1 while the reading is valid; leave out when none"},
    {.name = "samples",
     .type = HC_CFG_INT,
     .offset = SEN(samples),
     .def = 1,
     .min = 1,
     .max = HC_SENSOR_SAMPLES_MAX,
     .present_offset = NOKEY,
     .help = "readings averaged per measurement"},
    {.name = "spread_limit_m",
     .type = HC_CFG_DOUBLE,
     .offset = SEN(spread_limit),
     .def = 0,
     .min = 1e-9,
     .max = 1,
     .present_offset = SEN(has_spread),
     .help = "largest max - min of the readings, m (required when samples > 1)"},
    {.name = "sample_interval_ms",
     .type = HC_CFG_INT,
     .offset = SEN(sample_interval_ms),
     .def = 0,
     .min = 0,
     .max = 60000,
     .present_offset = NOKEY,
     .help = "pause between the readings of one measurement, ms"},
};

static int key_line(struct hc_ini *ini, int sec, const char *key)
{
	int line = hc_ini_section_line(ini, sec);
	hc_ini_get(ini, sec, key, &line);
	return line;
}

static int check_name(struct hc_ini *ini, int sec, const char *kind, const char *name,
		      struct hc_error *err)
{
	const char *p;

	if (!*name)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] needs a name: [%s NAME]",
				    hc_ini_name(ini), hc_ini_section_line(ini, sec), kind, kind);
	if (strlen(name) >= HC_SENSOR_NAME_MAX)
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [%s %s]: name is longer than %d characters",
				    hc_ini_name(ini), hc_ini_section_line(ini, sec), kind, name,
				    HC_SENSOR_NAME_MAX - 1);
	for (p = name; *p; p++)
		if (!isalnum((unsigned char)*p) && *p != '_' && *p != '-')
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [%s %s]: use letters, digits, '_' or '-' in the "
			    "name",
			    hc_ini_name(ini), hc_ini_section_line(ini, sec), kind, name);
	return 0;
}

/* A key of the other bus type gets a message that says so, not "unknown key". */
static int wrong_type_keys(struct hc_ini *ini, int sec, const char *secname, int type,
			   struct hc_error *err)
{
	const struct hc_cfg_key *other = type == HC_BUS_TCP ? rtu_keys : tcp_keys;
	size_t n = type == HC_BUS_TCP ? N(rtu_keys) : N(tcp_keys);
	size_t k;

	for (k = 0; k < n; k++) {
		int line;
		if (hc_ini_get(ini, sec, other[k].name, &line))
			return hc_error_set(
			    err, -EINVAL, "%s:%d: [%s] %s is for %s buses; this bus is %s",
			    hc_ini_name(ini), line, secname, other[k].name,
			    type == HC_BUS_TCP ? "rtu" : "tcp", bus_type_names[type]);
	}
	return 0;
}

static int parse_bus(struct hc_ini *ini, int sec, const char *name, struct hc_modbus_bus_cfg *b,
		     const struct hc_sensors_cfg *out, struct hc_error *err)
{
	const char *secname = hc_ini_section_name(ini, sec);
	int rc, i;

	memset(b, 0, sizeof(*b));
	rc = check_name(ini, sec, "modbus", name, err);
	if (rc < 0)
		return rc;
	snprintf(b->name, sizeof(b->name), "%s", name);
	b->line = hc_ini_section_line(ini, sec);
	rc = hc_cfg_apply(ini, sec, secname, bus_keys, N(bus_keys), b, err);
	if (rc < 0)
		return rc;
	rc = wrong_type_keys(ini, sec, secname, b->type, err);
	if (rc < 0)
		return rc;
	if (b->type == HC_BUS_TCP) {
		rc = hc_cfg_apply(ini, sec, secname, tcp_keys, N(tcp_keys), b, err);
		if (rc == 0 && !b->host[0])
			rc = hc_error_set(err, -EINVAL, "%s:%d: [%s] host is empty",
					  hc_ini_name(ini), key_line(ini, sec, "host"), secname);
	} else {
		rc = hc_cfg_apply(ini, sec, secname, rtu_keys, N(rtu_keys), b, err);
		if (rc == 0 && !b->device[0])
			rc = hc_error_set(err, -EINVAL, "%s:%d: [%s] device is empty",
					  hc_ini_name(ini), key_line(ini, sec, "device"), secname);
		if (rc == 0 && b->data_bits != 8 && b->data_bits != 7)
			rc =
			    hc_error_set(err, -EINVAL,
					 "%s:%d: [%s] data_bits = %d: Modbus RTU uses 8 (7 only on "
					 "odd devices)",
					 hc_ini_name(ini), key_line(ini, sec, "data_bits"), secname,
					 b->data_bits);
		for (i = 0; rc == 0 && i < out->n_buses; i++)
			if (out->bus[i].type == HC_BUS_RTU &&
			    !strcmp(out->bus[i].device, b->device))
				rc = hc_error_set(err, -EINVAL,
						  "%s:%d: [%s] device %s is already bus '%s' (line "
						  "%d); put its sensors on that bus",
						  hc_ini_name(ini), key_line(ini, sec, "device"),
						  secname, b->device, out->bus[i].name,
						  out->bus[i].line);
	}
	if (rc < 0)
		return rc;
	if (b->reconnect_backoff_max_ms < b->reconnect_backoff_ms)
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [%s] reconnect_backoff_max_ms = %d is below "
				    "reconnect_backoff_ms = %d",
				    hc_ini_name(ini),
				    key_line(ini, sec, "reconnect_backoff_max_ms"), secname,
				    b->reconnect_backoff_max_ms, b->reconnect_backoff_ms);
	return 0;
}

static int parse_sensor(struct hc_ini *ini, int sec, const char *name, struct hc_sensor_cfg *s,
			const struct hc_sensors_cfg *out, struct hc_error *err)
{
	const char *file = hc_ini_name(ini), *secname = hc_ini_section_name(ini, sec);
	struct sensor_stage c = {0};
	const struct hc_modbus_bus_cfg *b;
	int rc, words;

	memset(s, 0, sizeof(*s));
	rc = check_name(ini, sec, "sensor", name, err);
	if (rc < 0)
		return rc;
	rc = hc_cfg_apply(ini, sec, secname, sensor_keys, N(sensor_keys), &c, err);
	if (rc < 0)
		return rc;
	s->bus = hc_sensor_cfg_find_bus(out, c.bus);
	if (s->bus < 0)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] bus = %s: there is no [modbus %s]",
				    file, key_line(ini, sec, "bus"), secname, c.bus, c.bus);
	b = &out->bus[s->bus];
	if (b->type == HC_BUS_RTU && (c.unit_id < 1 || c.unit_id > 247))
		return hc_error_set(
		    err, -ERANGE,
		    "%s:%d: [%s] unit_id = %d: an RTU device has an id in 1..247 (0 "
		    "is broadcast, which never answers)",
		    file, key_line(ini, sec, "unit_id"), secname, c.unit_id);
	words = hc_reg_type_words(c.type);
	if (c.has_order && words == 1)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] word_order means nothing for %s",
				    file, key_line(ini, sec, "word_order"), secname,
				    reg_type_names[c.type]);
	if (c.address + words - 1 > 65535)
		return hc_error_set(err, -ERANGE,
				    "%s:%d: [%s] address = %d: a %s needs %d registers, past 65535",
				    file, key_line(ini, sec, "address"), secname, c.address,
				    reg_type_names[c.type], words);
	if (c.scale == 0)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] scale must not be 0", file,
				    key_line(ini, sec, "scale"), secname);
	if (c.direction == 0)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] direction is 1 or -1", file,
				    key_line(ini, sec, "direction"), secname);
	if (c.samples > 1 && !c.has_spread)
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [%s] samples = %d needs spread_limit_m (largest max - "
				    "min accepted)",
				    file, key_line(ini, sec, "samples"), secname, c.samples);
	snprintf(s->name, sizeof(s->name), "%s", name);
	s->unit_id = c.unit_id;
	s->reg = c.reg;
	s->address = c.address;
	s->fmt.type = c.type;
	s->fmt.order = c.order == 4 ? HC_ORDER_ABCD : c.order == 5 ? HC_ORDER_CDAB : c.order;
	s->fmt.scale = c.scale;
	s->fmt.offset = c.offset;
	s->axis = c.axis;
	s->direction = c.direction;
	s->stroke = c.stroke;
	s->stroke_min = c.stroke_min;
	s->extend_coil = c.extend_coil;
	s->extend_settle_ms = c.extend_settle_ms;
	s->in_range_input = c.in_range_input;
	s->samples = c.samples;
	s->spread_limit = c.has_spread ? c.spread_limit : 0;
	s->sample_interval_ms = c.sample_interval_ms;
	s->line = hc_ini_section_line(ini, sec);
	return 0;
}

/* "modbus NAME" -> NAME when the section is of that kind. */
static const char *section_kind(const char *secname, const char *kind)
{
	size_t n = strlen(kind);

	if (strncmp(secname, kind, n) != 0)
		return NULL;
	if (secname[n] == '\0')
		return secname + n;
	if (secname[n] != ' ' && secname[n] != '\t')
		return NULL;
	secname += n;
	while (*secname == ' ' || *secname == '\t')
		secname++;
	return secname;
}

int hc_sensor_cfg_parse(struct hc_ini *ini, struct hc_sensors_cfg *out, struct hc_error *err)
{
	int nsec = hc_ini_section_count(ini);
	int used[HC_MODBUS_BUS_MAX] = {0};
	int sec, rc, i, j;

	memset(out, 0, sizeof(*out));
	/* buses first, so a sensor may come before the bus it names */
	for (sec = 0; sec < nsec; sec++) {
		const char *name = section_kind(hc_ini_section_name(ini, sec), "modbus");
		if (!name)
			continue;
		if (out->n_buses == HC_MODBUS_BUS_MAX)
			return hc_error_set(err, -EINVAL, "%s:%d: at most %d [modbus] buses",
					    hc_ini_name(ini), hc_ini_section_line(ini, sec),
					    HC_MODBUS_BUS_MAX);
		rc = parse_bus(ini, sec, name, &out->bus[out->n_buses], out, err);
		if (rc < 0)
			return rc;
		out->n_buses++;
	}
	for (sec = 0; sec < nsec; sec++) {
		const char *name = section_kind(hc_ini_section_name(ini, sec), "sensor");
		struct hc_sensor_cfg *s;
		if (!name)
			continue;
		if (out->n_sensors == HC_SENSOR_MAX)
			return hc_error_set(err, -EINVAL, "%s:%d: at most %d sensors",
					    hc_ini_name(ini), hc_ini_section_line(ini, sec),
					    HC_SENSOR_MAX);
		s = &out->sensor[out->n_sensors];
		rc = parse_sensor(ini, sec, name, s, out, err);
		if (rc < 0)
			return rc;
		/* the cycle reads one sensor per base axis */
		for (j = 0; j < out->n_sensors; j++)
			if (out->sensor[j].axis == s->axis)
				return hc_error_set(
				    err, -EINVAL,
				    "%s:%d: [sensor %s] axis = %s: sensor '%s' (line "
				    "%d) already measures that axis",
				    hc_ini_name(ini), key_line(ini, sec, "axis"), s->name,
				    hc_axis_name(s->axis), out->sensor[j].name,
				    out->sensor[j].line);
		used[s->bus] = 1;
		out->n_sensors++;
	}
	for (i = 0; i < out->n_buses; i++)
		if (!used[i])
			return hc_error_set(
			    err, -EINVAL, "%s:%d: [modbus %s] has no sensor (bus = %s)",
			    hc_ini_name(ini), out->bus[i].line, out->bus[i].name, out->bus[i].name);
	return 0;
}

int hc_sensor_cfg_find(const struct hc_sensors_cfg *cfg, const char *name)
{
	int i;

	for (i = 0; i < cfg->n_sensors; i++)
		if (!strcmp(cfg->sensor[i].name, name))
			return i;
	return -1;
}

int hc_sensor_cfg_find_bus(const struct hc_sensors_cfg *cfg, const char *name)
{
	int i;

	for (i = 0; i < cfg->n_buses; i++)
		if (!strcmp(cfg->bus[i].name, name))
			return i;
	return -1;
}

void hc_sensor_cfg_print(FILE *out, const struct hc_sensors_cfg *cfg)
{
	char secname[HC_SENSOR_NAME_MAX + 8];
	int i;

	for (i = 0; i < cfg->n_buses; i++) {
		const struct hc_modbus_bus_cfg *b = &cfg->bus[i];
		snprintf(secname, sizeof(secname), "modbus %s", b->name);
		hc_cfg_print(out, secname, bus_keys, N(bus_keys), b);
		if (b->type == HC_BUS_TCP)
			fprintf(out, "host = %s\nport = %d\n\n", b->host, b->port);
		else
			fprintf(out,
				"device = %s\nbaud = %d\nparity = %s\ndata_bits = %d\n"
				"stop_bits = %d\nrs485 = %s\nrts = %s\nrts_delay_us = %d\n\n",
				b->device, b->baud, parity_names[b->parity], b->data_bits,
				b->stop_bits, b->rs485 ? "yes" : "no", rts_names[b->rts],
				b->rts_delay_us);
	}
	for (i = 0; i < cfg->n_sensors; i++) {
		const struct hc_sensor_cfg *s = &cfg->sensor[i];
		fprintf(out, "[sensor %s]\nbus = %s\nunit_id = %d\nregister = %s\naddress = %d\n",
			s->name, cfg->bus[s->bus].name, s->unit_id, reg_kind_names[s->reg],
			s->address);
		fprintf(out, "type = %s\n", reg_type_names[s->fmt.type]);
		if (hc_reg_type_words(s->fmt.type) == 2)
			fprintf(out, "word_order = %s\n", order_names[s->fmt.order]);
		fprintf(out,
			"scale = %.10g\noffset_m = %.10g\naxis = %s\ndirection = %d\n"
			"stroke_m = %.10g\nstroke_min_m = %.10g\n",
			s->fmt.scale, s->fmt.offset, hc_axis_name(s->axis), s->direction, s->stroke,
			s->stroke_min);
		if (s->extend_coil >= 0)
			fprintf(out, "extend_coil = %d\nextend_settle_ms = %d\n", s->extend_coil,
				s->extend_settle_ms);
		if (s->in_range_input >= 0)
			fprintf(out, "in_range_input = %d\n", s->in_range_input);
		fprintf(out, "samples = %d\n", s->samples);
		if (s->spread_limit > 0)
			fprintf(out, "spread_limit_m = %.10g\n", s->spread_limit);
		fprintf(out, "sample_interval_ms = %d\n\n", s->sample_interval_ms);
	}
}
