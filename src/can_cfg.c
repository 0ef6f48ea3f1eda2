/* [can] and [encoder <joint>]: tables in the style of src/robot_cfg.c. */
#include <headcal/hc_can_cfg.h>
#include "hc_canopen.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define DEG   (M_PI / 180.0)
#define NOKEY -1
#define N(a)  (sizeof(a) / sizeof((a)[0]))

static const char *const backend_names[] = {"socketcan", "local", NULL};
static const char *const endian_names[] = {"little", "big", NULL};

struct can_stage {
	struct hc_can_cfg c;
	int has_interface, has_bus, has_backend;
};

static const struct hc_cfg_key can_keys[] = {
    {.name = "backend",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct can_stage, c.backend),
     .choices = backend_names,
     .def = HC_CAN_SOCKETCAN,
     .present_offset = offsetof(struct can_stage, has_backend),
     .help = "socketcan (a kernel CAN interface) | local (a directory bus for simulation)"},
    {.name = "interface",
     .type = HC_CFG_STRING,
     .offset = offsetof(struct can_stage, c.interface),
     .size = 16,
     .present_offset = offsetof(struct can_stage, has_interface),
     .help = "SocketCAN interface, e.g. can0"},
    {.name = "bus",
     .type = HC_CFG_STRING,
     .offset = offsetof(struct can_stage, c.bus),
     .size = 84,
     .present_offset = offsetof(struct can_stage, has_bus),
     .help = "local backend: bus directory, e.g. /run/headcal/bus"},
    {.name = "sync_period_ms",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct can_stage, c.sync_period_ms),
     .def = 10,
     .min = 0,
     .max = 1000,
     .present_offset = NOKEY,
     .help = "SYNC period, ms (0: no SYNC; encoders send by themselves)"},
    {.name = "heartbeat_timeout_ms",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.heartbeat_timeout_ms),
     .def = 100,
     .min = 1,
     .max = 60000,
     .present_offset = NOKEY,
     .help = "default heartbeat timeout of the encoders, ms"},
    {.name = "rx_buffer_bytes",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.rcvbuf),
     .def = 262144,
     .min = 0,
     .max = 67108864,
     .present_offset = NOKEY,
     .help = "socket receive buffer (SO_RCVBUF), bytes; 0: default"},
    {.name = "rt_priority",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.rt_priority),
     .def = 50,
     .min = 0,
     .max = 99,
     .present_offset = NOKEY,
     .help = "SCHED_FIFO priority of the acquisition thread (0: no real-time)"},
    {.name = "cpu",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.cpu),
     .def = -1,
     .min = -1,
     .max = 1023,
     .present_offset = NOKEY,
     .help = "pin the acquisition thread to this CPU (-1: any)"},
    {.name = "rx_window_pct",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.rx_window_pct),
     .def = 80,
     .min = 10,
     .max = 95,
     .present_offset = NOKEY,
     .help = "share of the SYNC period to wait for the TPDOs, %"},
    {.name = "sdo_timeout_ms",
     .type = HC_CFG_INT,
     .offset = offsetof(struct can_stage, c.sdo_timeout_ms),
     .def = 200,
     .min = 1,
     .max = 10000,
     .present_offset = NOKEY,
     .help = "start-up SDO answer timeout per request, ms (a read is asked 3 times)"},
    {.name = "nmt_start",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct can_stage, c.nmt_start),
     .def = 1,
     .present_offset = NOKEY,
     .help = "send NMT start to the configured nodes at start-up and after a reboot"},
    {.name = "error_frames",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct can_stage, c.error_frames),
     .def = 1,
     .present_offset = NOKEY,
     .help = "receive and report CAN error frames"},
};

struct enc_stage {
	int node_id, tpdo, check_sdo, configure, hb_ms, map_tpdo;
	int can_id, byte_offset, width_bits, endian, is_signed, extended;
	double cpr, cpm, offset_deg, offset_m;
	int multiturn, direction, unwrap, hb;
	int has_node, has_can_id, has_cpr, has_cpm, has_offset_deg, has_offset_m, has_multiturn;
	int has_extended, has_hb, has_raw[4];
	int has_configure, has_hb_ms, has_map_tpdo;
};

