// strain_sensor.h (POSIX): sensor readings come from the SIL plant.
#pragma once
#include "hal_strain.h"
#include "plant_port.h"

namespace tg {

class PosixStrainSensor : public StrainSensor {
public:
    explicit PosixStrainSensor(PlantPort *plant) : plant_(plant) {}
    // Simulates a failed bus read (tests).
    void fail_reads(bool on) { fail_ = on; }

protected:
    bool hook_read(uint16_t counts[kChannels]) override { return !fail_ && plant_->counts(counts); }
    // what the built-in plant's counts assume (plant_model.h), as the board's MPR121 settings
    Charge hook_charge() const override
    {
        PlantSettings s;
        return Charge{s.charge_ua, s.charge_us, s.vdd};
    }

private:
    PlantPort *plant_;
    bool fail_ = false;
};

}  // namespace tg
