// battery_sense.h (Arduino): the pack voltage through the VBAT_SENSE divider (100 k over 47 k,
// hardware/pin_map.json, carrier board R1/R2) on A7, 12-bit ADC against the core's default
// reference (3.3 V full scale). Under kFittedV at the pack the reading is "not measured": a board
// on USB alone (no pack) or without the divider; the low-battery rule then never trips, so a lab
// must fit the divider (hardware/README.md).
#pragma once
#include "board_libs.h"
#include "hal_battery.h"

namespace tg {

class ArduinoBattery : public BatterySense {
public:
    static constexpr float kDivider = (100.0f + 47.0f) / 47.0f;  // pack volts per pin volt
    static constexpr float kAdcFullScaleV = 3.3f;
    static constexpr float kFittedV = 1.0f;
    void begin();

protected:
    bool hook_read(float *volts) override;
};

}  // namespace tg
