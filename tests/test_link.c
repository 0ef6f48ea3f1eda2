/* The controller-link kit (hc_link.h): the test vector of docs/security.md, tags that break on
 * any change to a message, the freshness rules of the daemon's and the controller's side, and
 * key files. */
#include <check.h>
#include "harness_suite.h"
#include <errno.h>
#include <json-c/json.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <grp.h>
#include <endian.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <sys/xattr.h>
#include <unistd.h>

#include <headcal/hc_link.h>

static const char *source_dir(void)
{
	const char *d = getenv("HEADCAL_SOURCE_DIR");
	return d ? d : HEADCAL_SOURCE_DIR;
}

static void from_hex(const char *hex, uint8_t *out, size_t n)
{
	size_t i;

	ck_assert_uint_eq(strlen(hex), 2 * n);
	for (i = 0; i < n; i++) {
		unsigned v;
		ck_assert_int_eq(sscanf(hex + 2 * i, "%2x", &v), 1);
		out[i] = (uint8_t)v;
	}
}

static void to_hex(const uint8_t *b, size_t n, char *out)
{
	size_t i;

	for (i = 0; i < n; i++)
		sprintf(out + 2 * i, "%02x", b[i]);
}

static struct json_object *vector(void)
{
	char path[4096];
	struct json_object *v;

	snprintf(path, sizeof(path), "%s/tests/lcm/link-vector.json", source_dir());
	v = json_object_from_file(path);
	ck_assert_msg(v != NULL, "cannot read %s", path);
	return v;
}

static const char *str(struct json_object *o, const char *k)
{
	struct json_object *x;
	ck_assert_msg(json_object_object_get_ex(o, k, &x), "no %s", k);
	return json_object_get_string(x);
}

static int64_t i64(struct json_object *o, const char *k)
{
	struct json_object *x;
	ck_assert_msg(json_object_object_get_ex(o, k, &x), "no %s", k);
	return json_object_get_int64(x);
}

static struct hc_link_key test_key(void)
{
	struct hc_link_key k;
	int i;

	for (i = 0; i < HC_LINK_KEY_LEN; i++)
		k.k[i] = (uint8_t)i;
	return k;
}

/* The request of the vector, built from its JSON fields. */
struct vreq {
	headcal_move_request_t m;
	char *names[2];
	double target[2];
};

static void vector_request(struct json_object *r, struct vreq *v)
{
	struct json_object *names, *target;
	int j;

	memset(v, 0, sizeof(*v));
	ck_assert(json_object_object_get_ex(r, "joint_name", &names));
	ck_assert(json_object_object_get_ex(r, "target", &target));
	for (j = 0; j < 2; j++) {
		v->names[j] = (char *)json_object_get_string(json_object_array_get_idx(names, j));
		v->target[j] = json_object_get_double(json_object_array_get_idx(target, j));
	}
	v->m.utime = i64(r, "utime");
	v->m.robot = (char *)str(r, "robot");
	v->m.session = i64(r, "session");
	v->m.nonce = i64(r, "nonce");
	v->m.seq = i64(r, "seq");
	v->m.num_joints = 2;
	v->m.joint_name = v->names;
	v->m.target = v->target;
}

START_TEST(vector_request_and_status)
{
	struct json_object *v = vector(), *r, *s;
	struct hc_link_key key = test_key(), jkey;
	struct vreq q;
	headcal_move_status_t st;
	uint8_t enc[512], tag[HC_LINK_TAG_LEN];
	char hex[1024];
	int n;

	from_hex(str(v, "key"), jkey.k, HC_LINK_KEY_LEN);
	ck_assert_mem_eq(jkey.k, key.k, HC_LINK_KEY_LEN);
	ck_assert_str_eq(str(v, "context"), HC_LINK_CONTEXT);
	ck_assert(json_object_object_get_ex(v, "request", &r));
	ck_assert(json_object_object_get_ex(v, "status", &s));

	vector_request(r, &q);
	n = headcal_move_request_t_encode(enc, 0, sizeof(enc), &q.m);
	ck_assert_int_gt(n, 0);
	to_hex(enc, (size_t)n, hex);
	ck_assert_str_eq(hex, str(r, "encoding"));
	ck_assert_int_eq(hc_link_sign_request(&key, &q.m, tag), 0);
	ck_assert_int_eq(q.m.tag_len, HC_LINK_TAG_LEN);
	to_hex(q.m.tag, HC_LINK_TAG_LEN, hex);
	ck_assert_str_eq(hex, str(r, "tag"));
	ck_assert_int_eq(hc_link_verify_request(&key, &q.m), 0);

	memset(&st, 0, sizeof(st));
	st.utime = i64(s, "utime");
	st.robot = (char *)str(s, "robot");
	st.session = i64(s, "session");
	st.nonce = i64(s, "nonce");
	st.seq = i64(s, "seq");
	st.status = (int8_t)i64(s, "status");
	st.message = (char *)str(s, "message");
	n = headcal_move_status_t_encode(enc, 0, sizeof(enc), &st);
	to_hex(enc, (size_t)n, hex);
	ck_assert_str_eq(hex, str(s, "encoding"));
	ck_assert_int_eq(hc_link_sign_status(&key, &st, tag), 0);
	to_hex(st.tag, HC_LINK_TAG_LEN, hex);
	ck_assert_str_eq(hex, str(s, "tag"));
	json_object_put(v);
}
END_TEST

