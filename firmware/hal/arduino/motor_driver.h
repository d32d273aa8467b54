// motor_driver.h (Arduino): the TB6612FNG through the SparkFun library, PWM at 20 kHz.
#pragma once
#include <Arduino.h>
#include <SparkFun_TB6612.h>

#include "hal_motor.h"

namespace tg {

class ArduinoMotorDriver : public MotorDriver {
public:
    // Constructs the library's Motor objects (call from setup(); no heap: placement new into
    // static storage) and moves the PWM pins' TCC0 to 20 kHz.
    void begin();

protected:
    void hook_drive(uint8_t m, float cmd) override;
    void hook_brake(uint8_t m) override;
    void hook_standby(bool on) override;

private:
    void write_duty(uint8_t m, float duty);
    Motor *motor_[2] = {nullptr, nullptr};
    alignas(Motor) unsigned char storage_[2][sizeof(Motor)];
};

}  // namespace tg
