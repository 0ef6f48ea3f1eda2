/* The CAN backend vtable and handle (as libmodbus's modbus-private.h): the shared front in
 * src/can.c calls through it; src/can_socketcan.c and src/can_local.c each fill one. For the
 * library's own files only: users go through hc_can.h. */
#ifndef HC_CAN_PRIVATE_H
#define HC_CAN_PRIVATE_H

#include "hc_can.h"

struct hc_can;

struct hc_can_backend_ops {
	const char *name;
	int (*open)(struct hc_can *can, struct hc_error *err);
	void (*close)(struct hc_can *can);
	int (*set_filters)(struct hc_can *can); /* from can->filters */
	/* one frame, non-blocking: 1, 0 (none), -errno */
	int (*recv)(struct hc_can *can, struct hc_can_rx *rx);
	/* one frame, non-blocking: 0, -EAGAIN/-ENOBUFS (queue it), -errno */
	int (*send)(struct hc_can *can, const struct can_frame *f);
	int (*reopen)(struct hc_can *can); /* after ENODEV; 0 or -errno */
};

#define HC_LOCAL_MAX_PEERS 64

struct hc_local_peer {
	char name[64]; /* file name in the bus directory */
	uint32_t id;   /* sender id found in its datagrams */
	uint32_t next_seq;
	int have_seq;
};

struct hc_can {
	struct hc_can_opts opts;
	const struct hc_can_backend_ops *ops;
	int fd;
	struct can_filter filters[HC_CAN_MAX_FILTERS];
	int nfilters;
	struct hc_can_stats stats;
	uint32_t last_ovfl; /* SO_RXQ_OVFL counter last seen */
	int have_ovfl;
	struct can_frame txq[HC_CAN_TXQ_LEN];
	int txq_head, txq_len;
	int64_t next_reopen_ns;
	/* local backend */
	int dirfd;
	uint32_t self_id;
	uint32_t tx_seq;
	char self_name[64];
	int64_t peers_checked_ns;
	int64_t dir_mtime_ns;
	struct hc_local_peer peers[HC_LOCAL_MAX_PEERS];
	int npeers;
	struct hc_local_peer senders[HC_LOCAL_MAX_PEERS]; /* receive side sequence tracking */
	int nsenders;
	char dents[8192]; /* getdents64 buffer: no opendir/readdir (they allocate) */
};

extern const struct hc_can_backend_ops hc_can_socketcan_ops;
extern const struct hc_can_backend_ops hc_can_local_ops;

/* Shared by backends: account an error frame into stats. */
void hc_can_account_error(struct hc_can *can, const struct can_frame *f);

#endif