/* docs/security.md prints the same vector. */
START_TEST(vector_is_the_one_documented)
{
	struct json_object *v = vector(), *r, *s;
	char path[4096], *doc;
	FILE *f;
	long len;

	snprintf(path, sizeof(path), "%s/docs/security.md", source_dir());
	f = fopen(path, "r");
	ck_assert_msg(f != NULL, "cannot open %s", path);
	fseek(f, 0, SEEK_END);
	len = ftell(f);
	rewind(f);
	doc = calloc(1, (size_t)len + 1);
	ck_assert_int_eq(fread(doc, 1, (size_t)len, f), (size_t)len);
	fclose(f);
	ck_assert(json_object_object_get_ex(v, "request", &r));
	ck_assert(json_object_object_get_ex(v, "status", &s));
	ck_assert_msg(strstr(doc, str(v, "key")), "the key is not in docs/security.md");
	ck_assert_msg(strstr(doc, str(r, "tag")), "the request tag is not in docs/security.md");
	ck_assert_msg(strstr(doc, str(s, "tag")), "the status tag is not in docs/security.md");
	ck_assert_msg(strstr(doc, str(r, "encoding")), "the encoding is not in docs/security.md");
	free(doc);
	json_object_put(v);
}
END_TEST

/* Any change to any field of a signed request breaks its tag; so does another key. */
START_TEST(tag_covers_every_field)
{
	struct json_object *v = vector(), *r;
	struct hc_link_key key = test_key(), other = test_key();
	struct vreq q;
	uint8_t tag[HC_LINK_TAG_LEN];
	headcal_move_request_t m;
	char name[8] = "q2";

	ck_assert(json_object_object_get_ex(v, "request", &r));
	vector_request(r, &q);
	ck_assert_int_eq(hc_link_sign_request(&key, &q.m, tag), 0);
	ck_assert_int_eq(hc_link_verify_request(&key, &q.m), 0);
	other.k[31] ^= 1;
	ck_assert_int_eq(hc_link_verify_request(&other, &q.m), -EBADMSG);

#define BROKEN(change)                                                                             \
	do {                                                                                       \
		m = q.m;                                                                           \
		change;                                                                            \
		ck_assert_int_eq(hc_link_verify_request(&key, &m), -EBADMSG);                      \
	} while (0)
	BROKEN(m.utime++);
	BROKEN(m.robot = "scara2");
	BROKEN(m.session++);
	BROKEN(m.nonce++);
	BROKEN(m.seq++);
	BROKEN(m.num_joints = 1);
	BROKEN(m.num_joints = 0);
	{
		double t[2] = {q.target[0], q.target[1] + 1e-12};
		BROKEN(m.target = t);
	}
	{
		char *n2[2] = {name, q.names[1]};
		name[1] = '4';
		BROKEN(m.joint_name = n2);
	}
	{
		uint8_t bad[HC_LINK_TAG_LEN];
		memcpy(bad, tag, sizeof(bad));
		bad[0] ^= 0x80;
		BROKEN(m.tag = bad);
	}
	BROKEN(m.tag_len = 0);
	BROKEN(m.tag_len = 16);
#undef BROKEN
	json_object_put(v);
}
END_TEST

static char *q2_name[] = {"q2"};
static double q2_far[] = {1.7};

/* A move of q2 (joints: 1) or a stop (joints: 0). */
static void request_n(headcal_move_request_t *m, int64_t session, int64_t nonce, int64_t seq,
		      int joints, uint8_t *tag, const struct hc_link_key *key)
{
	memset(m, 0, sizeof(*m));
	m->robot = "scara1";
	m->session = session;
	m->nonce = nonce;
	m->seq = seq;
	if (joints) {
		m->num_joints = 1;
		m->joint_name = q2_name;
		m->target = q2_far;
	}
	if (key)
		ck_assert_int_eq(hc_link_sign_request(key, m, tag), 0);
}
#define request(m, session, nonce, seq, tag, key)  request_n(m, session, nonce, seq, 1, tag, key)
#define stop_req(m, session, nonce, seq, tag, key) request_n(m, session, nonce, seq, 0, tag, key)

static void status(headcal_move_status_t *m, int64_t session, int64_t nonce, int64_t seq, int8_t st,
		   uint8_t *tag, const struct hc_link_key *key)
{
	static int64_t clock_us = 1765587723000000LL; /* the controller's clock: it moves on */

	memset(m, 0, sizeof(*m));
	m->utime = ++clock_us;
	m->robot = "scara1";
	m->message = "";
	m->session = session;
	m->nonce = nonce;
	m->seq = seq;
	m->status = st;
	if (key)
		ck_assert_int_eq(hc_link_sign_status(key, m, tag), 0);
}

