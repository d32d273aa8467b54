// hal_datagram.h: one UDP socket to the base station (WiFiNINA on the board, a loopback socket in
// SIL). One datagram per frame. service() does the non-blocking connection upkeep (WiFi
// reconnect on the board); up() says whether frames can flow. Never blocks.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace tg {

class Datagram {
public:
    static constexpr size_t kMaxDatagram = 256;

    // Sends buf[0..len) as one datagram to the base station. false when down or len too big.
    bool send(const uint8_t *buf, size_t len);
    // Receives one pending datagram into buf[0..cap); returns its length, 0 when none. A datagram
    // longer than cap is dropped and returns 0.
    size_t recv(uint8_t *buf, size_t cap);
    void service(uint32_t now_ms) { hook_service(now_ms); }
    bool up() { return hook_up(); }
    // Datagrams dropped because they were longer than kMaxDatagram (or the caller's buffer): not
    // frames of ours; counted for the strut's HEALTH report.
    uint32_t oversized() const { return oversized_; }

protected:
    ~Datagram() = default;
    // A backend calls this for every oversized datagram it drains.
    void count_oversized() { ++oversized_; }
    virtual bool hook_send(const uint8_t *buf, size_t len) = 0;
    virtual size_t hook_recv(uint8_t *buf, size_t cap) = 0;
    virtual void hook_service(uint32_t now_ms) = 0;
    virtual bool hook_up() = 0;

private:
    uint32_t oversized_ = 0;
};

}  // namespace tg
