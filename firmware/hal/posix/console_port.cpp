// console_port.cpp (POSIX): see console_port.h.
#include "console_port.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

namespace tg {

PosixConsolePort::PosixConsolePort(bool enabled) : enabled_(enabled)
{
    if (enabled_) fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK);
}

int PosixConsolePort::hook_read()
{
    if (!enabled_ || eof_) return -1;
    unsigned char c;
    ssize_t n = read(0, &c, 1);
    if (n == 0) eof_ = true;
    return n == 1 ? (int)c : -1;
}

void PosixConsolePort::hook_write(const char *s)
{
    if (!enabled_) return;
    fputs(s, stdout);
    fflush(stdout);
}

}  // namespace tg
