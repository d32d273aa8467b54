// datagram_link.h (Arduino): UDP over the NINA WiFi module (WiFiNINA), one datagram per frame.
//
// What the real library does, and what this class does about it:
//   - The first call into WiFiNINA initialises the module (SpiDrv::begin: delay(10) + delay(750)).
//     begin() makes that call in setup(), before the watchdog is armed; loop() never pays it.
//   - WiFi.begin() polls for up to tens of seconds: service() hands the credentials to the module
//     with the driver's non-blocking call (wifiSetPassphrase, or wifiSetNetwork for an open
//     network: no password) and only polls the status afterwards.
//   - WiFi.status() is one SPI round trip: it is polled every kStatusPollMs, not every pass.
//   - A WiFiUDP that is not bound talks to socket 255: send and recv do nothing while down.
// The settings are read from the live configuration at every use, so a console or CONFIG change of
// the base address, the ports or the credentials applies without a reboot (credentials and the
// local port through a reconnect). The strut is disarmed while the link is down (the core watches
// up()).
#pragma once
#include <stdint.h>

#include "board_libs.h"
#include "config.h"
#include "hal_datagram.h"

namespace tg {

class ArduinoDatagram : public Datagram {
public:
    static constexpr uint32_t kRetryMs = 10000;
    static constexpr uint32_t kStatusPollMs = 100;
    // Keeps a pointer to the live configuration (the Strut's) and initialises the NINA module (the
    // one blocking call, about 760 ms: call from setup() before arming the watchdog).
    void begin(const Config *cfg);

protected:
    bool hook_send(const uint8_t *buf, size_t len) override;
    size_t hook_recv(uint8_t *buf, size_t cap) override;
    void hook_service(uint32_t now_ms) override;
    bool hook_up() override { return up_; }

private:
    uint32_t settings_hash() const;
    void drop_link();
    const Config *cfg_ = nullptr;
    WiFiUDP udp_;
    bool up_ = false;
    bool trying_ = false;
    bool polled_ = false;
    uint8_t status_ = 0;
    uint16_t bound_port_ = 0;
    uint32_t creds_hash_ = 0;
    uint32_t next_try_ms_ = 0, next_poll_ms_ = 0;
};

}  // namespace tg