START_TEST(daemon_side)
{
	struct hc_link_key key = test_key(), other = test_key();
	struct hc_link_daemon d;
	headcal_move_status_t s;
	headcal_move_request_t rq;
	uint8_t tag[HC_LINK_TAG_LEN];
	const int8_t DONE = HEADCAL_MOVE_STATUS_T_DONE, IDLE = HEADCAL_MOVE_STATUS_T_IDLE;

	other.k[0] ^= 1;
	ck_assert_int_eq(hc_link_daemon_init(&d, "scara1"), 0);
	ck_assert(d.session > 0);
	ck_assert(d.peer_nonce == 0);
	/* the controller's announcement teaches its nonce, before any session (0) or in ours */
	status(&s, 0, 4242, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 4242);
	status(&s, d.session, 4343, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 4343);
	/* one that still names the daemon's previous session teaches the nonce too */
	status(&s, d.session + 1, 4343, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 4343);
	/* an unsigned announcement teaches nothing */
	status(&s, 0, 1, 0, IDLE, NULL, NULL);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_BAD_TAG);
	ck_assert(d.peer_nonce == 4343);
	/* requests carry our session and the learnt nonce */
	request(&rq, 0, 0, 5, NULL, NULL);
	hc_link_daemon_stamp(&d, &rq);
	ck_assert(rq.session == d.session && rq.nonce == 4343);

	/* the answer to the outstanding seq 5 */
	status(&s, d.session, 4444, 5, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_OK);
	ck_assert(d.peer_nonce == 4444);
	/* unsigned, another key, a changed field */
	status(&s, d.session, 4444, 5, DONE, NULL, NULL);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_BAD_TAG);
	status(&s, d.session, 4444, 5, DONE, tag, &other);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_BAD_TAG);
	status(&s, d.session, 4444, 5, DONE, tag, &key);
	s.status = HEADCAL_MOVE_STATUS_T_FAILED;
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_BAD_TAG);
	/* another session, an old and a future seq, and nothing in flight */
	status(&s, d.session ^ 1, 4444, 5, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_OTHER_SESSION);
	status(&s, d.session, 4444, 4, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_OLD_SEQ);
	status(&s, d.session, 4444, 6, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 5), HC_LINK_FUTURE_SEQ);
	status(&s, d.session, 4444, 5, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OLD_SEQ);
	/* nothing above taught a nonce */
	ck_assert(d.peer_nonce == 4444);
	ck_assert_str_eq(hc_link_verdict_name(HC_LINK_FUTURE_SEQ), "future seq");
}
END_TEST

/* Once the controller follows the daemon's session (an answer of that session was taken),
 * announcements teach nothing: a replayed old one (another session, or none) is dropped, one
 * of our session cannot change the nonce either; only answers do. Until the daemon decides the
 * controller lost its session (hc_link_daemon_relearn). */
START_TEST(daemon_followed_ignores_announcements)
{
	struct hc_link_key key = test_key();
	struct hc_link_daemon d;
	headcal_move_status_t s, rec;
	uint8_t tag[HC_LINK_TAG_LEN], rtag[HC_LINK_TAG_LEN];
	const int8_t DONE = HEADCAL_MOVE_STATUS_T_DONE, IDLE = HEADCAL_MOVE_STATUS_T_IDLE;

	ck_assert_int_eq(hc_link_daemon_init(&d, "scara1"), 0);
	ck_assert(!d.followed);
	/* the start: the controller still follows the previous run (session 77) */
	status(&s, 77, 1111, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 1111 && !d.followed);
	/* the first request (a stop, seq 1) is answered: followed, the new nonce learnt */
	status(&s, d.session, 2222, 1, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 1), HC_LINK_OK);
	ck_assert(d.peer_nonce == 2222 && d.followed);
	/* the old announcement replayed: dropped, the nonce stays */
	status(&s, 77, 1111, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 2), HC_LINK_OTHER_SESSION);
	status(&s, 0, 1111, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OTHER_SESSION);
	ck_assert(d.peer_nonce == 2222);
	/* while idle the controller announces in our session: recorded by someone */
	status(&rec, d.session, 2222, 0, IDLE, rtag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 2222);
	/* answers still teach */
	status(&s, d.session, 3333, 2, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 2), HC_LINK_OK);
	ck_assert(d.peer_nonce == 3333);
	/* the recorded announcement replayed: older than the answer, dropped; the nonce stays */
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 0), HC_LINK_OLD_SEQ);
	ck_assert(d.peer_nonce == 3333);
	/* idle for long, the controller drew a new nonce and announces it in our session */
	status(&s, d.session, 3434, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 3434);
	/* the ACCEPTED of a move a stop superseded, recorded, then the stop's answer: replayed,
	 * it is taken (its seq is one the daemon expects answers for) but it is older than the
	 * newest status, so it teaches nothing */
	status(&rec, d.session, 3434, 3, HEADCAL_MOVE_STATUS_T_ACCEPTED, rtag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 3), HC_LINK_OK);
	status(&s, d.session, 3535, 4, DONE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 4), HC_LINK_OK);
	ck_assert(d.peer_nonce == 3535);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 3), HC_LINK_OK);
	ck_assert(d.peer_nonce == 3535);
	/* the controller restarted (session 0, a new nonce): learnt once the daemon says so */
	status(&s, 0, 4444, 0, IDLE, tag, &key);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OTHER_SESSION);
	ck_assert(d.peer_nonce == 3535);
	hc_link_daemon_relearn(&d);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 4444 && !d.followed);
}
END_TEST

/* A replayed announcement cannot put a stale nonce over a fresh one: it is older, by the
 * controller's signed time, than the genuine one heard before it. Also after the controller
 * restarted under a moving robot and the daemon learns its nonce again (relearn), with an old
 * announcement replayed before and after each genuine one: the daemon's stop, stamped with the
 * nonce it learnt, is taken by the restarted controller. */
