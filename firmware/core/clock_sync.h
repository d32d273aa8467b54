// clock_sync.h: the strut's estimate of the base station's clock, from heartbeats.
//
// Every HEARTBEAT carries the base's time when it was sent; on arrival, offset = base - local is
// the true offset minus the one-way delay. The delay is never negative, so the largest offset in
// a short window (the least-delayed heartbeat) is the best estimate. A window of kWindow
// heartbeats (0.8 s at 10 Hz) keeps crystal drift (< 100 ppm, 0.08 ms) negligible and rides out
// delay spikes. Resolution 1 ms; the three struts agree to within a few ms on a quiet link.
#pragma once
#include <stdint.h>

namespace tg {

class ClockSync {
public:
    static constexpr uint8_t kWindow = 8;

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
