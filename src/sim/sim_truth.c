/* The simulated cell's ground truth as JSON, written atomically. */
#include "hc_sim.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <json-c/json.h>

static json_object *dbl(double v)
{
	return isfinite(v) ? json_object_new_double(v) : json_object_new_null();
}

static json_object *vec(const double *v, int n)
{
	json_object *a = json_object_new_array();
	int i;

	for (i = 0; i < n; i++)
		json_object_array_add(a, dbl(v[i]));
	return a;
}

static json_object *to_json(const struct hc_sim_truth *t)
{
	json_object *o = json_object_new_object(), *joints = json_object_new_array();
	json_object *sensors = json_object_new_array();
	int i;

	json_object_object_add(o, "robot", json_object_new_string(t->robot));
	json_object_object_add(o, "seed", json_object_new_int(t->seed));
	json_object_object_add(o, "head_offset_m", vec(t->head, 2));
	json_object_object_add(o, "head_offset_link_frame_m", vec(t->head_link, 3));
	json_object_object_add(o, "head_radius_m", dbl(t->head_radius));
	json_object_object_add(
	    o, "frame_note",
	    json_object_new_string(
		"head_offset_m is in the end-link frame the encoders define (the frame a "
		"calibration can find); head_offset_link_frame_m in the link's own frame: they "
		"differ by the sum of the constant joint offsets of the arm. zero_nominal_m is "
		"where the nominal kinematics put the sensor's zero at the planned station"));
	json_object_object_add(o, "l2_m", dbl(t->l2));
	json_object_object_add(o, "l3_m", dbl(t->l3));
	json_object_object_add(o, "l2_nominal_m", dbl(t->l2_nominal));
	json_object_object_add(o, "l3_nominal_m", dbl(t->l3_nominal));
	for (i = 0; i < t->n_joints; i++) {
		json_object *j = json_object_new_object();
		json_object_object_add(j, "name", json_object_new_string(t->joint_name[i]));
		json_object_object_add(j, "offset", dbl(t->joint_offset[i]));
		json_object_object_add(j, "sigma", dbl(t->joint_sigma[i]));
		json_object_array_add(joints, j);
	}
	json_object_object_add(o, "joints", joints);
	for (i = 0; i < t->n_sensors; i++) {
		const struct hc_sim_truth_sensor *s = &t->sensor[i];
		json_object *j = json_object_new_object();
		json_object_object_add(j, "name", json_object_new_string(s->name));
		json_object_object_add(j, "axis", json_object_new_string(hc_axis_name(s->axis)));
		json_object_object_add(j, "side", json_object_new_int(s->side));
		json_object_object_add(j, "station_m", dbl(s->station_s));
		json_object_object_add(j, "zero_m", dbl(s->zero));
		json_object_object_add(j, "zero_nominal_m", dbl(s->zero_nominal));
		json_object_object_add(j, "tip_m", dbl(s->tip));
		json_object_object_add(j, "q_station", vec(s->q_station, t->n_joints));
		json_object_array_add(sensors, j);
	}
	json_object_object_add(o, "sensors", sensors);
	return o;
}