START_TEST(daemon_replayed_announcements_lose)
{
	struct hc_link_key key = test_key();
	struct hc_link_daemon d;
	struct hc_link_ctrl c2;
	headcal_move_status_t s, rec;
	headcal_move_request_t rq;
	uint8_t tag[HC_LINK_TAG_LEN], rtag[HC_LINK_TAG_LEN], qtag[HC_LINK_TAG_LEN];
	const int8_t DONE = HEADCAL_MOVE_STATUS_T_DONE, IDLE = HEADCAL_MOVE_STATUS_T_IDLE;
	int k;

	ck_assert_int_eq(hc_link_daemon_init(&d, "scara1"), 0);
	status(&rec, 0, 1000, 0, IDLE, rtag, &key); /* recorded long ago */
	status(&s, 0, 2000, 0, IDLE, tag, &key);    /* the genuine one of today */
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
	ck_assert(d.peer_nonce == 2000);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 0), HC_LINK_OLD_SEQ);
	ck_assert(d.peer_nonce == 2000);
	status(&s, d.session, 3000, 1, DONE, tag, &key); /* the first stop answered */
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 1), HC_LINK_OK);
	ck_assert(d.followed && d.peer_nonce == 3000);

	/* the controller restarts while the robot moves; the daemon's stop goes unanswered and
	 * it learns again; the replay comes before and after each announcement */
	ck_assert_int_eq(hc_link_ctrl_init(&c2, "scara1"), 0);
	c2.nonce = 5000;
	hc_link_daemon_relearn(&d);
	for (k = 0; k < 3; k++) {
		hc_link_daemon_check(&d, &key, &rec, 0);
		status(&s, 0, c2.nonce, 0, IDLE, tag, &key);
		ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OK);
		ck_assert(d.peer_nonce == 5000);
		ck_assert_int_eq(hc_link_daemon_check(&d, &key, &rec, 0), HC_LINK_OLD_SEQ);
		ck_assert(d.peer_nonce == 5000);
	}
	stop_req(&rq, 0, 0, 2, NULL, NULL);
	hc_link_daemon_stamp(&d, &rq);
	ck_assert_int_eq(hc_link_sign_request(&key, &rq, qtag), 0);
	ck_assert(hc_link_is_stop(&rq));
	ck_assert_int_eq(hc_link_ctrl_check(&c2, &key, &rq), HC_LINK_OK);
	ck_assert(c2.session == d.session);
}
END_TEST

/* The kit checks the robot: a message of another robot on a shared channel name is
 * HC_LINK_OTHER_ROBOT, signed or not, and changes nothing. */
START_TEST(other_robot)
{
	struct hc_link_key key = test_key();
	struct hc_link_daemon d;
	struct hc_link_ctrl c;
	headcal_move_status_t s;
	headcal_move_request_t rq;
	uint8_t tag[HC_LINK_TAG_LEN];
	char long_name[HC_LINK_ROBOT_MAX + 1];
	int64_t n0;

	ck_assert_int_eq(hc_link_daemon_init(&d, "scara1"), 0);
	ck_assert_int_eq(hc_link_ctrl_init(&c, "scara1"), 0);
	n0 = c.nonce;
	status(&s, 0, 4242, 0, HEADCAL_MOVE_STATUS_T_IDLE, NULL, NULL);
	s.robot = "scara2";
	ck_assert_int_eq(hc_link_sign_status(&key, &s, tag), 0);
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OTHER_ROBOT);
	ck_assert(d.peer_nonce == 0);
	s.robot = NULL;
	ck_assert_int_eq(hc_link_daemon_check(&d, &key, &s, 0), HC_LINK_OTHER_ROBOT);
	request(&rq, 100, n0, 1, NULL, NULL);
	rq.robot = "scara2";
	ck_assert_int_eq(hc_link_sign_request(&key, &rq, tag), 0);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OTHER_ROBOT);
	ck_assert(c.session == 0 && c.nonce == n0);
	rq.robot = "scara1"; /* the tag covers the name: no way round */
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_BAD_TAG);
	ck_assert_str_eq(hc_link_verdict_name(HC_LINK_OTHER_ROBOT), "other robot");
	memset(long_name, 'r', sizeof(long_name) - 1);
	long_name[sizeof(long_name) - 1] = '\0';
	ck_assert_int_eq(hc_link_ctrl_init(&c, long_name), -ENAMETOOLONG);
	ck_assert_int_eq(hc_link_daemon_init(&d, long_name), -ENAMETOOLONG);
}
END_TEST

/* A stop of the session the controller follows is taken whatever nonce it carries (a replayed
 * announcement taught the daemon a stale one); its seq must still be above the last; a stop of
 * another session still needs the current nonce, and a move always does. */
