// datagram_link.cpp (POSIX): see datagram_link.h.
#include "datagram_link.h"
#include "loopback_udp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

namespace tg {

static_assert(sizeof(sockaddr_in) <= 32, "address buffer too small");

bool UdpDatagram::open(uint16_t local_port, const char *base_host, uint16_t base_port)
{
    sockaddr_in b{};
    b.sin_family = AF_INET;
    b.sin_port = htons(base_port);
    if (inet_pton(AF_INET, base_host, &b.sin_addr) != 1) return false;
    int fd = open_loopback_udp(local_port, &bound_port_);
    if (fd < 0) return false;
    memcpy(base_, &b, sizeof b);
    fd_ = fd;
    return true;
}

bool UdpDatagram::chance(float p)
{
    if (p <= 0.0f) return false;
    rng_ = rng_ * 1664525u + 1013904223u;
    float u = (float)(rng_ >> 8) * (1.0f / 16777216.0f);
    return u < p;
}

bool UdpDatagram::drop() { return chance(imp_.loss); }

uint64_t UdpDatagram::due()
{
    uint64_t d = (uint64_t)imp_.delay_ms * 1000u;
    if (imp_.jitter_ms > 0) {
        rng_ = rng_ * 1664525u + 1013904223u;
        d += (uint64_t)((rng_ >> 8) % (imp_.jitter_ms * 1000u + 1u));
    }
    return clock_->now64_us() + d;
}

bool UdpDatagram::hold(bool outgoing, const uint8_t *buf, size_t len)
{
    for (Held &h : q_) {
        if (!h.used) {
            h.used = true;
            h.outgoing = outgoing;
            h.due_us = due();
            h.order = ++order_;
            h.len = (uint16_t)len;
            memcpy(h.data, buf, len);
            return true;
        }
    }
    dropped_++;  // queue full: the datagram is lost, as on a congested link
    return false;
}

void UdpDatagram::raw_send(const uint8_t *buf, size_t len)
{
    (void)sendto(fd_, buf, len, 0, (const sockaddr *)base_, sizeof(sockaddr_in));
}

bool UdpDatagram::hook_send(const uint8_t *buf, size_t len)
{
    if (drop()) {
        dropped_++;
        return true;  // lost on the way, as far as the sender can tell it went out
    }
    if (chance(imp_.duplicate)) {  // a second copy, delayed like any held datagram
        duplicated_++;
        (void)hold(true, buf, len);
    }
    if (imp_.delay_ms == 0 && imp_.jitter_ms == 0) {
        raw_send(buf, len);
        return true;
    }
    return hold(true, buf, len);
}

size_t UdpDatagram::hook_recv(uint8_t *buf, size_t cap)
{
    // Delivered delayed datagrams first, oldest first (a fixed delay must not reorder).
    uint64_t now = clock_->now64_us();
    Held *h = next_due(false, now);
    if (h != nullptr) {
        h->used = false;
        if (h->len > cap) {
            count_oversized();
            return 0;
        }
        memcpy(buf, h->data, h->len);
        return h->len;
    }
    for (int guard = 0; guard < 16; ++guard) {
        uint8_t tmp[kMaxDatagram + 1];
        ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
        if (n <= 0) return 0;
        if ((size_t)n > kMaxDatagram || (size_t)n > cap) {  // oversize: dropped, counted
            count_oversized();
            continue;
        }
        if (drop()) {
            dropped_++;
            continue;
        }
        if (chance(imp_.duplicate)) {
            duplicated_++;
            (void)hold(false, tmp, (size_t)n);
        }
        if (imp_.delay_ms == 0 && imp_.jitter_ms == 0) {
            memcpy(buf, tmp, (size_t)n);
            return (size_t)n;
        }
        (void)hold(false, tmp, (size_t)n);
    }
    return 0;
}

UdpDatagram::Held *UdpDatagram::next_due(bool outgoing, uint64_t now)
{
    Held *best = nullptr;
    for (Held &h : q_) {
        if (!h.used || h.outgoing != outgoing || h.due_us > now) continue;
        if (best == nullptr || h.due_us < best->due_us || (h.due_us == best->due_us && h.order < best->order)) best = &h;
    }
    return best;
}

void UdpDatagram::hook_service(uint32_t)
{
    uint64_t now = clock_->now64_us();
    for (Held *h = next_due(true, now); h != nullptr; h = next_due(true, now)) {
        raw_send(h->data, h->len);
        h->used = false;
    }
}

void MemoryDatagram::push(const uint8_t *buf, size_t len)
{
    if (len > kMaxDatagram) {  // as a socket would deliver it: dropped by the receiver, counted
        count_oversized();
        return;
    }
    if (in_n_ >= kSlots) return;
    int slot = (in_head_ + in_n_) % kSlots;
    memcpy(in_[slot], buf, len);
    in_len_[slot] = len;
    in_n_++;
}

const uint8_t *MemoryDatagram::sent(int i, size_t *len) const
{
    if (i < 0 || i >= nsent_) return nullptr;
    *len = out_len_[i];
    return out_[i];
}

bool MemoryDatagram::hook_send(const uint8_t *buf, size_t len)
{
    if (nsent_ >= kSlots) {  // keep the newest: shift the window
        memmove(out_[0], out_[1], sizeof out_[0] * (kSlots - 1));
        memmove(out_len_, out_len_ + 1, sizeof out_len_[0] * (kSlots - 1));
        nsent_ = kSlots - 1;
    }
    memcpy(out_[nsent_], buf, len);
    out_len_[nsent_] = len;
    nsent_++;
    return true;
}

size_t MemoryDatagram::hook_recv(uint8_t *buf, size_t cap)
{
    if (in_n_ == 0) return 0;
    int slot = in_head_;
    in_head_ = (in_head_ + 1) % kSlots;
    in_n_--;
    if (in_len_[slot] > cap) {
        count_oversized();
        return 0;
    }
    memcpy(buf, in_[slot], in_len_[slot]);
    return in_len_[slot];
}

}  // namespace tg
