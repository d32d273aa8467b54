// datagram_link.cpp (Arduino): see datagram_link.h.
#include "datagram_link.h"

#include <string.h>
#include <utility/wifi_drv.h>

namespace tg {

void ArduinoDatagram::configure(const char *ssid, const char *pass, const uint8_t base_ip[4], uint16_t base_port,
                                uint16_t local_port)
{
    ssid_ = ssid;
    pass_ = pass;
    base_ = IPAddress(base_ip[0], base_ip[1], base_ip[2], base_ip[3]);
    base_port_ = base_port;
    local_port_ = local_port;
}

void ArduinoDatagram::hook_service(uint32_t now_ms)
{
    if (ssid_ == nullptr || ssid_[0] == '\0') return;  // not provisioned: stays down
    uint8_t st = WiFi.status();
    if (st == WL_CONNECTED) {
        if (!up_) {
            up_ = udp_.begin(local_port_) != 0;
            trying_ = false;
        }
        return;
    }
    if (up_) {  // lost the network
        udp_.stop();
        up_ = false;
    }
    if (!trying_ || (int32_t)(now_ms - next_try_ms_) >= 0) {
        // The driver call only hands the credentials to the NINA module and returns; WiFi.begin()
        // would then poll for up to tens of seconds, which must never happen in the control loop.
        WiFiDrv::wifiSetPassphrase(ssid_, (uint8_t)strlen(ssid_), pass_, (uint8_t)strlen(pass_));
        trying_ = true;
        next_try_ms_ = now_ms + kRetryMs;
    }
}

bool ArduinoDatagram::hook_send(const uint8_t *buf, size_t len)
{
    if (!udp_.beginPacket(base_, base_port_)) return false;
    udp_.write(buf, len);
    return udp_.endPacket() != 0;
}

size_t ArduinoDatagram::hook_recv(uint8_t *buf, size_t cap)
{
    int n = udp_.parsePacket();
    if (n <= 0) return 0;
    if ((size_t)n > cap) {  // oversize: not a frame of ours; drain it
        while (udp_.available() > 0) (void)udp_.read();
        return 0;
    }
    return (size_t)udp_.read(buf, (size_t)n);
}

}  // namespace tg
