// console_port.cpp (Arduino): see console_port.h.
#include "console_port.h"

#include <string.h>

namespace tg {

void ArduinoConsolePort::hook_write(const char *s)
{
    size_t n = strlen(s);
    if (n > kQueue - n_) {  // whole strings or nothing: a cut line would read as a different reply
        dropped_ += (uint32_t)n;
        return;
    }
    for (size_t i = 0; i < n; ++i) q_[(head_ + n_ + i) % kQueue] = s[i];
    n_ += n;
}

void ArduinoConsolePort::pump()
{
    if (n_ == 0) return;
    size_t room = (size_t)Serial.availableForWrite();
    size_t k = n_ < kPacket ? n_ : kPacket;
    if (k > room) k = room;
    if (k == 0) return;
    char pkt[kPacket];
    for (size_t i = 0; i < k; ++i) pkt[i] = q_[(head_ + i) % kQueue];
    Serial.write(reinterpret_cast<const uint8_t *>(pkt), k);
    head_ = (head_ + k) % kQueue;
    n_ -= k;
}

}  // namespace tg
