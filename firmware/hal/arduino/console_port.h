// console_port.h (Arduino): the provisioning console on the USB serial port. Never blocks: text
// that does not fit the USB buffer is dropped.
#pragma once
#include <Arduino.h>

#include "hal_console.h"

namespace tg {

class ArduinoConsolePort : public ConsolePort {
protected:
    int hook_read() override { return Serial.available() > 0 ? Serial.read() : -1; }
    void hook_write(const char *s) override;
};

}  // namespace tg
