// hal_strain.h: the capacitive strain-sensor front end (MPR121 on the board, the plant in SIL).
// read() returns the three electrodes' filtered 10-bit counts (electrodes 0, 1, 2 read the
// strut's sensors_read_by_strut in order) taken in one burst, and false when the bus read failed
// or a count is outside the 10-bit range.
#pragma once
#include <stdint.h>

namespace tg {

class StrainSensor {
public:
    static constexpr uint8_t kChannels = 3;
    static constexpr uint16_t kMaxCount = 1023;

    bool read(uint16_t counts[kChannels]);

protected:
    ~StrainSensor() = default;
    virtual bool hook_read(uint16_t counts[kChannels]) = 0;
};

}  // namespace tg
