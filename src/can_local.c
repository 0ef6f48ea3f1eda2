/* The local backend: a "bus" is a directory of AF_UNIX datagram sockets, one per endpoint.
 * A frame sent goes to every other endpoint found there; a receiver applies the CAN_RAW filter
 * semantics in software and counts lost frames from each sender's sequence numbers (a full
 * receive queue makes the sender's datagram fail with EAGAIN, as a full socket buffer drops a
 * frame on SocketCAN). The directory is read with getdents64 into a preallocated buffer, so
 * sending stays allocation-free. */
#include "hc_can.h"
#include "hc_clock.h"
#include "can_private.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#define LOCAL_MAGIC  0x48434331u /* "HCC1" */
#define RESCAN_NS    100000000LL /* look for new endpoints at least every 100 ms */
#define LOCAL_PREFIX "ep-"

struct local_dgram {
	uint32_t magic;
	uint32_t sender;
	uint32_t seq;
	uint32_t reserved;
	struct can_frame frame;
};

struct linux_dirent64 {
	uint64_t d_ino;
	int64_t d_off;
	unsigned short d_reclen;
	unsigned char d_type;
	char d_name[];
};

static atomic_uint endpoint_counter;

static int peer_addr(const struct hc_can *can, const char *name, struct sockaddr_un *a)
{
	int n;

	memset(a, 0, sizeof(*a));
	a->sun_family = AF_UNIX;
	n = snprintf(a->sun_path, sizeof(a->sun_path), "%s/%s", can->opts.name, name);
	return n > 0 && (size_t)n < sizeof(a->sun_path) ? 0 : -ENAMETOOLONG;
}

/* Read the bus directory again (getdents64 on the kept directory fd). */
static void rescan(struct hc_can *can)
{
	long n;
	int np = 0;

	can->peers_checked_ns = hc_clock_mono_ns();
	if (lseek(can->dirfd, 0, SEEK_SET) < 0)
		return;
	while ((n = syscall(SYS_getdents64, can->dirfd, can->dents, sizeof(can->dents))) > 0) {
		long off = 0;
		while (off < n) {
			struct linux_dirent64 *d = (struct linux_dirent64 *)(can->dents + off);
			off += d->d_reclen;
			if (strncmp(d->d_name, LOCAL_PREFIX, strlen(LOCAL_PREFIX)) != 0)
				continue;
			if (!can->opts.recv_own && strcmp(d->d_name, can->self_name) == 0)
				continue;
			if (np == HC_LOCAL_MAX_PEERS ||
			    strlen(d->d_name) >= sizeof(can->peers[0].name))
				continue;
			snprintf(can->peers[np].name, sizeof(can->peers[np].name), "%s", d->d_name);
			np++;
		}
	}
	can->npeers = np;
}

/* Did an endpoint come or go? Directory times are kept at the kernel's coarse clock tick, so
 * a change within the tick of the last scan could hide behind an unchanged time: while the
 * time is that recent, look again anyway. */
static int dir_changed(struct hc_can *can)
{
	struct stat st;
	struct timespec now;
	int64_t m, n;

	if (fstat(can->dirfd, &st) < 0)
		return 0;
	m = hc_clock_ts_ns(&st.st_mtim);
	clock_gettime(CLOCK_REALTIME_COARSE, &now); /* the clock file times come from */
	n = hc_clock_ts_ns(&now);
	if (m != can->dir_mtime_ns || n - m < 20000000LL) {
		can->dir_mtime_ns = m;
		return 1;
	}
	return 0;
}

static int lo_set_filters(struct hc_can *can)
{
	(void)can; /* software filters: applied at receive from can->filters */
	return 0;
}

static void lo_close(struct hc_can *can)
{
	if (can->fd >= 0) {
		struct sockaddr_un a;
		close(can->fd);
		if (peer_addr(can, can->self_name, &a) == 0)
			unlink(a.sun_path);
	}
	if (can->dirfd >= 0)
		close(can->dirfd);
	can->fd = -1;
	can->dirfd = -1;
}

