// battery_sense.cpp (Arduino): see battery_sense.h.
#include "battery_sense.h"

#include "pins.h"

namespace tg {

void ArduinoBattery::begin()
{
    pinMode(pins::kPinVBAT_SENSE, INPUT);
    analogReadResolution(12);
}

bool ArduinoBattery::hook_read(float *volts)
{
    int raw = analogRead(pins::kPinVBAT_SENSE);  // one conversion, tens of us; the core samples at 10 Hz
    float v = (float)raw * (kAdcFullScaleV / 4095.0f) * kDivider;
    if (v < kFittedV) return false;
    *volts = v;
    return true;
}

}  // namespace tg
