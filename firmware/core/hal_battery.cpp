// hal_battery.cpp: range check of the battery interface (see hal_battery.h).
#include "hal_battery.h"

namespace tg {

bool BatterySense::read(float *volts)
{
    float v = 0.0f;
    if (volts == nullptr || !hook_read(&v)) return false;
    if (!(v >= 0.0f && v <= 30.0f)) return false;  // NaN or beyond any divider we fit: not a reading
    *volts = v;
    return true;
}

}  // namespace tg