static const struct hc_cfg_key enc_keys[] = {
    {.name = "node_id",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, node_id),
     .min = 1,
     .max = 127,
     .present_offset = offsetof(struct enc_stage, has_node),
     .help = "CANopen node id (CiA 406 encoder)"},
    {.name = "tpdo",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, tpdo),
     .def = 1,
     .min = 1,
     .max = 4,
     .present_offset = NOKEY,
     .help = "TPDO carrying 6004h at byte 0 (1: COB-ID 0x180 + node)"},
    {.name = "check_sdo",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, check_sdo),
     .def = 1,
     .present_offset = NOKEY,
     .help = "check 1000h and 6001h/6002h (rotary) or 6005h (linear) against the config at "
	     "start-up"},
    {.name = "configure",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, configure),
     .def = 1,
     .present_offset = offsetof(struct enc_stage, has_configure),
     .help = "write 1017h and the TPDO (COB-ID, on every SYNC) at start-up and again after "
	     "the node reboots; no: a PLC owns the node"},
    {.name = "heartbeat_ms",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, hb_ms),
     .min = 1,
     .max = 65535,
     .present_offset = offsetof(struct enc_stage, has_hb_ms),
     .help = "producer heartbeat time written to 1017h, ms; default a quarter of "
	     "heartbeat_timeout_ms"},
    {.name = "map_tpdo",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, map_tpdo),
     .def = 0,
     .present_offset = offsetof(struct enc_stage, has_map_tpdo),
     .help = "also write the TPDO mapping (6004h alone) when configuring"},
    {.name = "can_id",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, can_id),
     .min = 0,
     .max = 0x1fffffff,
     .present_offset = offsetof(struct enc_stage, has_can_id),
     .help = "raw encoder: CAN id of the frame carrying the position"},
    {.name = "extended",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, extended),
     .present_offset = offsetof(struct enc_stage, has_extended),
     .help = "raw encoder: 29-bit id (default: yes when can_id > 0x7ff)"},
    {.name = "byte_offset",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, byte_offset),
     .def = 0,
     .min = 0,
     .max = 7,
     .present_offset = offsetof(struct enc_stage, has_raw[0]),
     .help = "raw encoder: first data byte of the value"},
    {.name = "width_bits",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, width_bits),
     .def = 32,
     .min = 1,
     .max = 64,
     .present_offset = offsetof(struct enc_stage, has_raw[1]),
     .help = "raw encoder: bits of the value"},
    {.name = "endian",
     .type = HC_CFG_ENUM,
     .offset = offsetof(struct enc_stage, endian),
     .choices = endian_names,
     .def = 0,
     .present_offset = offsetof(struct enc_stage, has_raw[2]),
     .help = "raw encoder: byte order, little | big"},
    {.name = "signed",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, is_signed),
     .def = 0,
     .present_offset = offsetof(struct enc_stage, has_raw[3]),
     .help = "raw encoder: two's complement value"},
    {.name = "counts_per_rev",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct enc_stage, cpr),
     .min = 1,
     .max = 1e12,
     .present_offset = offsetof(struct enc_stage, has_cpr),
     .help = "rotary: counts per revolution (6001h)"},
    {.name = "counts_per_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct enc_stage, cpm),
     .min = 1e-3,
     .max = 1e15,
     .present_offset = offsetof(struct enc_stage, has_cpm),
     .help = "linear: counts per metre"},
    {.name = "multiturn",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, multiturn),
     .def = 1,
     .min = 1,
     .max = 1 << 24,
     .present_offset = offsetof(struct enc_stage, has_multiturn),
     .help = "rotary: revolutions counted before the value wraps (1: single-turn)"},
    {.name = "offset_deg",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct enc_stage, offset_deg),
     .min = -36000,
     .max = 36000,
     .present_offset = offsetof(struct enc_stage, has_offset_deg),
     .help = "rotary: added after scale and direction, deg"},
    {.name = "offset_m",
     .type = HC_CFG_DOUBLE,
     .offset = offsetof(struct enc_stage, offset_m),
     .min = -1000,
     .max = 1000,
     .present_offset = offsetof(struct enc_stage, has_offset_m),
     .help = "linear: added after scale and direction, m"},
    {.name = "direction",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, direction),
     .def = 1,
     .min = -1,
     .max = 1,
     .present_offset = NOKEY,
     .help = "1 or -1"},
    {.name = "unwrap",
     .type = HC_CFG_BOOL,
     .offset = offsetof(struct enc_stage, unwrap),
     .def = 1,
     .present_offset = NOKEY,
     .help = "continuous value across the encoder's wrap"},
    {.name = "heartbeat_timeout_ms",
     .type = HC_CFG_INT,
     .offset = offsetof(struct enc_stage, hb),
     .min = 1,
     .max = 60000,
     .present_offset = offsetof(struct enc_stage, has_hb),
     .help = "heartbeat timeout (raw: frame age before stale), ms; default from [can]"},
};

