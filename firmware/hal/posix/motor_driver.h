// motor_driver.h (POSIX): the motor driver hooks hand the commands to the SIL plant.
#pragma once
#include "hal_motor.h"
#include "plant_port.h"

namespace tg {

class PosixMotorDriver : public MotorDriver {
public:
    explicit PosixMotorDriver(PlantPort *plant) : plant_(plant) {}

protected:
    void hook_drive(uint8_t m, float cmd) override { plant_->set_command(m, cmd); }
    void hook_brake(uint8_t m) override { plant_->set_command(m, 0.0f); }
    void hook_standby(bool on) override { plant_->set_standby(on); }

private:
    PlantPort *plant_;
};

}  // namespace tg
