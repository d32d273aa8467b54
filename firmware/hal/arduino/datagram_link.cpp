// datagram_link.cpp (Arduino): see datagram_link.h.
#include "datagram_link.h"

#include <string.h>

namespace tg {

namespace {
bool due(uint32_t now_ms, uint32_t at_ms) { return (int32_t)(now_ms - at_ms) >= 0; }
}  // namespace

void ArduinoDatagram::begin(const Config *cfg)
{
    cfg_ = cfg;
    status_ = WiFi.status();  // first WiFiNINA call: SpiDrv::begin (about 760 ms), before the watchdog
    creds_hash_ = settings_hash();
}

uint32_t ArduinoDatagram::settings_hash() const
{
    // FNV-1a over SSID and password: detects a change of credentials without keeping a copy.
    uint32_t h = 2166136261u;
    const char *const parts[2] = {cfg_->wifi_ssid, cfg_->wifi_pass};
    for (const char *s : parts) {
        for (size_t i = 0; s[i] != '\0'; ++i) h = (h ^ (uint8_t)s[i]) * 16777619u;
        h = (h ^ 0xFFu) * 16777619u;
    }
    return h;
}

void ArduinoDatagram::drop_link()
{
    if (up_) udp_.stop();
    up_ = false;
}

void ArduinoDatagram::hook_service(uint32_t now_ms)
{
    if (cfg_ == nullptr || cfg_->wifi_ssid[0] == '\0') {  // not provisioned: stays down
        drop_link();
        return;
    }
    uint32_t h = settings_hash();
    if (h != creds_hash_) {  // new credentials: leave the old network (one SPI command), associate again
        creds_hash_ = h;
        drop_link();
        (void)WiFi.disconnect();
        trying_ = false;
        polled_ = false;
    }
    if (up_ && cfg_->local_port != bound_port_) {  // a new local port: rebind
        udp_.stop();
        up_ = udp_.begin(cfg_->local_port) != 0;
        bound_port_ = cfg_->local_port;
    }
    if (polled_ && !due(now_ms, next_poll_ms_)) return;
    polled_ = true;
    next_poll_ms_ = now_ms + kStatusPollMs;
    status_ = WiFi.status();  // one SPI round trip (the module was initialised in begin())
    if (status_ == WL_CONNECTED) {
        if (!up_) {
            up_ = udp_.begin(cfg_->local_port) != 0;
            bound_port_ = cfg_->local_port;
            trying_ = false;
        }
        return;
    }
    drop_link();  // lost the network (or never had it)
    if (!trying_ || due(now_ms, next_try_ms_)) {
        // The driver calls only hand the credentials to the NINA module and return; WiFi.begin()
        // would then poll for up to tens of seconds, which must never happen in the control loop.
        const char *ssid = cfg_->wifi_ssid;
        const char *pass = cfg_->wifi_pass;
        if (pass[0] == '\0') {
            WiFiDrv::wifiSetNetwork(ssid, (uint8_t)strlen(ssid));  // open network
        } else {
            WiFiDrv::wifiSetPassphrase(ssid, (uint8_t)strlen(ssid), pass, (uint8_t)strlen(pass));
        }
        trying_ = true;
        next_try_ms_ = now_ms + kRetryMs;
    }
}

bool ArduinoDatagram::hook_send(const uint8_t *buf, size_t len)
{
    if (!up_) return false;
    const uint8_t *ip = cfg_->base_ip;
    if (!udp_.beginPacket(IPAddress(ip[0], ip[1], ip[2], ip[3]), cfg_->base_port)) return false;
    udp_.write(buf, len);
    return udp_.endPacket() != 0;
}

size_t ArduinoDatagram::hook_recv(uint8_t *buf, size_t cap)
{
    if (!up_) return 0;  // an unbound WiFiUDP would query socket 255
    int n = udp_.parsePacket();
    if (n <= 0) return 0;
    if ((size_t)n > cap) {  // oversize: not a frame of ours; drain it, count it (HEALTH rx_oversized)
        while (udp_.available() > 0) (void)udp_.read();
        count_oversized();
        return 0;
    }
    return (size_t)udp_.read(buf, (size_t)n);
}

}  // namespace tg
