// hal_clock.h: the time source of the strut. The HAL owns the clock: on the board it is the
// SAMD21's micros()/millis(); in the host build (strut-sil) it is wall time or a clock stepped by
// a simulator, so a run is repeatable and can go faster than real time.
#pragma once
#include <stdint.h>

namespace tg {

class Clock {
public:
    // Microseconds since boot; wraps every 71.6 min (compare with signed differences).
    uint32_t now_us() { return read_us(); }
    // Milliseconds since boot; wraps every 49.7 days.
    uint32_t now_ms() { return read_ms(); }

protected:
    ~Clock() = default;
    virtual uint32_t read_us() = 0;
    virtual uint32_t read_ms() = 0;
};

// Signed difference a - b of two wrapping 32-bit time stamps (a later than b when > 0).
inline int32_t time_diff(uint32_t a, uint32_t b) { return (int32_t)(a - b); }

}  // namespace tg
