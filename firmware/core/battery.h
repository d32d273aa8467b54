// battery.h: the low-battery rule of one strut's 2S LiPo pack (hardware/power/README.md: 8.4 V
// full, stop at 6.6 V = 3.3 V per cell).
//
// The pack is sampled every kSampleMs (an ADC conversion costs tens of us on the SAMD21) and
// low-passed (kTauS: motor current dips the pack for a moment; such a dip is no empty pack).
// The filtered voltage below kLowV for kHoldMs makes the pack low; it is good again only above
// kOkV (hysteresis: a resting pack recovers a few tenths of a volt, which must not re-arm it).
// The strut brakes both motors, goes to FAULT and raises FAULT BATTERY_LOW when the pack becomes
// low while armed, and refuses ARM while it is low (strut.cpp).
#pragma once
#include <stdint.h>

#include "hal_battery.h"

namespace tg {

class BatteryMonitor {
public:
    static constexpr float kLowV = 6.6f;
    static constexpr float kOkV = 7.0f;
    static constexpr uint32_t kHoldMs = 1000;
    static constexpr uint32_t kSampleMs = 100;
    static constexpr float kTauS = 0.5f;

    // Samples sense (nullptr: not measured) when a sample is due at now_ms.
    void update(BatterySense *sense, uint32_t now_ms);
    bool measured() const { return measured_; }
    bool low() const { return low_; }
    float volts() const { return measured_ ? v_ : 0.0f; }
    // The filtered voltage in 0.1 V for TELEMETRY battery_dv (0 when not measured, at most 255).
    uint8_t decivolts() const;

private:
    bool measured_ = false, low_ = false, below_ = false, started_ = false;
    float v_ = 0.0f;
    uint32_t next_ms_ = 0, below_since_ms_ = 0;
};

}  // namespace tg
