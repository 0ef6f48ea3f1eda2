/*
 * Smoke test of the kernel's CAN stack on vcan (run by ctest through tests/vcan/run-in-vm).
 *
 *   vcan_smoke selftest IFACE OTHER  CAN_RAW on IFACE: own-message echo (MSG_CONFIRM), kernel
 *                                    filters, SO_TIMESTAMP cmsgs, SO_RXQ_OVFL drop accounting on
 *                                    a flooded socket, isolation from OTHER. TAP-like output.
 *   vcan_smoke send IFACE            send the reference frames, print each as candump -L does
 *                                    ("ID#DATA", uppercase hex) on stdout
 *   vcan_smoke recv IFACE N          print "ready" once bound, then N received frames the same way
 *
 * Exit status: 0 when every check passed, 1 when one failed, 2 on a usage or setup error.
 */
#include <errno.h>
#include <inttypes.h>
#include <net/if.h>
#include <poll.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

/* Generous: guest code under TCG runs 7-25 times slower than on the host (docs/vcan.md). */
#define WAIT_MS 20000

static int failures;
static int checks;

static void check(bool ok, const char *fmt, ...)
{
	va_list ap;

	checks++;
	if (!ok)
		failures++;
	printf("%s %d - ", ok ? "ok" : "not ok", checks);
	va_start(ap, fmt);
	vprintf(fmt, ap);
	va_end(ap);
	putchar('\n');
	fflush(stdout);
}

static void die(const char *what)
{
	fprintf(stderr, "vcan_smoke: %s: %s\n", what, strerror(errno));
	exit(2);
}

static int sock_open(const char *ifname, bool own, bool stamps)
{
	struct sockaddr_can addr = {.can_family = AF_CAN};
	int one = 1;
	int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);

	if (s < 0)
		die("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
	addr.can_ifindex = (int)if_nametoindex(ifname);
	if (addr.can_ifindex == 0)
		die(ifname);
	if (own && setsockopt(s, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof(one)) < 0)
		die("CAN_RAW_RECV_OWN_MSGS");
	if (stamps && setsockopt(s, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) < 0)
		die("SO_TIMESTAMP");
	if (stamps && setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) < 0)
		die("SO_RXQ_OVFL");
	if (bind(s, (struct sockaddr *)&addr, sizeof(addr)) < 0)
		die("bind");
	return s;
}

static void set_filters(int s, const struct can_filter *f, size_t n)
{
	if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, f, (socklen_t)(n * sizeof(*f))) < 0)
		die("CAN_RAW_FILTER");
}

/* Write one frame, waiting for room when the interface queue is full (ENOBUFS). */
static void send_frame(int s, const struct can_frame *f)
{
	for (;;) {
		ssize_t n = write(s, f, sizeof(*f));

		if (n == (ssize_t)sizeof(*f))
			return;
		if (n < 0 && errno == ENOBUFS) {
			struct pollfd p = {.fd = s, .events = POLLOUT};

			poll(&p, 1, 10);
			continue;
		}
		if (n < 0 && errno == EINTR)
			continue;
		die("write");
	}
}

struct rx {
	struct can_frame f;
	int flags;
	bool have_stamp;
	struct timeval stamp;
	bool have_ovfl;
	uint32_t ovfl;
};

/* Receive one frame with its control messages; false when none came within ms. */
static bool recv_frame(int s, struct rx *rx, int ms)
{
	struct pollfd p = {.fd = s, .events = POLLIN};
	struct iovec iov = {.iov_base = &rx->f, .iov_len = sizeof(rx->f)};
	char ctrl[CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t))];
	struct msghdr msg = {
	    .msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl, .msg_controllen = sizeof(ctrl)};
	struct cmsghdr *c;
	ssize_t n;
	int r;

	do
		r = poll(&p, 1, ms);
	while (r < 0 && errno == EINTR);
	if (r < 0)
		die("poll");
	if (r == 0)
		return false;
	n = recvmsg(s, &msg, 0);
	if (n < 0)
		die("recvmsg");
	if (n != (ssize_t)sizeof(struct can_frame)) {
		fprintf(stderr, "vcan_smoke: recvmsg returned %zd bytes\n", n);
		exit(2);
	}
	rx->flags = msg.msg_flags;
	rx->have_stamp = false;
	rx->have_ovfl = false;
	rx->ovfl = 0; /* the kernel adds SO_RXQ_OVFL only once the count is not zero */
	for (c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
		if (c->cmsg_level != SOL_SOCKET)
			continue;
		if (c->cmsg_type == SO_TIMESTAMP) {
			memcpy(&rx->stamp, CMSG_DATA(c), sizeof(rx->stamp));
			rx->have_stamp = true;
		} else if (c->cmsg_type == SO_RXQ_OVFL) {
			memcpy(&rx->ovfl, CMSG_DATA(c), sizeof(rx->ovfl));
			rx->have_ovfl = true;
		}
	}
	return true;
}

