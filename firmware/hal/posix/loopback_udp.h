// loopback_udp.h (POSIX only): the one place that opens the SIL's non-blocking UDP sockets on
// 127.0.0.1, shared by the strut link (datagram_link) and the external plant port (plant_port).
#pragma once

#include <stdint.h>

namespace tg {

// Opens a non-blocking UDP socket bound to 127.0.0.1:local_port (0 = any free port). Returns the
// file descriptor, or -1 on failure; *bound_port (when given) receives the port actually bound.
int open_loopback_udp(uint16_t local_port, uint16_t *bound_port);

}  // namespace tg
