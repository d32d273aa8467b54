// datagram_link.h (Arduino): UDP over the NINA WiFi module (WiFiNINA), one datagram per frame,
// with a non-blocking reconnect: WiFi.begin() can block for tens of seconds, so service() starts
// a connection attempt with the driver's non-blocking call and only polls the status afterwards.
// The strut is disarmed while the link is down (the core watches up()).
#pragma once
#include <Arduino.h>
#include <WiFiNINA.h>
#include <WiFiUdp.h>

#include "hal_datagram.h"

namespace tg {

class ArduinoDatagram : public Datagram {
public:
    void configure(const char *ssid, const char *pass, const uint8_t base_ip[4], uint16_t base_port,
                   uint16_t local_port);

protected:
    bool hook_send(const uint8_t *buf, size_t len) override;
    size_t hook_recv(uint8_t *buf, size_t cap) override;
    void hook_service(uint32_t now_ms) override;
    bool hook_up() override { return up_; }

private:
    static constexpr uint32_t kRetryMs = 10000;
    const char *ssid_ = nullptr;
    const char *pass_ = nullptr;
    IPAddress base_;
    uint16_t base_port_ = 0, local_port_ = 0;
    WiFiUDP udp_;
    bool up_ = false;
    bool trying_ = false;
    uint32_t next_try_ms_ = 0;
};

}  // namespace tg
