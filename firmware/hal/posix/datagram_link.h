// datagram_link.h (POSIX): the strut's UDP socket on 127.0.0.1, with optional packet loss and
// delay applied in both directions (repeatable: a seeded generator), and an in-memory variant for
// tests (MemoryDatagram) that keeps what the strut sent and feeds it what a test queues.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "clock.h"
#include "hal_datagram.h"

namespace tg {

struct LinkImpairment {
    float loss = 0.0f;         // probability 0..1 that a datagram is dropped (each direction)
    uint32_t delay_ms = 0;     // added one-way delay
    uint32_t jitter_ms = 0;    // + uniform 0..jitter_ms
    float duplicate = 0.0f;    // probability 0..1 that a datagram is delivered twice (each direction)
    uint32_t seed = 1;
};

class UdpDatagram : public Datagram {
public:
    UdpDatagram(PosixClock *clock, const LinkImpairment &imp) : clock_(clock), imp_(imp), rng_(imp.seed | 1u) {}
    // Binds 127.0.0.1:local_port (0: any) and sends to base_host:base_port. false on failure.
    bool open(uint16_t local_port, const char *base_host, uint16_t base_port);
    int fd() const { return fd_; }
    uint16_t bound_port() const { return bound_port_; }
    uint32_t dropped() const { return dropped_; }
    uint32_t duplicated() const { return duplicated_; }

protected:
    bool hook_send(const uint8_t *buf, size_t len) override;
    size_t hook_recv(uint8_t *buf, size_t cap) override;
    void hook_service(uint32_t now_ms) override;
    bool hook_up() override { return fd_ >= 0; }

private:
    static constexpr int kQueue = 64;
    struct Held {
        bool used;
        bool outgoing;
        uint64_t due_us;
        uint32_t order;
        uint16_t len;
        uint8_t data[kMaxDatagram];
    };
    bool drop();
    bool chance(float p);
    uint64_t due();
    bool hold(bool outgoing, const uint8_t *buf, size_t len);
    Held *next_due(bool outgoing, uint64_t now);
    void raw_send(const uint8_t *buf, size_t len);

    PosixClock *clock_;
    LinkImpairment imp_;
    uint32_t rng_;
    int fd_ = -1;
    uint16_t bound_port_ = 0;
    unsigned char base_[32] = {};  // struct sockaddr_in
    Held q_[kQueue] = {};
    uint32_t dropped_ = 0;
    uint32_t duplicated_ = 0;
    uint32_t order_ = 0;
};

// In-memory datagrams for tests: push() queues an inbound datagram, sent() holds the outbound.
class MemoryDatagram : public Datagram {
public:
    static constexpr int kSlots = 32;
    void push(const uint8_t *buf, size_t len);
    int sent_count() const { return nsent_; }
    // The i-th datagram sent since the last clear_sent() (i < sent_count()).
    const uint8_t *sent(int i, size_t *len) const;
    void clear_sent() { nsent_ = 0; }
    void set_up(bool up) { up_ = up; }

protected:
    bool hook_send(const uint8_t *buf, size_t len) override;
    size_t hook_recv(uint8_t *buf, size_t cap) override;
    void hook_service(uint32_t) override {}
    bool hook_up() override { return up_; }

private:
    uint8_t in_[kSlots][kMaxDatagram] = {};
    size_t in_len_[kSlots] = {};
    int in_head_ = 0, in_n_ = 0;
    uint8_t out_[kSlots][kMaxDatagram] = {};
    size_t out_len_[kSlots] = {};
    int nsent_ = 0;
    bool up_ = true;
};

}  // namespace tg
