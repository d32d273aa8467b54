// hal_motor.cpp: argument checks of the motor driver interface (see hal_motor.h).
#include "hal_motor.h"

namespace tg {

void MotorDriver::drive(uint8_t m, float cmd)
{
    if (m >= kMotors) return;
    if (!(cmd == cmd)) {  // NaN: never drive on a nonsense command
        brake(m);
        return;
    }
    if (cmd > 1.0f) cmd = 1.0f;
    if (cmd < -1.0f) cmd = -1.0f;
    if (standby_) {
        hook_standby(false);
        standby_ = false;
    }
    cmd_[m] = cmd;
    hook_drive(m, cmd);
}

void MotorDriver::brake(uint8_t m)
{
    if (m >= kMotors) return;
    cmd_[m] = 0.0f;
    hook_brake(m);
}

void MotorDriver::standby()
{
    for (uint8_t m = 0; m < kMotors; ++m) brake(m);
    hook_standby(true);
    standby_ = true;
}

}  // namespace tg
