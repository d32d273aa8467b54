// console_port.cpp (Arduino): see console_port.h.
#include "console_port.h"

#include <string.h>

namespace tg {

void ArduinoConsolePort::hook_write(const char *s)
{
    size_t n = strlen(s);
    if ((size_t)Serial.availableForWrite() >= n) Serial.write(s, n);
}

}  // namespace tg