static int key_line(struct hc_ini *ini, int sec, const char *key)
{
	int line = hc_ini_section_line(ini, sec);

	hc_ini_get(ini, sec, key, &line);
	return line;
}

static int parse_encoder(struct hc_ini *ini, int sec, const struct hc_robot *robot,
			 const struct hc_can_cfg *can, struct hc_encoder_cfg *e,
			 struct hc_error *err)
{
	const char *file = hc_ini_name(ini);
	const char *secname = hc_ini_section_name(ini, sec);
	const char *jname = secname + strlen("encoder ");
	int secline = hc_ini_section_line(ini, sec);
	struct enc_stage s = {0};
	const struct hc_joint *j = NULL;
	int rc, i, k;

	memset(e, 0, sizeof(*e));
	for (i = 0; i < robot->n_joints; i++)
		if (!strcmp(robot->joint[i].name, jname))
			j = &robot->joint[i];
	if (!j) {
		char list[128] = "";
		size_t at = 0;
		for (i = 0; i < robot->n_joints && at < sizeof(list); i++)
			at += (size_t)snprintf(list + at, sizeof(list) - at, "%s%s", i ? " " : "",
					       robot->joint[i].name);
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [%s]: the robot has no joint '%s' "
				    "(its joints: %s)",
				    file, secline, secname, jname, list);
	}
	rc = hc_cfg_apply(ini, sec, secname, enc_keys, N(enc_keys), &s, err);
	if (rc < 0)
		return rc;
	snprintf(e->joint, sizeof(e->joint), "%s", j->name);
	e->joint_index = (int)(j - robot->joint);
	e->line = secline;
	e->prismatic = j->type == HC_JOINT_PRISMATIC;
	e->min = j->min;
	e->max = j->max;

	if (s.has_node == s.has_can_id)
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: [%s]: give node_id (a CANopen encoder) or can_id (a raw "
		    "mapping), %s",
		    file, s.has_node ? key_line(ini, sec, "can_id") : secline, secname,
		    s.has_node ? "not both" : "one of them");
	if (s.has_node) {
		static const char *const raw_keys[] = {"byte_offset", "width_bits", "endian",
						       "signed"};
		for (k = 0; k < 4; k++)
			if (s.has_raw[k])
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] %s belongs to a raw mapping "
						    "(can_id); a CANopen encoder sends 6004h as 32 "
						    "bits little-endian at byte 0",
						    file, key_line(ini, sec, raw_keys[k]), secname,
						    raw_keys[k]);
		if (s.has_extended)
			return hc_error_set(
			    err, -EINVAL, "%s:%d: [%s] extended belongs to a raw mapping (can_id)",
			    file, key_line(ini, sec, "extended"), secname);
	} else if (s.has_configure || s.has_hb_ms || s.has_map_tpdo) {
		const char *k = s.has_configure ? "configure"
				: s.has_hb_ms	? "heartbeat_ms"
						: "map_tpdo";
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [%s] %s is for a CANopen encoder (node_id); a raw "
				    "encoder is not configured over the bus",
				    file, key_line(ini, sec, k), secname, k);
	}
	if (s.has_node) {
		e->kind = HC_ENC_CANOPEN;
		e->node_id = s.node_id;
		e->tpdo = s.tpdo;
		e->check_sdo = s.check_sdo;
		e->configure = s.configure;
		e->map_tpdo = s.map_tpdo;
		e->line_tpdo = key_line(ini, sec, "tpdo");
		e->line_node = key_line(ini, sec, "node_id");
		e->map = (struct hc_raw_map){.can_id = (canid_t)HC_CO_TPDO(s.tpdo, s.node_id),
					     .width_bits = 32};
	} else {
		int ext = s.has_extended ? s.extended : s.can_id > 0x7ff;
		if (!ext && s.can_id > 0x7ff)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] can_id = 0x%x does not fit 11 bits; set "
					    "extended = yes",
					    file, key_line(ini, sec, "can_id"), secname, s.can_id);
		if (s.byte_offset + (s.width_bits + 7) / 8 > 8)
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [%s] byte_offset %d + width_bits %d runs past the "
			    "8 data bytes",
			    file, key_line(ini, sec, "width_bits"), secname, s.byte_offset,
			    s.width_bits);
		e->kind = HC_ENC_RAW;
		e->map = (struct hc_raw_map){
		    .can_id = (canid_t)s.can_id | (ext ? CAN_EFF_FLAG : 0),
		    .byte_offset = s.byte_offset,
		    .width_bits = s.width_bits,
		    .big_endian = s.endian == 1,
		    .is_signed = s.is_signed,
		};
	}

	if (e->prismatic) {
		if (s.has_cpr || s.has_offset_deg || s.has_multiturn)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] %s is for rotary encoders; joint %s is "
					    "prismatic (use counts_per_m, offset_m)",
					    file,
					    key_line(ini, sec,
						     s.has_cpr		? "counts_per_rev"
						     : s.has_offset_deg ? "offset_deg"
									: "multiturn"),
					    secname,
					    s.has_cpr	       ? "counts_per_rev"
					    : s.has_offset_deg ? "offset_deg"
							       : "multiturn",
					    j->name);
		if (!s.has_cpm)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] missing required key 'counts_per_m' "
					    "(joint %s is prismatic)",
					    file, secline, secname, j->name);
		e->counts_per_unit = s.cpm;
		e->line_scale = key_line(ini, sec, "counts_per_m");
		e->offset = s.offset_m;
		e->multiturn = 0;
		e->range = 0;
	} else {
		if (s.has_cpm || s.has_offset_m)
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [%s] %s is for linear encoders; joint %s is "
			    "revolute (use counts_per_rev, offset_deg)",
			    file, key_line(ini, sec, s.has_cpm ? "counts_per_m" : "offset_m"),
			    secname, s.has_cpm ? "counts_per_m" : "offset_m", j->name);
		if (!s.has_cpr)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] missing required key 'counts_per_rev' "
					    "(joint %s is revolute)",
					    file, secline, secname, j->name);
		if (s.cpr != floor(s.cpr))
			return hc_error_set(
			    err, -EINVAL, "%s:%d: [%s] counts_per_rev = %g is not a whole number",
			    file, key_line(ini, sec, "counts_per_rev"), secname, s.cpr);
		e->counts_per_unit = s.cpr;
		e->line_scale = key_line(ini, sec, "counts_per_rev");
		e->line_multiturn =
		    s.has_multiturn ? key_line(ini, sec, "multiturn") : e->line_scale;
		e->offset = s.offset_deg * DEG;
		e->multiturn = (uint32_t)s.multiturn;
		e->range = (uint64_t)s.cpr * (uint64_t)s.multiturn;
		if (e->kind == HC_ENC_CANOPEN && e->range > UINT32_MAX + 1ull)
			return hc_error_set(err, -EINVAL,
					    "%s:%d: [%s] counts_per_rev * multiturn = %llu exceeds "
					    "the 32-bit position value 6004h",
					    file, key_line(ini, sec, "multiturn"), secname,
					    (unsigned long long)e->range);
		if (e->kind == HC_ENC_RAW && e->map.width_bits < 64 &&
		    e->range > (UINT64_C(1) << e->map.width_bits))
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [%s] counts_per_rev * multiturn = %llu does not "
			    "fit width_bits = %d",
			    file,
			    key_line(ini, sec, s.has_raw[1] ? "width_bits" : "counts_per_rev"),
			    secname, (unsigned long long)e->range, e->map.width_bits);
	}
	if (s.direction == 0)
		return hc_error_set(err, -EINVAL, "%s:%d: [%s] direction must be 1 or -1", file,
				    key_line(ini, sec, "direction"), secname);
	e->direction = s.direction;
	e->unwrap = s.unwrap;
	e->heartbeat_timeout_ms = s.has_hb ? s.hb : can->heartbeat_timeout_ms;
	if (e->kind == HC_ENC_CANOPEN) {
		e->heartbeat_ms = s.has_hb_ms			 ? s.hb_ms
				  : e->heartbeat_timeout_ms >= 4 ? e->heartbeat_timeout_ms / 4
								 : 1;
		e->line_heartbeat = key_line(ini, sec, "heartbeat_ms");
		if (e->configure && e->heartbeat_ms >= e->heartbeat_timeout_ms)
			return hc_error_set(
			    err, -EINVAL,
			    "%s:%d: [%s] heartbeat_ms = %d is not below heartbeat_timeout_ms = %d: "
			    "the node would be taken for lost between two heartbeats",
			    file,
			    key_line(ini, sec,
				     s.has_hb_ms ? "heartbeat_ms" : "heartbeat_timeout_ms"),
			    secname, e->heartbeat_ms, e->heartbeat_timeout_ms);
	}
	return 0;
}

