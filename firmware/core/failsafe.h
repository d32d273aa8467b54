// failsafe.h: the pieces that stop motors whatever the rest of the firmware wants.
//   HeartbeatWatch  motors brake when no valid heartbeat came for timeout_ms, and the driver goes
//                   to standby kStandbyAfterMs later (both within 250 ms with timeout <= 200 ms)
//   StallDetector   a motor at (nearly) full command whose tendon length has not changed by
//                   kStallMinMm within stall_ms is stalled, once kConfirmSamples samples in a
//                   row say so (a late tick otherwise judges a length that is still stale)
//   limit_target / limit_output  tendon lengths stay inside the configured hard limits: targets
//                   are clamped, and an output that would drive a tendon further past a limit is 0
#pragma once
#include <stdint.h>

namespace tg {

class HeartbeatWatch {
public:
    static constexpr uint32_t kStandbyAfterMs = 30;
    void configure(uint32_t timeout_ms) { timeout_ms_ = timeout_ms; }
    void feed(uint32_t now_ms)
    {
        last_ms_ = now_ms;
        seen_ = true;
    }
    void forget() { seen_ = false; }
    bool seen() const { return seen_; }
    // Time since the last heartbeat (a large value when none was seen).
    uint32_t age_ms(uint32_t now_ms) const { return seen_ ? (uint32_t)(now_ms - last_ms_) : 0xFFFFFFFFu; }
    bool expired(uint32_t now_ms) const { return age_ms(now_ms) > timeout_ms_; }
    bool standby_due(uint32_t now_ms) const { return age_ms(now_ms) > timeout_ms_ + kStandbyAfterMs; }

private:
    uint32_t timeout_ms_ = 200;
    uint32_t last_ms_ = 0;
    bool seen_ = false;
};

class StallDetector {
public:
    static constexpr float kStallMinMm = 2.0f;
    static constexpr float kFullFraction = 0.9f;
    // The lengths come through a median of three, so after a late tick (a busy host in SIL) the
    // first sample or two still show the length from before the gap; three in a row are fresh.
    static constexpr uint8_t kConfirmSamples = 3;
    void configure(uint32_t stall_ms, float max_pwm)
    {
        stall_ms_ = stall_ms;
        full_ = max_pwm * kFullFraction;
    }
    void reset()
    {
        active_ = false;
        over_ = 0;
    }
    // One sample; returns true when the motor is stalled.
    bool update(float cmd, float length_mm, uint32_t now_ms);

private:
    uint32_t stall_ms_ = 600;
    float full_ = 0.63f;
    bool active_ = false;
    float anchor_mm_ = 0.0f;
    uint32_t anchor_ms_ = 0;
    uint8_t over_ = 0;  // consecutive samples past stall_ms
};

// Clamps target into [lo, hi]; sets *clamped when it had to.
float limit_target(float target_mm, float lo, float hi, bool *clamped);
// 0 when out would drive a tendon at length_mm further beyond [lo, hi] (positive lengthens).
float limit_output(float out, float length_mm, float lo, float hi);

}  // namespace tg
