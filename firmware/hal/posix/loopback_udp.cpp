// loopback_udp.cpp (POSIX): see loopback_udp.h.
#include "loopback_udp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace tg {

int open_loopback_udp(uint16_t local_port, uint16_t *bound_port)
{
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) return -1;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(local_port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd, (sockaddr *)&a, sizeof a) != 0 ||
        fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) != 0) {
        close(fd);
        return -1;
    }
    if (bound_port) {
        socklen_t al = sizeof a;
        *bound_port = getsockname(fd, (sockaddr *)&a, &al) == 0 ? ntohs(a.sin_port) : local_port;
    }
    return fd;
}

}  // namespace tg
