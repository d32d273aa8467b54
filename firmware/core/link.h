// link.h: the strut's end of the wire protocol (protocol/SPEC.md), over the Datagram HAL.
//
// The only file of the core that calls the C codec (tg_proto.h). Receive: decode + MAC + replay
// guard (tg_receive), then drop frames not addressed to this strut. Send: fills the header (src,
// dst, seq from one counter for all destinations (SPEC section 8), boot id, frame counter), encodes
// and MACs, one datagram per frame.
// Commands (delivery "command") go out with ACK_REQ and are kept in a small retry queue until the
// base station ACKs or NACKs them; every retry is a fresh frame (new counter, RETRY flag), as the
// replay guard requires.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "hal_datagram.h"
#include "tg_proto.h"

namespace tg {

class Link {
public:
    static constexpr uint8_t kRetrySlots = 4;
    static constexpr uint32_t kRetryMs = 50;   // SPEC section 8: every 50 ms,
    static constexpr uint8_t kMaxRetries = 5;  // up to 5 retries (6 sends, 300 ms)

    struct Stats {
        uint32_t rx_status[TG_STATUS_COUNT];  // tg_receive outcomes per status code
        uint32_t rx_not_for_us;
        uint32_t tx_frames, tx_bytes, tx_failed;
        uint32_t retries, gave_up;
    };

    // key: the robot's 32-byte key; node: this strut's node id (TG_NODE_STRUT0 + strut id).
    void begin(Datagram *net, const uint8_t key[TG_KEY_BYTES], uint8_t node, uint32_t boot_id);
    bool ready() const { return net_ != nullptr; }
    uint8_t node() const { return node_; }

    // Decodes one datagram. TG_OK: *out is an authenticated, fresh frame for this strut (or for
    // all struts). ACK / NACK frames for our commands are consumed here (still returned).
    tg_status_t receive(const uint8_t *buf, size_t len, tg_frame_t *out);

    // Sends a stream frame (no ACK). frame->header.type and msg must be set; the rest is filled.
    bool send(tg_frame_t *frame, uint8_t dst = TG_NODE_BASE);
    // Sends a command frame with ACK_REQ and queues it for retries. false when the queue is full
    // (the frame is then sent once anyway).
    bool send_command(tg_frame_t *frame, uint32_t now_ms);
    // Replies ACK / NACK to a received command.
    bool ack(const tg_header_t &cmd);
    bool nack(const tg_header_t &cmd, uint8_t error, uint16_t detail);
    // Retries commands that were not acknowledged in time.
    void service(uint32_t now_ms);
    // Drops all queued commands.
    void flush() { for (Pending &p : pending_) p.used = false; }

    uint8_t pending_count() const;
    const Stats &stats() const { return stats_; }

private:
    struct Pending {
        bool used;
        uint8_t retries;
        uint32_t sent_ms;
        tg_frame_t frame;
    };
    bool emit(tg_frame_t *frame);

    Datagram *net_ = nullptr;
    tg_receiver_t rx_{};
    uint8_t key_[TG_KEY_BYTES] = {};
    uint8_t node_ = 0;
    uint32_t boot_id_ = 0;
    uint32_t counter_ = 0;
    uint16_t seq_base_ = 0;
    uint16_t last_rx_seq_ = 0;
    bool have_rx_seq_ = false;
    Pending pending_[kRetrySlots] = {};
    Stats stats_{};
};

}  // namespace tg