int hc_can_cfg_parse(struct hc_ini *ini, const struct hc_robot *robot, struct hc_can_cfg *out,
		     struct hc_error *err)
{
	const char *file = hc_ini_name(ini);
	int sec = hc_ini_find_section(ini, "can");
	struct can_stage s;
	int rc, i, k;

	memset(out, 0, sizeof(*out));
	memset(&s, 0, sizeof(s));
	if (sec < 0) {
		for (i = 0; i < hc_ini_section_count(ini); i++)
			if (!strncmp(hc_ini_section_name(ini, i), "encoder ", 8))
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] needs a [can] section (interface "
						    "or backend)",
						    file, hc_ini_section_line(ini, i),
						    hc_ini_section_name(ini, i));
		return 0;
	}
	rc = hc_cfg_apply(ini, sec, "can", can_keys, N(can_keys), &s, err);
	if (rc < 0)
		return rc;
	if (s.c.backend == HC_CAN_SOCKETCAN && !s.has_interface)
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: [can] missing 'interface' (e.g. can0), or set backend = "
		    "local with a bus directory",
		    file, hc_ini_section_line(ini, sec));
	if (s.c.backend == HC_CAN_SOCKETCAN && s.has_bus)
		return hc_error_set(
		    err, -EINVAL, "%s:%d: [can] bus is for backend = local; this one is socketcan",
		    file, key_line(ini, sec, "bus"));
	if (s.c.backend == HC_CAN_LOCAL && !s.has_bus)
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [can] backend = local needs 'bus' (a directory, e.g. "
				    "/run/headcal/bus)",
				    file, key_line(ini, sec, "backend"));
	if (s.c.backend == HC_CAN_LOCAL && s.has_interface)
		return hc_error_set(
		    err, -EINVAL,
		    "%s:%d: [can] interface is for backend = socketcan; this one is "
		    "local",
		    file, key_line(ini, sec, "interface"));
	if (s.c.sync_period_ms > 0 && s.c.sync_period_ms < 0.1)
		return hc_error_set(err, -EINVAL,
				    "%s:%d: [can] sync_period_ms = %g: below 0.1 ms the bus cannot "
				    "carry a SYNC cycle",
				    file, key_line(ini, sec, "sync_period_ms"), s.c.sync_period_ms);
	*out = s.c;
	out->present = 1;

	for (i = 0; i < hc_ini_section_count(ini); i++) {
		const char *name = hc_ini_section_name(ini, i);
		struct hc_encoder_cfg *e;

		if (strncmp(name, "encoder ", 8) != 0)
			continue;
		if (out->n_encoders == HC_CAN_MAX_ENCODERS)
			return hc_error_set(err, -EINVAL, "%s:%d: [%s]: at most %d encoders", file,
					    hc_ini_section_line(ini, i), name, HC_CAN_MAX_ENCODERS);
		e = &out->enc[out->n_encoders];
		rc = parse_encoder(ini, i, robot, out, e, err);
		if (rc < 0)
			return rc;
		for (k = 0; k < out->n_encoders; k++) {
			const struct hc_encoder_cfg *o = &out->enc[k];
			if (o->joint_index == e->joint_index)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s]: joint %s already has an encoder "
						    "(line %d)",
						    file, e->line, name, e->joint, o->line);
			if (e->kind == HC_ENC_CANOPEN && o->kind == HC_ENC_CANOPEN &&
			    o->node_id == e->node_id)
				return hc_error_set(err, -EINVAL,
						    "%s:%d: [%s] node_id = %d is already used by "
						    "[encoder %s] (line %d)",
						    file, key_line(ini, i, "node_id"), name,
						    e->node_id, o->joint, o->line);
			if (o->map.can_id == e->map.can_id)
				return hc_error_set(
				    err, -EINVAL,
				    "%s:%d: [%s]: CAN id 0x%x is already used by "
				    "[encoder %s] (line %d)",
				    file,
				    key_line(ini, i,
					     e->kind == HC_ENC_CANOPEN ? "node_id" : "can_id"),
				    name, e->map.can_id & CAN_EFF_MASK, o->joint, o->line);
		}
		out->n_encoders++;
	}
	return 0;
}

