// hal_datagram.cpp: argument checks of the datagram interface (see hal_datagram.h).
#include "hal_datagram.h"

namespace tg {

bool Datagram::send(const uint8_t *buf, size_t len)
{
    if (buf == nullptr || len == 0 || len > kMaxDatagram) return false;
    if (!hook_up()) return false;
    return hook_send(buf, len);
}

size_t Datagram::recv(uint8_t *buf, size_t cap)
{
    if (buf == nullptr || cap == 0) return 0;
    size_t n = hook_recv(buf, cap);
    return n <= cap ? n : 0;
}

}  // namespace tg
