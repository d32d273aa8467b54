// hal_strain.h: the capacitive strain-sensor front end (MPR121 on the board, the plant in SIL).
// read() returns the three electrodes' filtered 10-bit counts (electrodes 0, 1, 2 read the
// strut's sensors_read_by_strut in order) taken in one burst, and false when the bus read failed
// or a count is outside the 10-bit range. charge() gives the front end's charge current, charge
// time and supply as the board set them: the core's counts -> pF conversion
// (C = I * T * 1024 / (counts * Vdd), core/sensing.h) takes them from here, not from a copy.
#pragma once
#include <stdint.h>

namespace tg {

class StrainSensor {
public:
    static constexpr uint8_t kChannels = 3;
    static constexpr uint16_t kMaxCount = 1023;

    struct Charge {
        float current_ua;  // charge current, uA
        float time_us;     // charge time, us
        float vdd;         // supply, V
    };

    bool read(uint16_t counts[kChannels]);
    Charge charge() const { return hook_charge(); }

protected:
    ~StrainSensor() = default;
    virtual bool hook_read(uint16_t counts[kChannels]) = 0;
    virtual Charge hook_charge() const = 0;
};

}  // namespace tg