START_TEST(controller_stop_any_nonce)
{
	struct hc_link_key key = test_key();
	struct hc_link_ctrl c;
	headcal_move_request_t rq;
	uint8_t tag[HC_LINK_TAG_LEN];
	int64_t n0, n1;

	ck_assert_int_eq(hc_link_ctrl_init(&c, "scara1"), 0);
	n0 = c.nonce;
	/* before any session: a stop with a stale nonce is not a way in */
	stop_req(&rq, 100, n0 + 1, 1, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_STALE_NONCE);
	stop_req(&rq, 100, n0, 1, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	n1 = c.nonce;
	ck_assert(c.session == 100 && n1 != n0);
	request(&rq, 100, n1, 2, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	/* the daemon learnt the stale n0 from a replayed announcement: its stop is taken */
	stop_req(&rq, 100, n0, 3, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	ck_assert(c.last_seq == 3 && c.nonce == n1);
	stop_req(&rq, 100, 0, 4, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	/* but not twice, nor an older one */
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OLD_SEQ);
	stop_req(&rq, 100, n1, 2, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OLD_SEQ);
	/* a move with that nonce: refused */
	request(&rq, 100, n0, 5, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_STALE_NONCE);
	/* another session's stop with a stale nonce: refused, the session stays */
	stop_req(&rq, 200, n0, 1, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_STALE_NONCE);
	ck_assert(c.session == 100);
	/* unsigned: refused */
	stop_req(&rq, 100, n1, 9, NULL, NULL);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_BAD_TAG);
}
END_TEST

/* A request recorded but never delivered (seq above the last taken, the current nonce) is
 * dead once the controller has gone idle (hc_link_ctrl_idle draws a new nonce), and once a
 * later stop was taken (its seq is old). */
START_TEST(controller_idle_new_nonce)
{
	struct hc_link_key key = test_key();
	struct hc_link_ctrl c;
	headcal_move_request_t rq, lost;
	uint8_t tag[HC_LINK_TAG_LEN], ltag[HC_LINK_TAG_LEN];
	int64_t n1;

	ck_assert_int_eq(hc_link_ctrl_init(&c, "scara1"), 0);
	stop_req(&rq, 100, c.nonce, 1, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	n1 = c.nonce;
	request(&lost, 100, n1, 2, ltag, &key); /* never delivered */
	ck_assert_int_eq(hc_link_ctrl_idle(&c), 0);
	ck_assert(c.nonce != n1 && c.nonce != 0 && c.session == 100 && c.last_seq == 1);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &lost), HC_LINK_STALE_NONCE);
	/* the daemon's next move carries the new nonce (the idle status said it) */
	request(&rq, 100, c.nonce, 3, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	/* a stop after a lost request: the lost one is old even without the idle period */
	request(&lost, 100, c.nonce, 4, ltag, &key);
	stop_req(&rq, 100, c.nonce, 5, tag, &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &lost), HC_LINK_OLD_SEQ);
}
END_TEST

START_TEST(controller_side)
{
	struct hc_link_key key = test_key();
	struct hc_link_ctrl c;
	headcal_move_request_t rq, recorded[3];
	uint8_t tag[4][HC_LINK_TAG_LEN];
	int64_t n0, n1;
	int k;

	ck_assert_int_eq(hc_link_ctrl_init(&c, "scara1"), 0);
	n0 = c.nonce;
	ck_assert(n0 > 0 && c.session == 0);
	/* a daemon session A: its first request carries our nonce; we follow A, new nonce */
	request(&recorded[0], 100, n0, 1, tag[0], &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &recorded[0]), HC_LINK_OK);
	ck_assert(c.session == 100 && c.last_seq == 1);
	n1 = c.nonce;
	ck_assert(n1 != n0);
	/* a replay of it, and an older seq, are refused */
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &recorded[0]), HC_LINK_STALE_NONCE);
	request(&recorded[1], 100, n1, 2, tag[1], &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &recorded[1]), HC_LINK_OK);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &recorded[1]), HC_LINK_OLD_SEQ);
	request(&rq, 100, n1, 1, tag[3], &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OLD_SEQ);
	ck_assert(c.nonce == n1); /* same session: the nonce stays */
	/* unsigned, or a changed target */
	request(&rq, 100, n1, 3, NULL, NULL);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_BAD_TAG);
	/* the daemon starts again (session B) */
	request(&rq, 200, n1, 1, tag[3], &key);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_OK);
	ck_assert(c.session == 200 && c.nonce != n1);
	/* nothing recorded in session A moves the robot now */
	request(&recorded[2], 100, n1, 3, tag[2], &key);
	for (k = 0; k < 3; k++)
		ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &recorded[k]), HC_LINK_STALE_NONCE);
	/* a restarted controller (new nonce) takes none of B's requests either */
	ck_assert_int_eq(hc_link_ctrl_init(&c, "scara1"), 0);
	ck_assert_int_eq(hc_link_ctrl_check(&c, &key, &rq), HC_LINK_STALE_NONCE);
}
END_TEST

START_TEST(key_files)
{
	char dir[] = "/tmp/hc-test-link-XXXXXX", path[256], bad[256];
	struct hc_link_key k1, k2;
	struct hc_error err;
	struct stat st;
	mode_t old;
	FILE *f;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/link.key", dir);
	old = umask(0); /* the key is 0600 whatever the umask */
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_create(path, &err), 0);
	umask(old);
	ck_assert_int_eq(stat(path, &st), 0);
	ck_assert_int_eq(st.st_mode & 07777, 0600);
	ck_assert_int_eq(st.st_size, 65);
	ck_assert_int_eq(hc_link_key_load(path, &k1, &err), 0);
	/* never overwritten */
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_create(path, &err), -EEXIST);
	ck_assert_ptr_nonnull(strstr(err.msg, path));
	ck_assert_ptr_nonnull(strstr(err.msg, "never overwritten"));
	ck_assert_int_eq(hc_link_key_load(path, &k2, &err), 0);
	ck_assert_mem_eq(k1.k, k2.k, HC_LINK_KEY_LEN);
	/* two keys differ */
	unlink(path);
	ck_assert_int_eq(hc_link_key_create(path, &err), 0);
	ck_assert_int_eq(hc_link_key_load(path, &k2, &err), 0);
	ck_assert(memcmp(k1.k, k2.k, HC_LINK_KEY_LEN) != 0);
	/* open to others: refused, naming the file and the mode */
	chmod(path, 0644);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load(path, &k2, &err), -EPERM);
	ck_assert_ptr_nonnull(strstr(err.msg, "0644"));
	/* not 64 hex digits */
	snprintf(bad, sizeof(bad), "%s/bad.key", dir);
	const char *texts[] = {
	    "", "00", "0g0102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f",
	    "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f00"};
	for (size_t i = 0; i < sizeof(texts) / sizeof(texts[0]); i++) {
		f = fopen(bad, "w");
		fputs(texts[i], f);
		fclose(f);
		chmod(bad, 0600);
		hc_error_clear(&err);
		ck_assert_int_eq(hc_link_key_load(bad, &k2, &err), -EINVAL);
		ck_assert_ptr_nonnull(strstr(err.msg, "64 hexadecimal digits"));
	}
	/* white space around the digits is fine */
	f = fopen(bad, "w");
	fputs("  000102030405060708090a0b0c0d0e0f\n101112131415161718191a1b1c1d1e1f\n", f);
	fclose(f);
	ck_assert_int_eq(hc_link_key_load(bad, &k2, &err), 0);
	k1 = test_key();
	ck_assert_mem_eq(k1.k, k2.k, HC_LINK_KEY_LEN);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load("/nonexistent/link.key", &k2, &err), -ENOENT);
	unlink(bad);
	unlink(path);
	rmdir(dir);
}
END_TEST

