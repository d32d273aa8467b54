// battery.cpp: see battery.h.
#include "battery.h"

namespace tg {

void BatteryMonitor::update(BatterySense *sense, uint32_t now_ms)
{
    if (sense == nullptr) return;
    if (started_ && (int32_t)(now_ms - next_ms_) < 0) return;
    started_ = true;
    next_ms_ = now_ms + kSampleMs;
    float v = 0.0f;
    if (!sense->read(&v)) {
        measured_ = false;  // a lost reading neither trips nor clears the rule
        return;
    }
    if (!measured_) {
        v_ = v;  // the first reading starts the filter
    } else {
        const float dt = (float)kSampleMs * 0.001f;
        v_ += (v - v_) * (dt / (kTauS + dt));
    }
    measured_ = true;
    if (v_ < kLowV) {
        if (!below_) {
            below_ = true;
            below_since_ms_ = now_ms;
        }
        if ((uint32_t)(now_ms - below_since_ms_) >= kHoldMs) low_ = true;
    } else {
        below_ = false;
        if (v_ > kOkV) low_ = false;
    }
}

uint8_t BatteryMonitor::decivolts() const
{
    if (!measured_) return 0;
    float d = v_ * 10.0f + 0.5f;
    if (d < 1.0f) return 1;  // a measured 0 V still reads as measured
    return d > 255.0f ? (uint8_t)255 : (uint8_t)d;
}

}  // namespace tg
