// strain_sensor.h (Arduino): the MPR121 through the Adafruit library, autoconfig off, fixed charge
// current and time, electrodes 0..2 read in one I2C burst.
#pragma once
#include <Adafruit_MPR121.h>
#include <Arduino.h>

#include "hal_strain.h"

namespace tg {

class ArduinoStrainSensor : public StrainSensor {
public:
    // Configures the MPR121 (call from setup()); false when it does not answer.
    bool begin();

protected:
    bool hook_read(uint16_t counts[kChannels]) override;

private:
    Adafruit_MPR121 mpr_;
    bool ok_ = false;
};

}  // namespace tg