/* Load path after chmod MODE with operator group op: the return, the message in msg. */
static int load_mode(const char *path, mode_t mode, gid_t op, char *msg, size_t len)
{
	struct hc_link_key k;
	struct hc_error err;
	int rc;

	ck_assert_int_eq(chmod(path, mode), 0);
	hc_error_clear(&err);
	rc = hc_link_key_load_for(path, op, &k, &err);
	snprintf(msg, len, "%s", err.msg);
	return rc;
}

#define REFUSED(path, mode, op, ...)                                                               \
	do {                                                                                       \
		const char *want_[] = {__VA_ARGS__};                                               \
		char m_[512];                                                                      \
		int rc_ = load_mode(path, mode, op, m_, sizeof(m_));                               \
		ck_assert_msg(rc_ == -EPERM, "mode %04o, operators %d: %d (%s)", (unsigned)(mode), \
			      (int)(op), rc_, m_);                                                 \
		ck_assert_msg(strstr(m_, path), "%s", m_);                                         \
		for (size_t i_ = 0; i_ < sizeof(want_) / sizeof(want_[0]); i_++)                   \
			ck_assert_msg(strstr(m_, want_[i_]), "no '%s' in: %s", want_[i_], m_);     \
	} while (0)

#define ACCEPTED(path, mode, op)                                                                   \
	do {                                                                                       \
		char m_[512];                                                                      \
		int rc_ = load_mode(path, mode, op, m_, sizeof(m_));                               \
		ck_assert_msg(rc_ == 0, "mode %04o, operators %d: %d (%s)", (unsigned)(mode),      \
			      (int)(op), rc_, m_);                                                 \
	} while (0)

/* Every refusal of hc_link_key_load_for, and what it accepts: the key must be the daemon's
 * alone (docs/security.md, "Keys"). */