void hc_can_cfg_print(FILE *out, const struct hc_can_cfg *c)
{
	int i;

	if (!c->present)
		return;
	fprintf(out, "[can]\nbackend = %s\n", backend_names[c->backend]);
	if (c->backend == HC_CAN_SOCKETCAN)
		fprintf(out, "interface = %s\n", c->interface);
	else
		fprintf(out, "bus = %s\n", c->bus);
	fprintf(out,
		"sync_period_ms = %.10g\nheartbeat_timeout_ms = %d\nrx_buffer_bytes = %d\n"
		"rt_priority = %d\ncpu = %d\nrx_window_pct = %d\nsdo_timeout_ms = %d\n"
		"nmt_start = %s\nerror_frames = %s\n\n",
		c->sync_period_ms, c->heartbeat_timeout_ms, c->rcvbuf, c->rt_priority, c->cpu,
		c->rx_window_pct, c->sdo_timeout_ms, c->nmt_start ? "yes" : "no",
		c->error_frames ? "yes" : "no");
	for (i = 0; i < c->n_encoders; i++) {
		const struct hc_encoder_cfg *e = &c->enc[i];
		fprintf(out, "[encoder %s]\n", e->joint);
		if (e->kind == HC_ENC_CANOPEN)
			fprintf(out,
				"node_id = %d\ntpdo = %d\ncheck_sdo = %s\nconfigure = %s\n"
				"heartbeat_ms = %d\nmap_tpdo = %s\n",
				e->node_id, e->tpdo, e->check_sdo ? "yes" : "no",
				e->configure ? "yes" : "no", e->heartbeat_ms,
				e->map_tpdo ? "yes" : "no");
		else
			fprintf(out,
				"can_id = 0x%x\nextended = %s\nbyte_offset = %d\nwidth_bits = %d\n"
				"endian = %s\nsigned = %s\n",
				e->map.can_id & CAN_EFF_MASK,
				e->map.can_id & CAN_EFF_FLAG ? "yes" : "no", e->map.byte_offset,
				e->map.width_bits, endian_names[e->map.big_endian],
				e->map.is_signed ? "yes" : "no");
		if (e->prismatic)
			fprintf(out, "counts_per_m = %.10g\noffset_m = %.10g\n", e->counts_per_unit,
				e->offset);
		else
			fprintf(out, "counts_per_rev = %.10g\nmultiturn = %u\noffset_deg = %.10g\n",
				e->counts_per_unit, e->multiturn, e->offset / DEG);
		fprintf(out, "direction = %d\nunwrap = %s\nheartbeat_timeout_ms = %d\n\n",
			e->direction, e->unwrap ? "yes" : "no", e->heartbeat_timeout_ms);
	}
}

void hc_can_opts_from_cfg(struct hc_can_opts *o, const struct hc_can_cfg *c)
{
	memset(o, 0, sizeof(*o));
	o->backend = c->backend;
	snprintf(o->name, sizeof(o->name), "%s",
		 c->backend == HC_CAN_LOCAL ? c->bus : c->interface);
	o->rcvbuf = c->rcvbuf;
	o->err_mask = c->error_frames ? CAN_ERR_MASK : 0;
}
