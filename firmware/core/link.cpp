// link.cpp: see link.h.
#include "link.h"

#include <string.h>

namespace tg {

void Link::begin(Datagram *net, const uint8_t key[TG_KEY_BYTES], uint8_t node, uint32_t boot_id)
{
    net_ = nullptr;
    if (net == nullptr || key == nullptr) return;
    if (tg_receiver_init(&rx_, key, TG_TABLE_HASH) != TG_OK) return;
    memcpy(key_, key, TG_KEY_BYTES);
    node_ = node;
    boot_id_ = boot_id;
    counter_ = 0;
    seq_base_ = 0;
    have_rx_seq_ = false;
    flush();
    memset(&stats_, 0, sizeof stats_);
    net_ = net;
}

tg_status_t Link::receive(const uint8_t *buf, size_t len, tg_frame_t *out)
{
    if (net_ == nullptr) return TG_ERR_BAD_FIELD;
    tg_status_t st = tg_receive(&rx_, buf, len, out);
    if (st < TG_STATUS_COUNT) stats_.rx_status[st]++;
    if (st != TG_OK) return st;
    const tg_header_t &h = out->header;
    if (h.dst != node_ && h.dst != TG_NODE_ALL_STRUTS) {
        stats_.rx_not_for_us++;
        return TG_ERR_BAD_FIELD;  // authentic but not ours: never acted on
    }
    if (h.src == TG_NODE_BASE && h.dst == node_) {
        last_rx_seq_ = h.seq;
        have_rx_seq_ = true;
    }
    if (h.type == TG_MSG_ACK || h.type == TG_MSG_NACK) {
        uint16_t acked = h.type == TG_MSG_ACK ? out->msg.ack.acked_seq : out->msg.nack.acked_seq;
        uint8_t type = h.type == TG_MSG_ACK ? out->msg.ack.acked_type : out->msg.nack.acked_type;
        for (Pending &p : pending_) {
            if (p.used && p.frame.header.seq == acked && p.frame.header.type == type) p.used = false;
        }
    }
    return TG_OK;
}

bool Link::emit(tg_frame_t *frame)
{
    uint8_t out[TG_MAX_FRAME_BYTES];
    size_t n = 0;
    frame->header.src = node_;
    frame->header.boot_id = boot_id_;
    frame->header.counter = ++counter_;
    if (have_rx_seq_) {
        frame->header.ack_seq = last_rx_seq_;
        frame->header.flags = (uint8_t)(frame->header.flags | TG_FLAG_ACK_VALID);
    }
    if (tg_encode_frame(frame, key_, TG_TABLE_HASH, out, sizeof out, &n) != TG_OK) {
        stats_.tx_failed++;
        return false;
    }
    if (!net_->send(out, n)) {
        stats_.tx_failed++;
        return false;
    }
    stats_.tx_frames++;
    stats_.tx_bytes += (uint32_t)n;
    return true;
}

bool Link::send(tg_frame_t *frame, uint8_t dst)
{
    if (net_ == nullptr) return false;
    frame->header.dst = dst;
    frame->header.seq = ++seq_base_;
    frame->header.flags = 0;
    return emit(frame);
}

bool Link::send_command(tg_frame_t *frame, uint32_t now_ms)
{
    if (net_ == nullptr) return false;
    frame->header.dst = TG_NODE_BASE;
    frame->header.seq = ++seq_base_;
    frame->header.flags = TG_FLAG_ACK_REQ;
    bool ok = emit(frame);
    for (Pending &p : pending_) {
        if (!p.used) {
            p.used = true;
            p.retries = 0;
            p.sent_ms = now_ms;
            p.frame = *frame;
            return ok;
        }
    }
    return false;
}

bool Link::ack(const tg_header_t &cmd)
{
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ACK);
    f.msg.ack.acked_seq = cmd.seq;
    f.msg.ack.acked_type = cmd.type;
    return send(&f, cmd.src);
}

bool Link::nack(const tg_header_t &cmd, uint8_t error, uint16_t detail)
{
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_NACK);
    f.msg.nack.acked_seq = cmd.seq;
    f.msg.nack.acked_type = cmd.type;
    f.msg.nack.error = error;
    f.msg.nack.detail = detail;
    return send(&f, cmd.src);
}

void Link::service(uint32_t now_ms)
{
    if (net_ == nullptr) return;
    for (Pending &p : pending_) {
        if (!p.used || (uint32_t)(now_ms - p.sent_ms) < kRetryMs) continue;
        if (p.retries >= kMaxRetries) {
            p.used = false;
            stats_.gave_up++;
            continue;
        }
        p.retries++;
        p.sent_ms = now_ms;
        p.frame.header.flags = (uint8_t)(TG_FLAG_ACK_REQ | TG_FLAG_RETRY);
        stats_.retries++;
        (void)emit(&p.frame);  // a failed send is retried on the next round
    }
}

uint8_t Link::pending_count() const
{
    uint8_t n = 0;
    for (const Pending &p : pending_) n = (uint8_t)(n + p.used);
    return n;
}

}  // namespace tg
