/* The SocketCAN backend: one CAN_RAW socket, as can-utils candump sets it up (kernel filters,
 * error mask, SO_TIMESTAMPNS and SO_RXQ_OVFL read from recvmsg control messages). */
#include "hc_can.h"
#include "can_private.h"

#include <errno.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can/raw.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

/* Messages only when asked: a reopen from the real-time thread passes err = NULL and must not
 * format (strerror may load translations). Arguments are evaluated only when err is set. */
#define FAIL(code, ...) (err ? hc_error_set(err, code, __VA_ARGS__) : (code))

static int sc_set_filters(struct hc_can *can)
{
	static const struct can_filter all = {.can_id = 0, .can_mask = 0};
	const struct can_filter *f = can->nfilters ? can->filters : &all;
	int n = can->nfilters ? can->nfilters : 1;

	if (setsockopt(can->fd, SOL_CAN_RAW, CAN_RAW_FILTER, f, sizeof(*f) * (size_t)n) < 0)
		return -errno;
	return 0;
}

static int sc_setup(struct hc_can *can, struct hc_error *err)
{
	const char *name = can->opts.name;
	struct sockaddr_can addr = {.can_family = AF_CAN};
	struct ifreq ifr;
	int one = 1, rc;
	can_err_mask_t em = can->opts.err_mask;

	can->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (can->fd < 0)
		return FAIL(-errno,
			    "CAN %s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s (is the can-raw "
			    "module loaded? use backend = local where the kernel has no CAN)",
			    name, strerror(errno));
	if (strlen(name) >= IFNAMSIZ)
		return FAIL(-EINVAL, "CAN %s: interface name longer than %d", name, IFNAMSIZ - 1);
	memset(&ifr, 0, sizeof(ifr));
	strcpy(ifr.ifr_name, name);
	if (ioctl(can->fd, SIOCGIFINDEX, &ifr) < 0)
		return FAIL(-errno, "CAN %s: no such interface: %s", name, strerror(errno));
	addr.can_ifindex = ifr.ifr_ifindex;
	rc = sc_set_filters(can);
	if (rc < 0)
		return FAIL(rc, "CAN %s: setsockopt CAN_RAW_FILTER: %s", name, strerror(-rc));
	if (em && setsockopt(can->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof(em)) < 0)
		return FAIL(-errno, "CAN %s: setsockopt CAN_RAW_ERR_FILTER: %s", name,
			    strerror(errno));
	if (can->opts.recv_own &&
	    setsockopt(can->fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof(one)) < 0)
		return FAIL(-errno, "CAN %s: setsockopt CAN_RAW_RECV_OWN_MSGS: %s", name,
			    strerror(errno));
	if (can->opts.rcvbuf > 0) {
		int sz = can->opts.rcvbuf;
		/* SO_RCVBUFFORCE passes net.core.rmem_max with CAP_NET_ADMIN; else capped */
		if (setsockopt(can->fd, SOL_SOCKET, SO_RCVBUFFORCE, &sz, sizeof(sz)) < 0 &&
		    setsockopt(can->fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof(sz)) < 0)
			return FAIL(-errno, "CAN %s: setsockopt SO_RCVBUF %d: %s", name, sz,
				    strerror(errno));
	}
	if (setsockopt(can->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) < 0)
		return FAIL(-errno, "CAN %s: setsockopt SO_TIMESTAMPNS: %s", name, strerror(errno));
	if (setsockopt(can->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) < 0)
		return FAIL(-errno, "CAN %s: setsockopt SO_RXQ_OVFL: %s", name, strerror(errno));
	if (bind(can->fd, (struct sockaddr *)&addr, sizeof(addr)) < 0)
		return FAIL(-errno, "CAN %s: bind: %s", name, strerror(errno));
	can->last_ovfl = 0; /* a new socket counts from zero */
	return 0;
}

static void sc_close(struct hc_can *can)
{
	if (can->fd >= 0)
		close(can->fd);
	can->fd = -1;
}

static int sc_open(struct hc_can *can, struct hc_error *err)
{
	return sc_setup(can, err);
}

static int sc_reopen(struct hc_can *can)
{
	int rc;

	sc_close(can);
	rc = sc_setup(can, NULL);
	if (rc < 0)
		sc_close(can);
	return rc;
}

static int sc_recv(struct hc_can *can, struct hc_can_rx *rx)
{
	char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t))];
	struct iovec iov = {.iov_base = &rx->frame, .iov_len = sizeof(rx->frame)};
	struct msghdr msg = {
	    .msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl, .msg_controllen = sizeof(ctrl)};
	struct cmsghdr *c;
	ssize_t n;

	for (;;) {
		msg.msg_controllen = sizeof(ctrl);
		n = recvmsg(can->fd, &msg, MSG_DONTWAIT);
		if (n < 0) {
			if (errno == EINTR)
				continue;
			if (errno == EAGAIN || errno == EWOULDBLOCK)
				return 0;
			return -errno;
		}
		if ((size_t)n == sizeof(struct can_frame))
			break;
		/* a CAN FD frame cannot arrive (CAN_RAW_FD_FRAMES is off); skip oddities */
	}
	rx->flags = 0;
	rx->ts.tv_sec = 0;
	rx->ts.tv_nsec = 0;
	for (c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
		if (c->cmsg_level != SOL_SOCKET)
			continue;
		if (c->cmsg_type == SCM_TIMESTAMPNS) {
			memcpy(&rx->ts, CMSG_DATA(c), sizeof(rx->ts));
			rx->flags |= HC_CAN_RX_KERNTS;
		} else if (c->cmsg_type == SO_RXQ_OVFL) {
			uint32_t ovfl;
			memcpy(&ovfl, CMSG_DATA(c), sizeof(ovfl));
			can->stats.rx_drops += (uint32_t)(ovfl - can->last_ovfl);
			can->last_ovfl = ovfl;
		}
	}
	if (!(rx->flags & HC_CAN_RX_KERNTS))
		clock_gettime(CLOCK_REALTIME, &rx->ts);
	return 1;
}

static int sc_send(struct hc_can *can, const struct can_frame *f)
{
	for (;;) {
		ssize_t n = send(can->fd, f, sizeof(*f), MSG_DONTWAIT);
		if (n == (ssize_t)sizeof(*f))
			return 0;
		if (n < 0 && errno == EINTR)
			continue;
		return n < 0 ? -errno : -EIO;
	}
}

const struct hc_can_backend_ops hc_can_socketcan_ops = {
    .name = "socketcan",
    .open = sc_open,
    .close = sc_close,
    .set_filters = sc_set_filters,
    .recv = sc_recv,
    .send = sc_send,
    .reopen = sc_reopen,
};
