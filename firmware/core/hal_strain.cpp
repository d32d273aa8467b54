// hal_strain.cpp: range check of the strain-sensor interface (see hal_strain.h).
#include "hal_strain.h"

namespace tg {

bool StrainSensor::read(uint16_t counts[kChannels])
{
    if (!hook_read(counts)) return false;
    for (uint8_t i = 0; i < kChannels; ++i) {
        if (counts[i] > kMaxCount) return false;
    }
    return true;
}

}  // namespace tg
