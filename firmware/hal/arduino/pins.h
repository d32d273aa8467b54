// pins.h (Arduino Nano 33 IoT): the strut's pin constants. hardware/pin_map.json is the source;
// tests/python/firmware/test_pin_map.py checks every constant here against it (signal names
// after the kPin prefix, Arduino pin numbers) and that every required signal has one.
#pragma once
#include <stdint.h>

namespace tg {
namespace pins {

constexpr uint8_t kPinTB6612_PWMA = 5;   // D5, PA05, TCC0/WO[1]: motor 0 PWM
constexpr uint8_t kPinTB6612_AIN1 = 7;   // D7, PA06
constexpr uint8_t kPinTB6612_AIN2 = 8;   // D8, PA18
constexpr uint8_t kPinTB6612_PWMB = 6;   // D6, PA04, TCC0/WO[0]: motor 1 PWM
constexpr uint8_t kPinTB6612_BIN1 = 9;   // D9, PA20
constexpr uint8_t kPinTB6612_BIN2 = 10;  // D10, PA21
constexpr uint8_t kPinTB6612_STBY = 4;   // D4, PA07: low = standby (failsafe)
constexpr uint8_t kPinI2C_SDA = 18;      // A4, PB08 (Wire)
constexpr uint8_t kPinI2C_SCL = 19;      // A5, PB09 (Wire)
constexpr uint8_t kPinMPR121_IRQ = 2;    // D2, PB10, active low
constexpr uint8_t kPinSTATUS_LED = 13;   // D13, PA17 (LED_BUILTIN)
// No encoder inputs: the motor encoders were dropped (hardware/pin_map.json notes say why).
constexpr uint8_t kPinVBAT_SENSE = 21;   // A7, PB03, AIN[11]: pack voltage, 100k/47k divider (battery_sense.h)

// TCC0 compare channels of the two PWM pins (WO[n] -> CC[n % 4]).
constexpr uint8_t kTccChannelPWMA = 1;
constexpr uint8_t kTccChannelPWMB = 0;
constexpr uint8_t kMpr121Address = 0x5A;
constexpr uint32_t kI2cHz = 400000;
constexpr uint32_t kPwmHz = 20000;  // above hearing

}  // namespace pins
}  // namespace tg