START_TEST(key_file_who_may_read)
{
	char dir[] = "/tmp/hc-test-link-XXXXXX", path[256], other[256];
	const gid_t mine = getegid(), none = (gid_t)-1;
	const gid_t elsewhere = mine + 4242; /* a group the file does not have */
	struct hc_link_key k;
	struct hc_error err;
	struct stat st;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/link.key", dir);
	ck_assert_int_eq(hc_link_key_create(path, &err), 0);
	ck_assert_int_eq(stat(path, &st), 0);
	ck_assert_int_eq(st.st_gid, mine); /* the tests below take the file's group as given */

	/* accepted: the owner's alone, or a group no operator is in, read-only or not */
	ACCEPTED(path, 0600, mine);
	ACCEPTED(path, 0400, mine);
	ACCEPTED(path, 0640, elsewhere);
	ACCEPTED(path, 0440, elsewhere);
	ACCEPTED(path, 0640, none);
	/* readable by the operator group: every operator could sign moves */
	REFUSED(path, 0640, mine, "readable by the operator group", "sudo chgrp headcald");
	REFUSED(path, 0440, mine, "readable by the operator group", "sudo chgrp headcald");
	REFUSED(path, 0740, mine, "readable by the operator group");
	/* the plain loader (a bridge: no operator group) takes it */
	ck_assert_int_eq(hc_link_key_load(path, &k, &err), 0);
	/* writable by its group, whichever it is */
	REFUSED(path, 0620, elsewhere, "writable by its group", "sudo chmod g-w");
	REFUSED(path, 0660, elsewhere, "writable by its group", "sudo chmod g-w");
	REFUSED(path, 0620, none, "writable by its group");
	REFUSED(path, 0620, mine, "writable by its group");
	/* any bit for others */
	REFUSED(path, 0604, elsewhere, "open to other users", "sudo chmod o-rwx");
	REFUSED(path, 0602, elsewhere, "open to other users", "(mode 0602)");
	REFUSED(path, 0601, none, "open to other users");
	REFUSED(path, 0644, none, "open to other users");
	ck_assert_int_eq(chmod(path, 0600), 0);

	/* not a regular file: a directory, a FIFO (opened without blocking) */
	snprintf(other, sizeof(other), "%s/dir.key", dir);
	ck_assert_int_eq(mkdir(other, 0700), 0);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load_for(other, none, &k, &err), -EPERM);
	ck_assert_msg(strstr(err.msg, "not a regular file") && strstr(err.msg, "headcal keygen"),
		      "%s", err.msg);
	rmdir(other);
	snprintf(other, sizeof(other), "%s/fifo.key", dir);
	ck_assert_int_eq(mkfifo(other, 0600), 0);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load_for(other, none, &k, &err), -EPERM);
	ck_assert_msg(strstr(err.msg, "not a regular file"), "%s", err.msg);
	unlink(other);
	/* a symbolic link is followed: what counts is the file read */
	snprintf(other, sizeof(other), "%s/link-to.key", dir);
	ck_assert_int_eq(symlink(path, other), 0);
	ck_assert_int_eq(hc_link_key_load_for(other, mine, &k, &err), 0);
	ck_assert_int_eq(chmod(path, 0640), 0);
	ck_assert_int_eq(hc_link_key_load_for(other, mine, &k, &err), -EPERM);
	ck_assert_int_eq(chmod(path, 0600), 0);
	unlink(other);

	/* the owner: root or the loading process's user; anyone else could rewrite it */
	if (geteuid() == 0) {
		pid_t pid;
		int status;

		ck_assert_int_eq(chown(path, 65534, (gid_t)-1), 0);
		REFUSED(path, 0600, none, "belongs to uid 65534", "sudo chown root");
		ck_assert_int_eq(chown(path, 0, (gid_t)-1), 0);
		ACCEPTED(path, 0600, none);
		/* a daemon that is not root: a root-owned key in its group is taken, a key
		 * owned by another user is not, and one of its own is */
		ck_assert_int_eq(chown(path, 0, 4243), 0);
		ck_assert_int_eq(chmod(path, 0640), 0);
		snprintf(other, sizeof(other), "%s/other.key", dir);
		ck_assert_int_eq(hc_link_key_create(other, &err), 0);
		ck_assert_int_eq(chown(other, 65533, 4243), 0);
		ck_assert_int_eq(chmod(other, 0640), 0);
		ck_assert_int_eq(chmod(dir, 0755), 0);
		pid = fork();
		ck_assert_int_ge(pid, 0);
		if (pid == 0) {
			gid_t g = 4243;
			struct hc_error e2;
			hc_error_clear(&e2);
			if (setgroups(1, &g) < 0 || setgid(4244) < 0 || setuid(65534) < 0)
				_exit(10);
			if (hc_link_key_load_for(path, 4244, &k, &e2) != 0)
				_exit(11); /* root's, group 4243: accepted */
			if (hc_link_key_load_for(path, 4243, &k, &e2) != -EPERM)
				_exit(12); /* but not when 4243 is the operators' group */
			hc_error_clear(&e2);
			if (hc_link_key_load_for(other, 4244, &k, &e2) != -EPERM ||
			    !strstr(e2.msg, "belongs to uid 65533") ||
			    !strstr(e2.msg, "daemon's user (uid 65534)"))
				_exit(13);
			_exit(0);
		}
		ck_assert_int_eq(waitpid(pid, &status, 0), pid);
		ck_assert_msg(WIFEXITED(status) && WEXITSTATUS(status) == 0,
			      "as uid 65534: exit %d", WEXITSTATUS(status));
		unlink(other);
	} else {
		fprintf(stderr, "key_file_who_may_read: not root: the owner cases are not run\n");
	}
	unlink(path);
	rmdir(dir);
}
END_TEST

/* hc_link_key_create_for: given to a group, mode 0640, whatever the umask; a group that cannot
 * be given leaves no file. */
START_TEST(key_file_for_a_group)
{
	char dir[] = "/tmp/hc-test-link-XXXXXX", path[256];
	struct hc_link_key k;
	struct hc_error err;
	struct stat st;
	mode_t old;

	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/link.key", dir);
	old = umask(0077);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_create_for(path, getegid(), &err), 0);
	umask(old);
	ck_assert_int_eq(stat(path, &st), 0);
	ck_assert_int_eq(st.st_mode & 07777, 0640);
	ck_assert_int_eq(st.st_gid, getegid());
	ck_assert_int_eq(hc_link_key_load_for(path, getegid() + 1, &k, &err), 0);
	unlink(path);
	if (geteuid() != 0) { /* a group we are not in: EPERM, and nothing left */
		hc_error_clear(&err);
		ck_assert_int_eq(hc_link_key_create_for(path, 0, &err), -EPERM);
		ck_assert_ptr_nonnull(strstr(err.msg, "cannot give the key file to group 0"));
		ck_assert_int_eq(access(path, F_OK), -1);
	} else {
		ck_assert_int_eq(hc_link_key_create_for(path, 4243, &err), 0);
		ck_assert_int_eq(stat(path, &st), 0);
		ck_assert_int_eq(st.st_gid, 4243);
		ck_assert_int_eq(st.st_mode & 07777, 0640);
		unlink(path);
	}
	rmdir(dir);
}
END_TEST

/* The ACL name (system.posix_acl_access or _default) on fd in the kernel's xattr format: the
 * owner perm_owner, user uid perm_uid (the mask the same), the group and others nothing. */
static int set_acl(int fd, const char *name, uint32_t uid, uint16_t perm_owner, uint16_t perm_uid)
{
	struct {
		uint16_t tag, perm;
		uint32_t id;
	} e[] = {{0x01, perm_owner, UINT32_MAX},
		 {0x02, perm_uid, uid},
		 {0x04, 0, UINT32_MAX},
		 {0x10, perm_uid, UINT32_MAX},
		 {0x20, 0, UINT32_MAX}};
	uint8_t blob[4 + sizeof(e)];
	uint32_t v = htole32(2);
	size_t i, at = 4;

	memcpy(blob, &v, 4);
	for (i = 0; i < sizeof(e) / sizeof(e[0]); i++) {
		uint16_t tag = htole16(e[i].tag), perm = htole16(e[i].perm);
		uint32_t id = htole32(e[i].id);
		memcpy(blob + at, &tag, 2);
		memcpy(blob + at + 2, &perm, 2);
		memcpy(blob + at + 4, &id, 4);
		at += 8;
	}
	return fsetxattr(fd, name, blob, at, 0) < 0 ? -errno : 0;
}