static int64_t now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t tv_us(const struct timeval *tv)
{
	return (int64_t)tv->tv_sec * 1000000 + tv->tv_usec;
}

static bool same_frame(const struct can_frame *a, const struct can_frame *b)
{
	return a->can_id == b->can_id && a->len == b->len &&
	       ((a->can_id & CAN_RTR_FLAG) || memcmp(a->data, b->data, a->len) == 0);
}

/* The frame as candump -L prints it after the interface name: 123#DEADBEEF, 12345678#R. */
static void format_frame(const struct can_frame *f, char *buf, size_t size)
{
	int n;

	if (f->can_id & CAN_EFF_FLAG)
		n = snprintf(buf, size, "%08" PRIX32 "#", f->can_id & CAN_EFF_MASK);
	else
		n = snprintf(buf, size, "%03" PRIX32 "#", f->can_id & CAN_SFF_MASK);
	if (f->can_id & CAN_RTR_FLAG) {
		snprintf(buf + n, size - (size_t)n, "R");
		return;
	}
	for (unsigned i = 0; i < f->len && i < CAN_MAX_DLEN; i++)
		n += snprintf(buf + n, size - (size_t)n, "%02X", f->data[i]);
}

static struct can_frame frame(canid_t id, unsigned len, const char *data)
{
	struct can_frame f = {.can_id = id, .len = (uint8_t)len};

	if (data)
		memcpy(f.data, data, len);
	return f;
}

/* The reference set for the can-utils cross-check: every DLC, both ID widths, RTR. */
static size_t reference_frames(struct can_frame *out)
{
	static const char bytes[] = "\x01\x23\x45\x67\x89\xAB\xCD\xEF";
	size_t n = 0;

	for (unsigned len = 0; len <= 8; len++)
		out[n++] = frame(0x100 + len, len, bytes);
	out[n++] = frame(0x7FF, 8, "\xFF\x00\xFF\x00\x80\x7F\x01\xFE");
	out[n++] = frame(0x000, 1, "\x00");
	out[n++] = frame(CAN_EFF_FLAG | 0x1ABCDEF0, 4, "\xDE\xAD\xBE\xEF");
	out[n++] = frame(CAN_EFF_FLAG | 0x00000123, 2, "\x12\x34");
	out[n++] = frame(CAN_EFF_FLAG | CAN_EFF_MASK, 8, "\x10\x20\x30\x40\x50\x60\x70\x80");
	out[n++] = frame(CAN_RTR_FLAG | 0x321, 0, NULL);
	out[n++] = frame(CAN_EFF_FLAG | CAN_RTR_FLAG | 0x0ABCDE01, 0, NULL);
	return n;
}

static int cmd_send(const char *ifname)
{
	struct can_frame f[32];
	size_t n = reference_frames(f);
	int s = sock_open(ifname, false, false);
	char buf[64];

	for (size_t i = 0; i < n; i++) {
		send_frame(s, &f[i]);
		format_frame(&f[i], buf, sizeof(buf));
		printf("%s\n", buf);
	}
	close(s);
	return 0;
}

static int cmd_recv(const char *ifname, long count)
{
	int s = sock_open(ifname, false, false);
	struct rx rx;
	char buf[64];

	printf("ready\n");
	fflush(stdout);
	for (long i = 0; i < count; i++) {
		if (!recv_frame(s, &rx, WAIT_MS)) {
			fprintf(stderr,
				"vcan_smoke: recv: frame %ld of %ld did not come in %d ms\n", i + 1,
				count, WAIT_MS);
			return 1;
		}
		format_frame(&rx.f, buf, sizeof(buf));
		printf("%s\n", buf);
		fflush(stdout);
	}
	close(s);
	return 0;
}

