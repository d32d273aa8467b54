// clock.h (POSIX): real time (CLOCK_MONOTONIC since start) or a clock stepped by a simulator.
#pragma once
#include <stdint.h>

#include "hal_clock.h"

namespace tg {

class PosixClock : public Clock {
public:
    enum Mode { kReal, kStepped };
    explicit PosixClock(Mode mode = kReal);
    Mode mode() const { return mode_; }
    // Stepped mode: sets / advances the time (never backwards).
    void set_us(uint64_t t_us);
    void advance_us(uint64_t dt_us) { set_us(now64_us() + dt_us); }
    // Stepped mode: every read also advances the time by dt_us, as a real clock moves while the
    // loop runs (tests: the strut reads the clock at several points of one pass). 0: off.
    void set_read_step_us(uint32_t dt_us) { read_step_us_ = dt_us; }
    uint64_t now64_us();

protected:
    uint32_t read_us() override { return (uint32_t)now64_us(); }
    uint32_t read_ms() override { return (uint32_t)(now64_us() / 1000u); }

private:
    Mode mode_;
    uint64_t start_ns_ = 0;
    uint64_t stepped_us_ = 0;
    uint32_t read_step_us_ = 0;
};

}  // namespace tg
