/* CAN access: one small interface over two backends that carry the same struct can_frame.
 *
 * - socketcan: a CAN_RAW socket on a kernel interface (can0, vcan0). Kernel filters for the
 *   configured ids only, per-frame kernel receive timestamps (SO_TIMESTAMPNS), drop counting
 *   (SO_RXQ_OVFL), SO_RCVBUF sized for bursts, error frames (CAN_RAW_ERR_FILTER) decoded and
 *   counted, an interface taken down and up again survived, ENOBUFS on send queued and retried.
 * - local: AF_UNIX datagram sockets in a bus directory; every endpoint sees every other
 *   endpoint's frames, as on a bus (not its own, as CAN_RAW without RECV_OWN_MSGS). The same
 *   filter semantics in software; drops counted from per-sender sequence numbers. It lets the
 *   simulated cell and the demo run on kernels without CAN.
 *
 * Everything above (decoding, CANopen, the acquisition thread) is shared. Context: open/close
 * are init only; recv/send/flush/stats are real-time safe (syscalls only, no allocation); a
 * handle is used by one thread at a time. */
#ifndef HC_CAN_H
#define HC_CAN_H

#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include <linux/can.h>

#include <headcal/hc_can_cfg.h>
#include <headcal/hc_error.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HC_CAN_MAX_FILTERS 64
#define HC_CAN_TXQ_LEN	   32 /* frames kept for retry after ENOBUFS/EAGAIN */

struct hc_can_opts {
	enum hc_can_backend backend;
	char name[HC_CAN_NAME_MAX]; /* socketcan: interface ("can0"); local: bus directory */
	int rcvbuf;		    /* bytes asked for SO_RCVBUF (0: kernel default) */
	can_err_mask_t err_mask;    /* error classes wanted (CAN_ERR_MASK: all; 0: none) */
	int recv_own;		    /* also receive own frames (tests) */
};

/* Flags of a received frame. */
#define HC_CAN_RX_ERR	 0x1 /* an error frame (can_id has CAN_ERR_FLAG) */
#define HC_CAN_RX_KERNTS 0x2 /* ts came from the kernel (else from clock_gettime at read) */

struct hc_can_rx {
	struct can_frame frame;
	struct timespec ts; /* receive time, CLOCK_REALTIME (what SO_TIMESTAMPNS gives) */
	unsigned flags;
};

struct hc_can_stats {
	uint64_t rx_frames;	/* data frames returned */
	uint64_t rx_err_frames; /* error frames returned */
	uint64_t rx_drops;	/* frames lost before we read them (SO_RXQ_OVFL; local: seq gaps) */
	uint64_t tx_frames;	/* frames handed to the kernel */
	uint64_t tx_queued;	/* frames put in the retry queue (ENOBUFS/EAGAIN, or behind one) */
	uint64_t tx_dropped;	/* frames given up (retry queue full, or interface down) */
	uint64_t link_down;	/* the link was seen going down (ENETDOWN, ENODEV) */
	uint64_t reopens;	/* the socket was opened again (interface gone and back) */
	uint64_t bus_off;	/* bus-off error frames */
	uint64_t ctrl_errors;	/* controller problem error frames */
	int txq_len;		/* frames waiting in the retry queue now */
	int up;			/* 1 while the link works as far as we know */
};

/* Open a backend, installing filters (count 0: receive every data frame). NULL on error,
 * err names the interface or bus and the failing call. Init only. */
struct hc_can *hc_can_open(const struct hc_can_opts *opts, const struct can_filter *filters,
			   int count, struct hc_error *err);
/* Close; accepts NULL. Init only. */
void hc_can_close(struct hc_can *can);

/* Replace the filters. 0 or negative errno. Init only. */
int hc_can_set_filters(struct hc_can *can, const struct can_filter *filters, int count);

/* The descriptor to poll for input (POLLIN). It can change after the backend reopens, so
 * fetch it again every cycle. Real-time safe. */
int hc_can_fd(const struct hc_can *can);

/* Read one frame without blocking. 1: *rx filled (data or error frame); 0: nothing waiting;
 * -ENETDOWN: the interface went down (keep going; frames resume when it is up); other
 * negative errno on failure. Error frames are decoded into the stats as well. Real-time safe. */
int hc_can_recv(struct hc_can *can, struct hc_can_rx *rx);

/* Send one frame without blocking. ENOBUFS/EAGAIN put it in the retry queue (0 returned,
 * counted); -ENOSPC when the queue is full (the frame is dropped, counted); -ENETDOWN when the
 * interface is down. Queued frames go out first, in order. Real-time safe. */
int hc_can_send(struct hc_can *can, const struct can_frame *frame);

/* Push out queued frames; returns how many are still queued. Real-time safe. */
int hc_can_flush(struct hc_can *can);

/* Copy the counters. Real-time safe. */
void hc_can_get_stats(const struct hc_can *can, struct hc_can_stats *out);

/* The backend name ("socketcan" or "local"). Any thread. */
const char *hc_can_backend_name(enum hc_can_backend b);

/* ---- Pure frame helpers (src/can.c); all real-time safe and thread-safe. ---- */

/* Does frame id pass filter f? The kernel's CAN_RAW semantics: (id & mask) == (f.id & mask),
 * CAN_INV_FILTER inverts, CAN_EFF_FLAG/CAN_RTR_FLAG in the mask are compared too. */
int hc_can_filter_match(const struct can_filter *f, canid_t id);
/* Does frame id pass any of count filters (count 0: all data frames pass)? Error frames
 * (CAN_ERR_FLAG) never pass filters; they pass err_mask instead. */
int hc_can_filters_match(const struct can_filter *f, int count, can_err_mask_t err_mask,
			 canid_t id);

/* An error frame, decoded (linux/can/error.h). */
struct hc_can_err {
	can_err_mask_t class; /* CAN_ERR_* bits from can_id */
	int bus_off, bus_error, restarted, lost_arb, no_ack, tx_timeout;
	uint8_t ctrl;		      /* CAN_ERR_CRTL_* (data[1]) */
	uint8_t prot_type;	      /* CAN_ERR_PROT_* (data[2]) */
	uint8_t prot_loc;	      /* CAN_ERR_PROT_LOC_* (data[3]) */
	uint8_t trx;		      /* CAN_ERR_TRX_* (data[4]) */
	uint8_t tx_errors, rx_errors; /* data[6], data[7] when CAN_ERR_CNT */
	int warning, passive;	      /* from ctrl: either direction */
};

/* Decode an error frame; -EINVAL when f is not one. */
int hc_can_err_decode(const struct can_frame *f, struct hc_can_err *out);
/* One line naming what happened ("bus-off", "controller: rx error passive", ...) into buf;
 * returns buf. Not for the real-time thread (snprintf). */
char *hc_can_err_describe(const struct hc_can_err *e, char *buf, size_t len);

#ifdef __cplusplus
}
#endif
#endif
