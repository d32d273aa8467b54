// failsafe.cpp: see failsafe.h.
#include "failsafe.h"

namespace tg {

bool StallDetector::update(float cmd, float length_mm, uint32_t now_ms)
{
    bool full = cmd >= full_ || cmd <= -full_;
    if (!full) {
        reset();
        return false;
    }
    float moved = length_mm - anchor_mm_;
    if (!active_ || moved > kStallMinMm || moved < -kStallMinMm) {
        active_ = true;
        anchor_mm_ = length_mm;
        anchor_ms_ = now_ms;
        over_ = 0;
        return false;
    }
    if ((uint32_t)(now_ms - anchor_ms_) < stall_ms_) {
        over_ = 0;
        return false;
    }
    if (over_ < kConfirmSamples) ++over_;
    return over_ >= kConfirmSamples;
}

float limit_target(float target_mm, float lo, float hi, bool *clamped)
{
    bool c = false;
    if (!(target_mm == target_mm)) {  // NaN: hold the middle of the range
        target_mm = 0.5f * (lo + hi);
        c = true;
    } else if (target_mm < lo) {
        target_mm = lo;
        c = true;
    } else if (target_mm > hi) {
        target_mm = hi;
        c = true;
    }
    if (clamped != nullptr) *clamped = c;
    return target_mm;
}

float limit_output(float out, float length_mm, float lo, float hi)
{
    if (out > 0.0f && length_mm >= hi) return 0.0f;
    if (out < 0.0f && length_mm <= lo) return 0.0f;
    return out;
}

}  // namespace tg