/* An access ACL that lets user uid read the file beside its owner: u::rw-, u:uid:r--, g::---,
 * m::r--, o::--- (what setfacl -m u:UID:r writes on a 0600 file). The mode bits then read
 * 0640 (the group bits show the mask) whatever the file's group. */
static int set_acl_reader(int fd, uint32_t uid)
{
	return set_acl(fd, "system.posix_acl_access", uid, 6, 4);
}

/* A key that carries an ACL: its mode bits do not tell who may read it (setfacl -m u:alice:r
 * leaves a root:headcald 0640 key looking right), so it is refused, saying what to run. The
 * file system must take ACLs: /tmp first, else the working directory (the build tree). */
START_TEST(key_file_with_an_acl)
{
	char tmp[] = "/tmp/hc-test-link-XXXXXX", here[] = "hc-test-link-acl-XXXXXX";
	char *dirs[] = {tmp, here}, *dir = NULL, path[256], msg[512];
	const gid_t elsewhere = getegid() + 4242, none = (gid_t)-1;
	struct hc_link_key k;
	struct hc_error err;
	struct stat st;
	size_t i;
	int fd, rc = -ENOTSUP;

	for (i = 0; i < 2 && rc < 0; i++) {
		ck_assert_ptr_nonnull(mkdtemp(dirs[i]));
		snprintf(path, sizeof(path), "%s/link.key", dirs[i]);
		ck_assert_int_eq(hc_link_key_create(path, &err), 0);
		fd = open(path, O_RDONLY);
		ck_assert_int_ge(fd, 0);
		rc = set_acl_reader(fd, 65534);
		close(fd);
		if (rc < 0) {
			ck_assert_msg(rc == -ENOTSUP, "%s: fsetxattr: %s", path, strerror(-rc));
			fprintf(stderr, "key_file_with_an_acl: %s takes no ACLs\n", dirs[i]);
			unlink(path);
			rmdir(dirs[i]);
		} else {
			dir = dirs[i];
		}
	}
	if (!dir) {
		fprintf(stderr, "key_file_with_an_acl: NOTE: neither /tmp nor the working "
				"directory takes ACLs: not run\n");
		return;
	}
	ck_assert_int_eq(stat(path, &st), 0);
	ck_assert_int_eq(st.st_mode & 07777, 0640); /* what the mode bits say: nothing wrong */
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load_for(path, elsewhere, &k, &err), -EPERM);
	snprintf(msg, sizeof(msg), "sudo setfacl -b %s", path);
	ck_assert_msg(strstr(err.msg, path) && strstr(err.msg, "ACL") && strstr(err.msg, msg), "%s",
		      err.msg);
	hc_error_clear(&err);
	ck_assert_int_eq(hc_link_key_load(path, &k, &err), -EPERM); /* a bridge's too */
	/* setfacl -b: the ACL gone, the same file is taken */
	ck_assert_int_eq(removexattr(path, "system.posix_acl_access"), 0);
	ck_assert_int_eq(hc_link_key_load_for(path, elsewhere, &k, &err), 0);
	ck_assert_int_eq(hc_link_key_load_for(path, none, &k, &err), 0);
	unlink(path);
	/* headcal keygen in a directory whose default ACL gives a user read: the new key must
	 * not inherit it (the loader would refuse it), for the owner alone or for a group */
	fd = open(dir, O_RDONLY | O_DIRECTORY);
	ck_assert_int_ge(fd, 0);
	ck_assert_int_eq(set_acl(fd, "system.posix_acl_default", 65534, 7, 5), 0);
	close(fd);
	for (i = 0; i < 2; i++) {
		hc_error_clear(&err);
		ck_assert_int_eq(hc_link_key_create_for(path, i ? getegid() : none, &err), 0);
		ck_assert_msg(getxattr(path, "system.posix_acl_access", NULL, 0) < 0 &&
				  errno == ENODATA,
			      "keygen %s: the new key inherited the directory's ACL",
			      i ? "for a group" : "alone");
		ck_assert_int_eq(stat(path, &st), 0);
		ck_assert_int_eq(st.st_mode & 07777, i ? 0640 : 0600);
		ck_assert_int_eq(hc_link_key_load_for(path, elsewhere, &k, &err), 0);
		unlink(path);
	}
	rmdir(dir);
}
END_TEST

int main(void)
{
	Suite *s = suite_create("link");
	TCase *tc = tcase_create("core");

	tcase_add_test(tc, vector_request_and_status);
	tcase_add_test(tc, vector_is_the_one_documented);
	tcase_add_test(tc, tag_covers_every_field);
	tcase_add_test(tc, daemon_side);
	tcase_add_test(tc, controller_side);
	tcase_add_test(tc, daemon_followed_ignores_announcements);
	tcase_add_test(tc, daemon_replayed_announcements_lose);
	tcase_add_test(tc, other_robot);
	tcase_add_test(tc, controller_stop_any_nonce);
	tcase_add_test(tc, controller_idle_new_nonce);
	tcase_add_test(tc, key_files);
	tcase_add_test(tc, key_file_who_may_read);
	tcase_add_test(tc, key_file_for_a_group);
	tcase_add_test(tc, key_file_with_an_acl);
	suite_add_tcase(s, tc);
	return harness_run_suite(s);
}
