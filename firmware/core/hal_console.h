// hal_console.h: the USB-serial console used for first provisioning (Serial on the board, stdin /
// stdout in SIL). Byte in, text out; never blocks.
#pragma once
#include <stdint.h>

namespace tg {

class ConsolePort {
public:
    // One received byte, or -1 when none is pending.
    int read_byte() { return hook_read(); }
    // Writes a NUL-terminated string (nothing for NULL).
    void write(const char *s)
    {
        if (s != nullptr) hook_write(s);
    }

protected:
    ~ConsolePort() = default;
    virtual int hook_read() = 0;
    virtual void hook_write(const char *s) = 0;
};

}  // namespace tg
