// clock.h (Arduino): micros() / millis() of the SAMD21 core.
#pragma once
#include "board_libs.h"
#include "hal_clock.h"

namespace tg {

class ArduinoClock : public Clock {
protected:
    uint32_t read_us() override { return micros(); }
    uint32_t read_ms() override { return millis(); }
};

}  // namespace tg
