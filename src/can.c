/* The shared front of the CAN backends: filters, the send retry queue, error-frame
 * accounting, link state and reopening. The backends only move single frames. */
#include "hc_can.h"
#include "hc_clock.h"
#include "can_private.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <linux/can/error.h>

#define REOPEN_INTERVAL_NS 200000000LL /* retry a vanished interface 5 times a second */

const char *hc_can_backend_name(enum hc_can_backend b)
{
	return b == HC_CAN_SOCKETCAN ? "socketcan" : b == HC_CAN_LOCAL ? "local" : "?";
}

static int copy_filters(struct hc_can *can, const struct can_filter *f, int count)
{
	if (count < 0 || count > HC_CAN_MAX_FILTERS)
		return -EINVAL;
	if (count)
		memcpy(can->filters, f, sizeof(*f) * (size_t)count);
	can->nfilters = count;
	return 0;
}

struct hc_can *hc_can_open(const struct hc_can_opts *opts, const struct can_filter *filters,
			   int count, struct hc_error *err)
{
	struct hc_can *can;

	can = calloc(1, sizeof(*can));
	if (!can) {
		hc_error_set(err, -ENOMEM, "CAN: out of memory");
		return NULL;
	}
	can->opts = *opts;
	can->fd = -1;
	can->dirfd = -1;
	if (copy_filters(can, filters, count) < 0) {
		hc_error_set(err, -EINVAL, "CAN %s: %d filters (at most %d)", opts->name, count,
			     HC_CAN_MAX_FILTERS);
		free(can);
		return NULL;
	}
	switch (opts->backend) {
	case HC_CAN_SOCKETCAN:
		can->ops = &hc_can_socketcan_ops;
		break;
	case HC_CAN_LOCAL:
		can->ops = &hc_can_local_ops;
		break;
	default:
		hc_error_set(err, -EINVAL, "CAN: unknown backend %d", (int)opts->backend);
		free(can);
		return NULL;
	}
	if (can->ops->open(can, err) < 0) {
		can->ops->close(can);
		free(can);
		return NULL;
	}
	can->stats.up = 1;
	return can;
}

void hc_can_close(struct hc_can *can)
{
	if (!can)
		return;
	if (can->ops)
		can->ops->close(can);
	free(can);
}

int hc_can_set_filters(struct hc_can *can, const struct can_filter *filters, int count)
{
	int rc = copy_filters(can, filters, count);

	if (rc < 0)
		return rc;
	return can->fd >= 0 ? can->ops->set_filters(can) : 0;
}

int hc_can_fd(const struct hc_can *can)
{
	return can->fd;
}

void hc_can_account_error(struct hc_can *can, const struct can_frame *f)
{
	if (f->can_id & CAN_ERR_BUSOFF)
		can->stats.bus_off++;
	if (f->can_id & CAN_ERR_CRTL)
		can->stats.ctrl_errors++;
}

/* The socket's pending ENETDOWN is reported once, to whichever of recv or send comes first:
 * count the transition, not the call. */
static void went_down(struct hc_can *can)
{
	if (can->stats.up)
		can->stats.link_down++;
	can->stats.up = 0;
}

/* The interface vanished (ENODEV): close now, reopen later from recv/send. */
static void lost(struct hc_can *can)
{
	can->ops->close(can);
	can->fd = -1;
	can->stats.up = 0;
	can->next_reopen_ns = hc_clock_mono_ns() + REOPEN_INTERVAL_NS;
}

static int try_reopen(struct hc_can *can)
{
	int64_t now = hc_clock_mono_ns();

	if (now < can->next_reopen_ns)
		return -ENETDOWN;
	if (can->ops->reopen(can) < 0) {
		can->next_reopen_ns = now + REOPEN_INTERVAL_NS;
		return -ENETDOWN;
	}
	can->stats.reopens++;
	can->stats.up = 1;
	return 0;
}

