// console_port.h (POSIX): the provisioning console on stdin / stdout (non-blocking), or none.
#pragma once
#include "hal_console.h"

namespace tg {

class PosixConsolePort : public ConsolePort {
public:
    // enabled: read stdin (set non-blocking) and write stdout; otherwise a no-op port.
    explicit PosixConsolePort(bool enabled);

protected:
    int hook_read() override;
    void hook_write(const char *s) override;

private:
    bool enabled_;
    bool eof_ = false;
};

}  // namespace tg