static int lo_open(struct hc_can *can, struct hc_error *err)
{
	const char *dir = can->opts.name;
	struct sockaddr_un a;
	int one = 1;
	unsigned k = atomic_fetch_add(&endpoint_counter, 1);

	if (mkdir(dir, 0770) < 0 && errno != EEXIST)
		return hc_error_set(err, -errno, "CAN local bus %s: mkdir: %s", dir,
				    strerror(errno));
	can->dirfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (can->dirfd < 0)
		return hc_error_set(err, -errno, "CAN local bus %s: %s", dir, strerror(errno));
	can->self_id = ((uint32_t)getpid() << 8) ^ k;
	snprintf(can->self_name, sizeof(can->self_name), LOCAL_PREFIX "%d-%u", (int)getpid(), k);
	if (peer_addr(can, can->self_name, &a) < 0)
		return hc_error_set(err, -ENAMETOOLONG,
				    "CAN local bus %s: path too long for a unix socket (%zu bytes "
				    "at most)",
				    dir, sizeof(a.sun_path) - 24);
	can->fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (can->fd < 0)
		return hc_error_set(err, -errno, "CAN local bus %s: socket: %s", dir,
				    strerror(errno));
	unlink(a.sun_path); /* a stale endpoint of a dead process with our pid */
	if (bind(can->fd, (struct sockaddr *)&a, sizeof(a)) < 0)
		return hc_error_set(err, -errno, "CAN local bus %s: bind %s: %s", dir, a.sun_path,
				    strerror(errno));
	/* a unix datagram stays charged to its sender's buffer until it is read: size both */
	if (can->opts.rcvbuf > 0) {
		const int *b = &can->opts.rcvbuf;
		if (setsockopt(can->fd, SOL_SOCKET, SO_RCVBUFFORCE, b, sizeof(*b)) < 0)
			setsockopt(can->fd, SOL_SOCKET, SO_RCVBUF, b, sizeof(*b));
		if (setsockopt(can->fd, SOL_SOCKET, SO_SNDBUFFORCE, b, sizeof(*b)) < 0)
			setsockopt(can->fd, SOL_SOCKET, SO_SNDBUF, b, sizeof(*b));
	}
	setsockopt(can->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one));
	dir_changed(can);
	rescan(can);
	return 0;
}

static int lo_reopen(struct hc_can *can)
{
	(void)can;
	return -ENOTSUP; /* a directory bus does not go away */
}

static int track_seq(struct hc_can *can, const struct local_dgram *d)
{
	int i;

	for (i = 0; i < can->nsenders; i++)
		if (can->senders[i].id == d->sender)
			break;
	if (i == can->nsenders) {
		if (can->nsenders == HC_LOCAL_MAX_PEERS)
			i = (int)(d->sender % HC_LOCAL_MAX_PEERS); /* forget one */
		else
			can->nsenders++;
		can->senders[i].id = d->sender;
		can->senders[i].next_seq = d->seq + 1;
		return 1; /* a new sender: it may be a new endpoint, look at the directory */
	}
	can->stats.rx_drops += (uint32_t)(d->seq - can->senders[i].next_seq);
	can->senders[i].next_seq = d->seq + 1;
	return 0;
}

static int lo_recv(struct hc_can *can, struct hc_can_rx *rx)
{
	char ctrl[CMSG_SPACE(sizeof(struct timespec))];
	struct local_dgram d;
	struct iovec iov = {.iov_base = &d, .iov_len = sizeof(d)};
	struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1};
	struct cmsghdr *c;
	ssize_t n;

	for (;;) {
		msg.msg_control = ctrl;
		msg.msg_controllen = sizeof(ctrl);
		n = recvmsg(can->fd, &msg, MSG_DONTWAIT);
		if (n < 0) {
			if (errno == EINTR)
				continue;
			if (errno == EAGAIN || errno == EWOULDBLOCK)
				return 0;
			return -errno;
		}
		if ((size_t)n != sizeof(d) || d.magic != LOCAL_MAGIC)
			continue;
		if (track_seq(can, &d))
			can->peers_checked_ns = 0;
		if (d.sender == can->self_id && !can->opts.recv_own)
			continue;
		if (!hc_can_filters_match(can->filters, can->nfilters, can->opts.err_mask,
					  d.frame.can_id))
			continue;
		break;
	}
	rx->frame = d.frame;
	rx->flags = 0;
	for (c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
		if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
			memcpy(&rx->ts, CMSG_DATA(c), sizeof(rx->ts));
			rx->flags |= HC_CAN_RX_KERNTS;
		}
	if (!(rx->flags & HC_CAN_RX_KERNTS))
		clock_gettime(CLOCK_REALTIME, &rx->ts);
	return 1;
}

static int lo_send(struct hc_can *can, const struct can_frame *f)
{
	struct local_dgram d = {.magic = LOCAL_MAGIC, .sender = can->self_id, .seq = can->tx_seq++};
	int i;

	d.frame = *f;
	if (dir_changed(can) || hc_clock_mono_ns() - can->peers_checked_ns > RESCAN_NS)
		rescan(can);
	for (i = 0; i < can->npeers; i++) {
		struct sockaddr_un a;
		ssize_t n;

		if (peer_addr(can, can->peers[i].name, &a) < 0)
			continue;
		do
			n = sendto(can->fd, &d, sizeof(d), MSG_DONTWAIT, (struct sockaddr *)&a,
				   sizeof(a));
		while (n < 0 && errno == EINTR);
		if (n < 0 && errno == ECONNREFUSED) {
			/* nobody bound: the endpoint of a process that died */
			unlink(a.sun_path);
			can->peers[i] = can->peers[--can->npeers];
			i--;
		} else if (n < 0 && errno == ENOENT) {
			can->peers[i] = can->peers[--can->npeers];
			i--;
		}
		/* EAGAIN: that receiver's queue is full; it sees the gap in our sequence */
	}
	return 0;
}

const struct hc_can_backend_ops hc_can_local_ops = {
    .name = "local",
    .open = lo_open,
    .close = lo_close,
    .set_filters = lo_set_filters,
    .recv = lo_recv,
    .send = lo_send,
    .reopen = lo_reopen,
};