/* Own messages come back flagged MSG_CONFIRM, stamped between send and receive, ovfl 0. */
static void test_own_and_filters(const char *ifname)
{
	const struct can_filter filters[] = {
	    {.can_id = 0x123, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
	    {.can_id = CAN_EFF_FLAG | 0x1ABCDE0, .can_mask = CAN_EFF_MASK | CAN_EFF_FLAG},
	};
	const struct can_frame sent[] = {
	    frame(0x123, 8, "\x01\x02\x03\x04\x05\x06\x07\x08"), /* passes filter 0 */
	    frame(0x124, 1, "\xAA"),				 /* filtered out */
	    frame(CAN_EFF_FLAG | 0x123, 2, "\xBB\xCC"),		 /* EFF: not filter 0 */
	    frame(CAN_RTR_FLAG | 0x123, 0, NULL),		 /* RTR: not filter 0 */
	    frame(CAN_EFF_FLAG | 0x1ABCDE0, 3, "\x11\x22\x33"),	 /* passes filter 1 */
	    frame(0x123, 0, NULL),				 /* passes filter 0: the end */
	};
	const bool passes[] = {true, false, false, false, true, true};
	const size_t n = sizeof(sent) / sizeof(sent[0]);
	int tx = sock_open(ifname, true, true);
	int rxs = sock_open(ifname, false, true);
	int64_t t_sent[sizeof(sent) / sizeof(sent[0])];
	bool own_ok = true, flag_ok = true, stamp_ok = true, ovfl_ok = true;
	struct rx rx;

	set_filters(rxs, filters, sizeof(filters) / sizeof(filters[0]));
	for (size_t i = 0; i < n; i++) {
		int64_t t0 = now_us(), t1;

		send_frame(tx, &sent[i]);
		t_sent[i] = t0;
		if (!recv_frame(tx, &rx, WAIT_MS)) {
			check(false, "own message %zu came back on the sending socket", i);
			own_ok = false;
			continue;
		}
		t1 = now_us();
		own_ok = own_ok && same_frame(&rx.f, &sent[i]);
		flag_ok = flag_ok && (rx.flags & MSG_CONFIRM);
		stamp_ok = stamp_ok && rx.have_stamp && tv_us(&rx.stamp) >= t0 - 1 &&
			   tv_us(&rx.stamp) <= t1 + 1;
		ovfl_ok = ovfl_ok && rx.ovfl == 0;
	}
	check(own_ok, "CAN_RAW_RECV_OWN_MSGS: all %zu frames come back, unchanged, in order", n);
	check(flag_ok, "own messages carry MSG_CONFIRM");
	check(stamp_ok, "own messages carry an SO_TIMESTAMP between send and receive");
	check(ovfl_ok, "own messages report no drops (no SO_RXQ_OVFL, or 0)");

	own_ok = flag_ok = stamp_ok = ovfl_ok = true;
	size_t got = 0;
	for (size_t i = 0; i < n; i++) {
		if (!passes[i])
			continue;
		if (!recv_frame(rxs, &rx, WAIT_MS)) {
			own_ok = false;
			break;
		}
		got++;
		own_ok = own_ok && same_frame(&rx.f, &sent[i]);
		flag_ok = flag_ok && !(rx.flags & MSG_CONFIRM);
		stamp_ok = stamp_ok && rx.have_stamp && tv_us(&rx.stamp) >= t_sent[i] - 1 &&
			   tv_us(&rx.stamp) <= now_us() + 1;
		ovfl_ok = ovfl_ok && rx.ovfl == 0;
	}
	check(own_ok && got == 3, "kernel filters: the 3 matching frames of %zu arrive in order",
	      n);
	check(!recv_frame(rxs, &rx, 0), "kernel filters: nothing else is queued");
	check(flag_ok, "frames from another socket carry no MSG_CONFIRM");
	check(stamp_ok, "received frames carry an SO_TIMESTAMP after their send");
	check(ovfl_ok, "received frames report no drops while nothing was dropped");
	close(tx);
	close(rxs);
}

/*
 * A socket with the smallest receive buffer, flooded without reading: the kernel drops frames
 * and SO_RXQ_OVFL says how many were dropped before each frame it kept. Exact accounting.
 */
static void test_overflow(const char *ifname)
{
	const struct can_filter only = {.can_id = 0x300, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG};
	const uint32_t total = 2000;
	int tx = sock_open(ifname, false, false);
	int rxs = sock_open(ifname, false, true);
	int tiny = 1;
	bool order_ok = true, count_ok = true, any_ovfl = false;
	uint32_t kept = 0, last_seq = 0;
	struct rx rx;

	set_filters(tx, NULL, 0);
	set_filters(rxs, &only, 1);
	if (setsockopt(rxs, SOL_SOCKET, SO_RCVBUF, &tiny, sizeof(tiny)) < 0)
		die("SO_RCVBUF");
	/* Four bursts, drained in between: later bursts' kept frames follow earlier drops. */
	for (uint32_t seq = 0; seq < total; seq++) {
		struct can_frame f = frame(0x300, 4, NULL);

		memcpy(f.data, &seq, sizeof(seq));
		send_frame(tx, &f);
		if ((seq + 1) % (total / 4) != 0)
			continue;
		while (recv_frame(rxs, &rx, 0)) {
			uint32_t got;

			memcpy(&got, rx.f.data, sizeof(got));
			order_ok = order_ok && (kept == 0 || got > last_seq) && got <= seq;
			/* Frames dropped before this one = its number - frames kept before it. */
			count_ok = count_ok && rx.ovfl == got - kept;
			any_ovfl = any_ovfl || (rx.have_ovfl && rx.ovfl > 0);
			last_seq = got;
			kept++;
		}
	}
	check(kept > 0 && kept < total,
	      "flood of %" PRIu32 " frames: %" PRIu32 " kept, %" PRIu32
	      " dropped by the small receive buffer (4 bursts)",
	      total, kept, total - kept);
	check(order_ok, "kept frames are in order");
	check(any_ovfl,
	      "kept frames after drops carry an SO_RXQ_OVFL control message with the count");
	check(count_ok, "each kept frame's SO_RXQ_OVFL = frames dropped before it");

	/* After draining, one more frame is kept and carries the total drop count. */
	struct can_frame end = frame(0x300, 4, NULL);
	memcpy(end.data, &total, sizeof(total));
	send_frame(tx, &end);
	bool got = recv_frame(rxs, &rx, WAIT_MS);
	check(got && rx.have_ovfl && rx.ovfl == total - kept,
	      "a frame after the drain reports all %" PRIu32 " drops (got %" PRIu32 ")",
	      total - kept, got && rx.have_ovfl ? rx.ovfl : 0);
	close(tx);
	close(rxs);
}

/* Frames sent on one vcan do not appear on the other. */
static void test_isolation(const char *ifname, const char *other)
{
	int a = sock_open(ifname, false, false);
	int b = sock_open(other, false, false);
	int ra = sock_open(ifname, false, false);
	int rb = sock_open(other, false, false);
	struct can_frame on_a = frame(0x555, 1, "\x0A");
	struct can_frame on_b = frame(0x556, 1, "\x0B");
	struct rx rx;

	send_frame(a, &on_a);
	send_frame(b, &on_b);
	bool got = recv_frame(rb, &rx, WAIT_MS);
	check(got && same_frame(&rx.f, &on_b), "%s: the first frame is its own, not %s's", other,
	      ifname);
	got = recv_frame(ra, &rx, WAIT_MS);
	check(got && same_frame(&rx.f, &on_a), "%s: the first frame is its own, not %s's", ifname,
	      other);
	close(a);
	close(b);
	close(ra);
	close(rb);
}

static int cmd_selftest(const char *ifname, const char *other)
{
	int64_t t0 = now_us();

	test_own_and_filters(ifname);
	test_overflow(ifname);
	test_isolation(ifname, other);
	printf("1..%d\n# %d of %d checks failed; %.2f s\n", checks, failures, checks,
	       (double)(now_us() - t0) / 1e6);
	return failures ? 1 : 0;
}

int main(int argc, char **argv)
{
	if (argc == 4 && strcmp(argv[1], "selftest") == 0)
		return cmd_selftest(argv[2], argv[3]);
	if (argc == 3 && strcmp(argv[1], "send") == 0)
		return cmd_send(argv[2]);
	if (argc == 4 && strcmp(argv[1], "recv") == 0)
		return cmd_recv(argv[2], strtol(argv[3], NULL, 10));
	fprintf(stderr, "usage: vcan_smoke selftest IFACE OTHER | send IFACE | recv IFACE N\n");
	return 2;
}
