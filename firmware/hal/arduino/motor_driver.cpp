// motor_driver.cpp (Arduino): see motor_driver.h.
//
// analogWrite()'s first call on a pin attaches it to TCC0 and starts TCC0 at 48 MHz / 65536 =
// 732 Hz (audible). begin() lets the core do that once with duty 0, then, with TCC0 stopped,
// sets the 20 kHz period and zeroes the counter: a counter left above the new, shorter period
// would otherwise run on to 65535 before wrapping (one long pulse). Duty cycles go into the
// compare buffers (CCB), which TCC0 takes at the next period boundary: no glitch.
#include "motor_driver.h"

#include "pins.h"

namespace tg {

namespace {
constexpr uint32_t kTccPeriod = 48000000u / pins::kPwmHz - 1u;  // 2399 at 20 kHz

void tcc0_sync()
{
    while (TCC0->SYNCBUSY.reg != 0) {
    }
}

struct MotorPins {
    uint8_t in1, in2;
};
constexpr MotorPins kPins[2] = {{pins::kPinTB6612_AIN1, pins::kPinTB6612_AIN2},
                                {pins::kPinTB6612_BIN1, pins::kPinTB6612_BIN2}};
}  // namespace

void ArduinoMotorDriver::begin()
{
    using namespace pins;
    pinMode(kPinTB6612_STBY, OUTPUT);
    digitalWrite(kPinTB6612_STBY, LOW);  // standby first: boot comes up disarmed
    for (const MotorPins &p : kPins) {
        pinMode(p.in1, OUTPUT);
        pinMode(p.in2, OUTPUT);
        digitalWrite(p.in1, HIGH);  // short brake
        digitalWrite(p.in2, HIGH);
    }
    analogWrite(kPinTB6612_PWMA, 0);  // attach both pins to TCC0, duty 0
    analogWrite(kPinTB6612_PWMB, 0);
    TCC0->CTRLA.bit.ENABLE = 0;
    tcc0_sync();
    TCC0->COUNT.reg = 0;
    tcc0_sync();
    TCC0->PER.reg = kTccPeriod;
    tcc0_sync();
    TCC0->CC[kTccChannelPWMA].reg = 0;
    TCC0->CC[kTccChannelPWMB].reg = 0;
    tcc0_sync();
    TCC0->CTRLA.bit.ENABLE = 1;
    tcc0_sync();
    begun_ = true;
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
    if (!begun_ || m > 1) return;
    bool fwd = cmd >= 0.0f;
    write_duty(m, fwd ? cmd : -cmd);  // duty first: a direction change never runs at the old duty
    digitalWrite(kPins[m].in1, fwd ? HIGH : LOW);
    digitalWrite(kPins[m].in2, fwd ? LOW : HIGH);
    digitalWrite(pins::kPinTB6612_STBY, HIGH);
}

void ArduinoMotorDriver::hook_brake(uint8_t m)
{
    if (!begun_ || m > 1) return;
    write_duty(m, 0.0f);
    digitalWrite(kPins[m].in1, HIGH);
    digitalWrite(kPins[m].in2, HIGH);
}

void ArduinoMotorDriver::hook_standby(bool on)
{
    if (!begun_) return;
    if (on) {
        write_duty(0, 0.0f);
        write_duty(1, 0.0f);
        digitalWrite(pins::kPinTB6612_STBY, LOW);  // both outputs off
    } else {
        digitalWrite(pins::kPinTB6612_STBY, HIGH);
    }
}

}  // namespace tg
