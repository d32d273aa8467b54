// clock_sync.h: the strut's estimate of the base station's clock, from heartbeats.
//
// Every HEARTBEAT carries the base's time when it was sent; on arrival, offset = base - local is
// the true offset minus the one-way delay. The delay is never negative, so the largest offset in
// a window (the least-delayed heartbeat) is the best estimate. kWindow heartbeats: 0.64 s at the
// base's 50 Hz (3.2 s at the 10 Hz minimum) keeps crystal drift (< 100 ppm, 0.3 ms) negligible,
// and on a jittery link (0-50 ms of delay, issue 20's soak) the least-delayed of 32 is within
// 15 ms of the true delay but with probability 0.7^32 = 1e-5 (the 8 of before: 6e-2), so the
// struts' clocks, and the steps they begin at one base time, agree to a few ms. Resolution 1 ms.
#pragma once
#include <stdint.h>

namespace tg {

class ClockSync {
public:
    static constexpr uint8_t kWindow = 32;

    void reset() { n_ = 0; }
    void on_heartbeat(uint32_t base_ms, uint32_t local_ms);
    bool synced() const { return n_ > 0; }
    // The base station's clock now, in ms (local time when not synced).
    uint32_t base_now(uint32_t local_ms) const { return local_ms + (uint32_t)offset_; }
    int32_t offset_ms() const { return offset_; }

private:
    int32_t window_[kWindow] = {};
    uint8_t n_ = 0;
    uint8_t next_ = 0;
    int32_t offset_ = 0;
};

}  // namespace tg