int hc_can_recv(struct hc_can *can, struct hc_can_rx *rx)
{
	int rc;

	if (can->fd < 0 && try_reopen(can) < 0)
		return -ENETDOWN;
	rc = can->ops->recv(can, rx);
	if (rc == 1) {
		can->stats.up = 1;
		if (rx->frame.can_id & CAN_ERR_FLAG) {
			rx->flags |= HC_CAN_RX_ERR;
			can->stats.rx_err_frames++;
			hc_can_account_error(can, &rx->frame);
		} else {
			can->stats.rx_frames++;
		}
		return 1;
	}
	if (rc == -ENETDOWN) {
		went_down(can);
	} else if (rc == -ENODEV || rc == -ENXIO) {
		went_down(can);
		lost(can);
		return -ENETDOWN;
	}
	return rc;
}

static int send_now(struct hc_can *can, const struct can_frame *f)
{
	int rc;

	if (can->fd < 0 && try_reopen(can) < 0)
		return -ENETDOWN;
	rc = can->ops->send(can, f);
	if (rc == 0) {
		can->stats.tx_frames++;
		can->stats.up = 1;
	} else if (rc == -ENETDOWN) {
		went_down(can);
	} else if (rc == -ENODEV || rc == -ENXIO) {
		went_down(can);
		lost(can);
		rc = -ENETDOWN;
	}
	return rc;
}

int hc_can_flush(struct hc_can *can)
{
	while (can->txq_len) {
		int rc = send_now(can, &can->txq[can->txq_head]);
		if (rc == -ENOBUFS || rc == -EAGAIN)
			break;
		if (rc < 0)
			can->stats.tx_dropped++; /* down or refused: a stale frame is not kept */
		can->txq_head = (can->txq_head + 1) % HC_CAN_TXQ_LEN;
		can->txq_len--;
	}
	can->stats.txq_len = can->txq_len;
	return can->txq_len;
}

static int enqueue(struct hc_can *can, const struct can_frame *f)
{
	if (can->txq_len == HC_CAN_TXQ_LEN) {
		can->stats.tx_dropped++;
		return -ENOSPC;
	}
	can->txq[(can->txq_head + can->txq_len) % HC_CAN_TXQ_LEN] = *f;
	can->txq_len++;
	can->stats.tx_queued++;
	can->stats.txq_len = can->txq_len;
	return 0;
}

int hc_can_send(struct hc_can *can, const struct can_frame *f)
{
	int rc;

	if (hc_can_flush(can) > 0)
		return enqueue(can, f); /* keep the order */
	rc = send_now(can, f);
	if (rc == -ENOBUFS || rc == -EAGAIN)
		return enqueue(can, f);
	if (rc == -ENETDOWN)
		can->stats.tx_dropped++;
	return rc;
}

void hc_can_get_stats(const struct hc_can *can, struct hc_can_stats *out)
{
	*out = can->stats;
}

/* ---- pure frame filtering and error-frame decoding, shared by both backends ---- */

int hc_can_filter_match(const struct can_filter *f, canid_t id)
{
	int m = (id & f->can_mask) == ((f->can_id & ~CAN_INV_FILTER) & f->can_mask);

	return (f->can_id & CAN_INV_FILTER) ? !m : m;
}

int hc_can_filters_match(const struct can_filter *f, int count, can_err_mask_t err_mask, canid_t id)
{
	int i;

	if (id & CAN_ERR_FLAG)
		return (id & err_mask & CAN_ERR_MASK) != 0;
	if (count == 0)
		return 1;
	for (i = 0; i < count; i++)
		if (hc_can_filter_match(&f[i], id))
			return 1;
	return 0;
}

int hc_can_err_decode(const struct can_frame *f, struct hc_can_err *e)
{
	memset(e, 0, sizeof(*e));
	if (!(f->can_id & CAN_ERR_FLAG))
		return -EINVAL;
	e->class = f->can_id & CAN_ERR_MASK;
	e->bus_off = !!(e->class & CAN_ERR_BUSOFF);
	e->bus_error = !!(e->class & CAN_ERR_BUSERROR);
	e->restarted = !!(e->class & CAN_ERR_RESTARTED);
	e->lost_arb = !!(e->class & CAN_ERR_LOSTARB);
	e->no_ack = !!(e->class & CAN_ERR_ACK);
	e->tx_timeout = !!(e->class & CAN_ERR_TX_TIMEOUT);
	if (e->class & CAN_ERR_CRTL) {
		e->ctrl = f->data[1];
		e->warning = !!(e->ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING));
		e->passive = !!(e->ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE));
	}
	if (e->class & CAN_ERR_PROT) {
		e->prot_type = f->data[2];
		e->prot_loc = f->data[3];
	}
	if (e->class & CAN_ERR_TRX)
		e->trx = f->data[4];
	if (e->class & CAN_ERR_CNT) {
		e->tx_errors = f->data[6];
		e->rx_errors = f->data[7];
	}
	return 0;
}

