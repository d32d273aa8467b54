// failsafe.cpp: see failsafe.h.
#include "failsafe.h"

namespace tg {

bool StillAtFull::update(float cmd, float length_mm, uint32_t now_ms)
{
    if (!(cmd * dir_ >= full_)) {  // below full in the watched direction (or NaN)
        reset();
        return false;
    }
    float moved = length_mm - anchor_mm_;
    if (!active_ || moved > kMinMoveMm || moved < -kMinMoveMm) {
        active_ = true;
        anchor_mm_ = length_mm;
        anchor_ms_ = now_ms;
        over_ = 0;
        return false;
    }
    if ((uint32_t)(now_ms - anchor_ms_) < hold_ms_) {
        over_ = 0;
        return false;
    }
    if (over_ < kConfirmSamples) ++over_;
    return over_ >= kConfirmSamples;
}

void TendonGuard::reset()
{
    stall_.reset();
    slack_.reset();
    held_ = false;
    newly_ = false;
    stalled_ = false;
}

TendonGuard::State TendonGuard::update(float u, float length_mm, float target_mm, float tol_mm, uint32_t now_ms,
                                       float *u_out)
{
    newly_ = false;
    *u_out = 0.0f;
    if (stalled_) return kStall;
    if (held_) {
        // Released by a new target (a new step, SET_TARGETS, a hold at new lengths) or by the
        // structure stretching the tendon past the step's tolerance (the controller winds in:
        // winding in is always allowed). Then normal control with fresh detectors, this tick.
        if (target_mm != held_target_mm_ || length_mm > target_mm + tol_mm) {
            held_ = false;
            stall_.reset();
            slack_.reset();
        } else {
            return kSlack;
        }
    }
    if (stall_.update(u, length_mm, now_ms)) {
        stalled_ = true;
        return kStall;
    }
    if (slack_.update(u, length_mm, now_ms)) {
        held_ = true;
        newly_ = true;
        held_target_mm_ = target_mm;
        slack_.reset();
        return kSlack;
    }
    *u_out = u;
    return kRun;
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
