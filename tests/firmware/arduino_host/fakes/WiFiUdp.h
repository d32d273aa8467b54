// WiFiUdp.h (fake, host): WiFiNINA 1.8.14's WiFiUDP. Unbound (_sock == NO_SOCKET_AVAIL, 255),
// parsePacket() still asks the module about socket 255 (an SPI round trip, initialising the
// module if needed).
#pragma once
#include "WiFiNINA.h"

class WiFiUDP {
public:
    uint8_t begin(uint16_t port);
    void stop();
    int beginPacket(IPAddress ip, uint16_t port);
    size_t write(const uint8_t *buf, size_t n);
    int endPacket();
    int parsePacket();
    int available();
    int read();
    int read(unsigned char *buf, size_t len);

private:
    uint8_t sock_ = 255;
    fake::Datagram out_{};
    std::vector<uint8_t> in_;
    size_t in_pos_ = 0;
};
