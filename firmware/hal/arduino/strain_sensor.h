// strain_sensor.h (Arduino): the MPR121 through the Adafruit library, autoconfig off, fixed charge
// current and time, electrodes 0..2 read in one I2C burst at 400 kHz.
//
// Adafruit_MPR121::begin() calls Wire.begin() again (Adafruit_I2CDevice::begin), which resets the
// bus to 100 kHz: the clock is set after it. The SAMD Wire code has no timeouts (its SERCOM loops
// wait for bus flags forever): a burst is only started on an idle bus, and a bus seen busy (a
// device holding SDA or SCL) is re-initialised at most every kRecoverMs, the read failing
// meanwhile (SENSOR_I2C in the core: the motors of the tendons it senses stop).
#pragma once
#include <stdint.h>

#include "board_libs.h"
#include "hal_strain.h"

namespace tg {

class ArduinoStrainSensor : public StrainSensor {
public:
    static constexpr uint32_t kRecoverMs = 100;
    // Configures the MPR121 (call from setup()); false when it does not answer.
    bool begin();
    uint32_t bus_recoveries() const { return recoveries_; }

protected:
    bool hook_read(uint16_t counts[kChannels]) override;
    Charge hook_charge() const override;

private:
    bool bus_idle();
    Adafruit_MPR121 mpr_;
    bool ok_ = false;
    uint32_t recoveries_ = 0;
    uint32_t last_recover_ms_ = 0;
};

}  // namespace tg
