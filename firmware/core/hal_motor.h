// hal_motor.h: the dual motor driver (TB6612FNG on the board, the plant in SIL).
// The public non-virtual methods check their arguments (motor index, finite command, range) and
// then call the board's hook. A command is a signed fraction of full PWM in [-1, 1] at the driver
// (the direction flip from configuration is applied by the caller, the controller).
#pragma once
#include <stdint.h>

namespace tg {

class MotorDriver {
public:
    static constexpr uint8_t kMotors = 2;

    // Drives motor m at cmd (clamped to [-1, 1]; NaN brakes). Leaves standby.
    void drive(uint8_t m, float cmd);
    // Short-brakes motor m (both driver inputs high).
    void brake(uint8_t m);
    // Brakes both motors and puts the driver in standby (STBY low): the failsafe state.
    void standby();
    // The last command applied to motor m (0 while braked or in standby).
    float command(uint8_t m) const { return m < kMotors ? cmd_[m] : 0.0f; }
    bool in_standby() const { return standby_; }

protected:
    ~MotorDriver() = default;
    virtual void hook_drive(uint8_t m, float cmd) = 0;
    virtual void hook_brake(uint8_t m) = 0;
    virtual void hook_standby(bool on) = 0;

private:
    float cmd_[kMotors] = {0.0f, 0.0f};
    bool standby_ = true;
};

}  // namespace tg
