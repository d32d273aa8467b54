// hal_battery.h: the pack voltage (the VBAT_SENSE divider on the board's ADC, a set or scripted
// value in SIL). read() gives volts at the pack; false when the board has no measurement.
#pragma once
#include <stdint.h>

namespace tg {

class BatterySense {
public:
    // Pack voltage in volts; false when not measured (no divider fitted, or the reading failed).
    bool read(float *volts);

protected:
    ~BatterySense() = default;
    virtual bool hook_read(float *volts) = 0;
};

}  // namespace tg
