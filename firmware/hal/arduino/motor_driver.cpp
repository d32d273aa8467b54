// motor_driver.cpp (Arduino): see motor_driver.h.
//
// The SparkFun library sets the direction pins, brake and standby; its drive() also calls
// analogWrite(), which the SAMD core runs on TCC0 at 48 MHz / 65536 = 732 Hz (audible whine). We
// let it configure the pins once, then set TCC0's period for 20 kHz and write the duty cycle into
// the compare buffer ourselves after every drive() (the SparkFun library has no frequency setting).
#include "motor_driver.h"

#include <new>

#include "pins.h"

namespace tg {

namespace {
constexpr uint32_t kTccPeriod = 48000000u / pins::kPwmHz - 1u;  // 2399 at 20 kHz

void tcc0_sync()
{
    while (TCC0->SYNCBUSY.reg != 0) {
    }
}
}  // namespace

void ArduinoMotorDriver::begin()
{
    using namespace pins;
    motor_[0] = new (storage_[0]) Motor(kPinTB6612_AIN1, kPinTB6612_AIN2, kPinTB6612_PWMA, 1, kPinTB6612_STBY);
    motor_[1] = new (storage_[1]) Motor(kPinTB6612_BIN1, kPinTB6612_BIN2, kPinTB6612_PWMB, 1, kPinTB6612_STBY);
    // Let the core attach both pins to TCC0 (analogWrite's first call per pin), then re-time TCC0.
    analogWrite(kPinTB6612_PWMA, 0);
    analogWrite(kPinTB6612_PWMB, 0);
    TCC0->CTRLA.bit.ENABLE = 0;
    tcc0_sync();
    TCC0->PER.reg = kTccPeriod;
    tcc0_sync();
    TCC0->CTRLA.bit.ENABLE = 1;
    tcc0_sync();
    motor_[0]->standby();
}

void ArduinoMotorDriver::write_duty(uint8_t m, float duty)
{
    uint32_t cc = (uint32_t)(duty * (float)kTccPeriod + 0.5f);
    if (cc > kTccPeriod) cc = kTccPeriod;
    TCC0->CCB[m == 0 ? pins::kTccChannelPWMA : pins::kTccChannelPWMB].reg = cc;
    tcc0_sync();
}

void ArduinoMotorDriver::hook_drive(uint8_t m, float cmd)
{
    if (motor_[m] == nullptr) return;
    // direction (and STBY high) through the library, duty at 20 kHz through TCC0
    motor_[m]->drive(cmd >= 0.0f ? 1 : -1);
    write_duty(m, cmd >= 0.0f ? cmd : -cmd);
}

void ArduinoMotorDriver::hook_brake(uint8_t m)
{
    if (motor_[m] == nullptr) return;
    motor_[m]->brake();
    write_duty(m, 0.0f);
}

void ArduinoMotorDriver::hook_standby(bool on)
{
    if (motor_[0] == nullptr) return;
    if (on) {
        write_duty(0, 0.0f);
        write_duty(1, 0.0f);
        motor_[0]->standby();  // STBY low: both outputs off
    } else {
        digitalWrite(pins::kPinTB6612_STBY, HIGH);
    }
}

}  // namespace tg
