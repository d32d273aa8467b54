// clock.cpp (POSIX): see clock.h.
#include "clock.h"

#include <time.h>

namespace tg {

static uint64_t mono_ns()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

PosixClock::PosixClock(Mode mode) : mode_(mode) { start_ns_ = mono_ns(); }

void PosixClock::set_us(uint64_t t_us)
{
    if (t_us > stepped_us_) stepped_us_ = t_us;
}

uint64_t PosixClock::now64_us()
{
    if (mode_ == kStepped) {
        uint64_t t = stepped_us_;
        stepped_us_ += read_step_us_;
        return t;
    }
    // +1 s so that time stamps never start at 0 (0 reads as "never" in a few places)
    return (mono_ns() - start_ns_) / 1000u + 1000000u;
}

}  // namespace tg