int hc_sim_truth_write(const char *path, const struct hc_sim_truth *t, struct hc_error *err)
{
	char tmp[HC_SIM_PATH_MAX + 16], dir[HC_SIM_PATH_MAX];
	json_object *o = to_json(t);
	const char *text = json_object_to_json_string_ext(o, JSON_C_TO_STRING_PRETTY);
	size_t len = strlen(text), off = 0;
	int fd, dfd, rc = 0;

	if (strlen(path) >= HC_SIM_PATH_MAX) {
		json_object_put(o);
		return hc_error_set(err, -ENAMETOOLONG, "truth file %s: name too long", path);
	}
	snprintf(tmp, sizeof(tmp), "%s.XXXXXX", path);
	fd = mkstemp(tmp);
	if (fd < 0) {
		rc = -errno;
		json_object_put(o);
		return hc_error_set(err, rc, "truth file %s: %s", tmp, strerror(-rc));
	}
	while (off < len) {
		ssize_t k = write(fd, text + off, len - off);
		if (k < 0 && errno == EINTR)
			continue;
		if (k < 0) {
			rc = -errno;
			break;
		}
		off += (size_t)k;
	}
	if (rc == 0 && (write(fd, "\n", 1) != 1 || fsync(fd) < 0))
		rc = -errno;
	if (fchmod(fd, 0644) < 0 && rc == 0)
		rc = -errno;
	close(fd);
	json_object_put(o);
	if (rc == 0 && rename(tmp, path) < 0)
		rc = -errno;
	if (rc < 0) {
		unlink(tmp);
		return hc_error_set(err, rc, "truth file %s: %s", path, strerror(-rc));
	}
	snprintf(dir, sizeof(dir), "%s", path);
	dfd = open(dirname(dir), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (dfd >= 0) {
		fsync(dfd);
		close(dfd);
	}
	return 0;
}

static double get_d(json_object *o, const char *key)
{
	json_object *v;

	if (!json_object_object_get_ex(o, key, &v) || json_object_is_type(v, json_type_null))
		return NAN;
	return json_object_get_double(v);
}

static void get_vec(json_object *o, const char *key, double *out, int n)
{
	json_object *a;
	int i;

	for (i = 0; i < n; i++)
		out[i] = NAN;
	if (!json_object_object_get_ex(o, key, &a) || !json_object_is_type(a, json_type_array))
		return;
	for (i = 0; i < n && i < (int)json_object_array_length(a); i++) {
		json_object *v = json_object_array_get_idx(a, (size_t)i);
		out[i] = json_object_is_type(v, json_type_null) ? NAN : json_object_get_double(v);
	}
}

static void get_s(json_object *o, const char *key, char *out, size_t len)
{
	json_object *v;

	out[0] = '\0';
	if (json_object_object_get_ex(o, key, &v))
		snprintf(out, len, "%s", json_object_get_string(v));
}

int hc_sim_truth_read(const char *path, struct hc_sim_truth *t, struct hc_error *err)
{
	json_object *o = json_object_from_file(path), *a;
	int i;

	memset(t, 0, sizeof(*t));
	if (!o || !json_object_is_type(o, json_type_object)) {
		json_object_put(o);
		return hc_error_set(err, -EBADMSG, "truth file %s: %s", path,
				    json_util_get_last_err() ? json_util_get_last_err()
							     : "not a JSON object");
	}
	get_s(o, "robot", t->robot, sizeof(t->robot));
	t->seed = (int)get_d(o, "seed");
	get_vec(o, "head_offset_m", t->head, 2);
	get_vec(o, "head_offset_link_frame_m", t->head_link, 3);
	t->head_radius = get_d(o, "head_radius_m");
	t->l2 = get_d(o, "l2_m");
	t->l3 = get_d(o, "l3_m");
	t->l2_nominal = get_d(o, "l2_nominal_m");
	t->l3_nominal = get_d(o, "l3_nominal_m");
	if (json_object_object_get_ex(o, "joints", &a) && json_object_is_type(a, json_type_array))
		for (i = 0; i < (int)json_object_array_length(a) && i < HC_MAX_JOINTS; i++) {
			json_object *j = json_object_array_get_idx(a, (size_t)i);
			get_s(j, "name", t->joint_name[i], sizeof(t->joint_name[i]));
			t->joint_offset[i] = get_d(j, "offset");
			t->joint_sigma[i] = get_d(j, "sigma");
			t->n_joints = i + 1;
		}
	if (json_object_object_get_ex(o, "sensors", &a) && json_object_is_type(a, json_type_array))
		for (i = 0; i < (int)json_object_array_length(a) && i < HC_SENSOR_MAX; i++) {
			json_object *j = json_object_array_get_idx(a, (size_t)i);
			struct hc_sim_truth_sensor *s = &t->sensor[i];
			char axis[8];
			get_s(j, "name", s->name, sizeof(s->name));
			get_s(j, "axis", axis, sizeof(axis));
			s->axis = !strcmp(axis, "y") ? HC_AXIS_Y : HC_AXIS_X;
			s->side = (int)get_d(j, "side");
			s->station_s = get_d(j, "station_m");
			s->zero = get_d(j, "zero_m");
			s->zero_nominal = get_d(j, "zero_nominal_m");
			s->tip = get_d(j, "tip_m");
			get_vec(j, "q_station", s->q_station, t->n_joints);
			t->n_sensors = i + 1;
		}
	json_object_put(o);
	if (!t->robot[0] || !isfinite(t->head[0]) || !isfinite(t->head[1]))
		return hc_error_set(err, -EBADMSG, "truth file %s: no robot or head_offset_m",
				    path);
	return 0;
}
