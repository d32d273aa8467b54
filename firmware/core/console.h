// console.h: the USB-serial provisioning console (a line parser; bytes come from ConsolePort).
//
// Commands (one per line, words separated by spaces; case-insensitive names):
//   help                       list the commands
//   show                       print the configuration (secrets masked: never printed back)
//   id <0..2>                  strut id
//   ssid <name>                WiFi network name (up to 32 bytes, no spaces)
//   pass <password>            WiFi password (up to 63 bytes, no spaces)
//   key <64 hex digits>        the robot's 32-byte protocol key
//   base <a.b.c.d> <port>      base station address (board build)
//   port <n>                   the strut's own UDP port
//   set <PARAM> <index> <value>  any messages.json config_params entry (KP 0 0.07, CAL_M 2 0.046 ...)
//   get <PARAM> <index>
//   save                       write the configuration to flash
// Replies start with "ok" or "error:". Changes are refused while the strut is armed.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "config.h"

namespace tg {

class Console {
public:
    static constexpr size_t kLineMax = 100;
    static constexpr size_t kReplyMax = 160;
    enum Action : uint8_t { kNone, kChanged, kSave };

    // Feeds one byte; returns true when a complete line is ready (then call execute()).
    bool feed(char c);
    const char *line() const { return line_; }
    // Runs one command line against c. reply gets the text to print (ends with '\n'); a multi-line
    // reply (show, help) is produced by calling execute() repeatedly while *more is set.
    Action execute(const char *line, Config &c, bool locked, char *reply, size_t cap, bool *more);

private:
    char line_[kLineMax + 1] = {};
    size_t len_ = 0;
    bool overflow_ = false;
    uint8_t show_row_ = 0;
};

}  // namespace tg
