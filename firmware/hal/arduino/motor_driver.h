// motor_driver.h (Arduino): the TB6612FNG, direction pins through digitalWrite, PWM at 20 kHz on
// TCC0.
//
// Hand-written rather than the SparkFun TB6612 library: its Motor::drive() always ends in
// analogWrite(PWM, speed), and on the SAMD core analogWrite(pin, 1) loads a compare value of
// 256 (8-bit value scaled to 16 bits), which at our 20 kHz period (2399) is a 10.7 % duty pulse
// before we could write the real one; it has no frequency setting either. The five pin writes it
// would do for us are below.
#pragma once
#include <stdint.h>

#include "board_libs.h"
#include "hal_motor.h"

namespace tg {

class ArduinoMotorDriver : public MotorDriver {
public:
    // Sets the pins (driver in standby, both motors braked at 0 % duty) and moves TCC0, which the
    // two PWM pins share, to 20 kHz. Call from setup().
    void begin();

protected:
    void hook_drive(uint8_t m, float cmd) override;
    void hook_brake(uint8_t m) override;
    void hook_standby(bool on) override;

private:
    void write_duty(uint8_t m, float duty);
    bool begun_ = false;
};

}  // namespace tg