static void add(char *buf, size_t len, size_t *at, const char *s)
{
	int n;

	if (*at >= len)
		return;
	n = snprintf(buf + *at, len - *at, "%s%s", *at ? ", " : "", s);
	if (n > 0)
		*at += (size_t)n;
}

char *hc_can_err_describe(const struct hc_can_err *e, char *buf, size_t len)
{
	static const struct {
		uint8_t bit;
		const char *what;
	} ctrl[] = {
	    {CAN_ERR_CRTL_RX_OVERFLOW, "controller: rx buffer overflow"},
	    {CAN_ERR_CRTL_TX_OVERFLOW, "controller: tx buffer overflow"},
	    {CAN_ERR_CRTL_RX_WARNING, "controller: rx error warning"},
	    {CAN_ERR_CRTL_TX_WARNING, "controller: tx error warning"},
	    {CAN_ERR_CRTL_RX_PASSIVE, "controller: rx error passive"},
	    {CAN_ERR_CRTL_TX_PASSIVE, "controller: tx error passive"},
	    {CAN_ERR_CRTL_ACTIVE, "controller: back to error active"},
	};
	static const struct {
		uint8_t bit;
		const char *what;
	} prot[] = {
	    {CAN_ERR_PROT_BIT, "protocol: single bit error"},
	    {CAN_ERR_PROT_FORM, "protocol: frame format error"},
	    {CAN_ERR_PROT_STUFF, "protocol: bit stuffing error"},
	    {CAN_ERR_PROT_BIT0, "protocol: unable to send dominant bit"},
	    {CAN_ERR_PROT_BIT1, "protocol: unable to send recessive bit"},
	    {CAN_ERR_PROT_OVERLOAD, "protocol: bus overload"},
	    {CAN_ERR_PROT_ACTIVE, "protocol: active error announcement"},
	    {CAN_ERR_PROT_TX, "protocol: error on transmission"},
	};
	size_t at = 0, i;
	char tmp[64];

	buf[0] = '\0';
	if (e->class & CAN_ERR_TX_TIMEOUT)
		add(buf, len, &at, "tx timeout");
	if (e->class & CAN_ERR_LOSTARB)
		add(buf, len, &at, "lost arbitration");
	if (e->class & CAN_ERR_CRTL) {
		for (i = 0; i < sizeof(ctrl) / sizeof(ctrl[0]); i++)
			if (e->ctrl & ctrl[i].bit)
				add(buf, len, &at, ctrl[i].what);
		if (!e->ctrl)
			add(buf, len, &at, "controller problem (unspecified)");
	}
	if (e->class & CAN_ERR_PROT) {
		for (i = 0; i < sizeof(prot) / sizeof(prot[0]); i++)
			if (e->prot_type & prot[i].bit)
				add(buf, len, &at, prot[i].what);
		if (e->prot_loc) {
			snprintf(tmp, sizeof(tmp), "protocol: location 0x%02x", e->prot_loc);
			add(buf, len, &at, tmp);
		}
	}
	if (e->class & CAN_ERR_TRX) {
		snprintf(tmp, sizeof(tmp), "transceiver status 0x%02x", e->trx);
		add(buf, len, &at, tmp);
	}
	if (e->class & CAN_ERR_ACK)
		add(buf, len, &at, "no ack on transmission");
	if (e->class & CAN_ERR_BUSOFF)
		add(buf, len, &at, "bus-off");
	if (e->class & CAN_ERR_BUSERROR)
		add(buf, len, &at, "bus error");
	if (e->class & CAN_ERR_RESTARTED)
		add(buf, len, &at, "controller restarted");
	if (e->class & CAN_ERR_CNT) {
		snprintf(tmp, sizeof(tmp), "error counters tx %u rx %u", e->tx_errors,
			 e->rx_errors);
		add(buf, len, &at, tmp);
	}
	if (!at)
		add(buf, len, &at, "error frame (no class bits)");
	return buf;
}
