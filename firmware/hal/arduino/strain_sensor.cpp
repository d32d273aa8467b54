// strain_sensor.cpp (Arduino): see strain_sensor.h. Register values from the MPR121 data sheet;
// charge current 42 uA and charge time 1 us as the robot used them (robot_3bar.json
// strain_sensors); charge() hands the same values to the core's counts -> capacitance conversion.
#include "strain_sensor.h"

#include "pins.h"

namespace tg {

namespace {
constexpr uint8_t kRegFiltData0 = 0x04;
constexpr uint8_t kRegConfig1 = 0x5C;     // FFI[7:6] | CDC[5:0] (charge current, uA)
constexpr uint8_t kRegConfig2 = 0x5D;     // CDT[7:5] | SFI[4:3] | ESI[2:0]
constexpr uint8_t kRegEcr = 0x5E;         // electrode configuration: 0 stops, ELE_EN[3:0] runs
constexpr uint8_t kRegCdc0 = 0x5F;        // per-electrode charge current (0: use CONFIG1)
constexpr uint8_t kRegCdt01 = 0x6C;       // per-electrode charge time (0: use CONFIG2)
constexpr uint8_t kRegAutoconfig0 = 0x7B;
constexpr uint8_t kChargeUa = 42;
constexpr uint8_t kCdt1us = 2;            // CDT code 2 = 1 us
constexpr float kChargeUs = 1.0f;         // what kCdt1us means
constexpr float kVdd = 3.3f;              // the Nano 33 IoT's 3.3 V rail feeds the MPR121
constexpr uint8_t kElectrodes = 4;        // 0..2 strain tendons, 3 reference (robot_3bar.json)
constexpr uint8_t kBusBusy = 3;           // SERCOM I2CM STATUS.BUSSTATE: another master or a stuck line
}  // namespace

bool ArduinoStrainSensor::begin()
{
    pinMode(pins::kPinMPR121_IRQ, INPUT_PULLUP);
    bool found = mpr_.begin(pins::kMpr121Address, &Wire);  // runs Wire.begin(): 100 kHz
    Wire.setClock(pins::kI2cHz);                            // so the clock is set after it
    if (!found) return ok_ = false;
    mpr_.writeRegister(kRegEcr, 0x00);          // stop mode to configure
    mpr_.writeRegister(kRegAutoconfig0, 0x00);  // autoconfig off: fixed current and time
    mpr_.writeRegister(kRegConfig1, kChargeUa & 0x3F);
    mpr_.writeRegister(kRegConfig2, (uint8_t)(kCdt1us << 5));  // 1 us, 4 samples, 1 ms period
    for (uint8_t e = 0; e < 12; ++e) mpr_.writeRegister((uint8_t)(kRegCdc0 + e), 0);
    for (uint8_t r = 0; r < 6; ++r) mpr_.writeRegister((uint8_t)(kRegCdt01 + r), 0);
    mpr_.writeRegister(kRegEcr, (uint8_t)(0x80 | kElectrodes));  // run electrodes 0..3
    return ok_ = true;
}

StrainSensor::Charge ArduinoStrainSensor::hook_charge() const { return Charge{(float)kChargeUa, kChargeUs, kVdd}; }

bool ArduinoStrainSensor::bus_idle()
{
    if (SERCOM4->I2CM.STATUS.bit.BUSSTATE != kBusBusy) return true;
    uint32_t now = millis();
    if (recoveries_ == 0 || now - last_recover_ms_ >= kRecoverMs) {
        last_recover_ms_ = now;
        ++recoveries_;
        Wire.end();  // re-initialise the SERCOM: the bus state machine starts from idle
        Wire.begin();
        Wire.setClock(pins::kI2cHz);
    }
    return false;
}

bool ArduinoStrainSensor::hook_read(uint16_t counts[kChannels])
{
    if (!ok_ || !bus_idle()) return false;
    // One burst: filtered data of electrodes 0..2, 2 bytes each, little-endian, 10 bits.
    Wire.beginTransmission(pins::kMpr121Address);
    Wire.write(kRegFiltData0);
    if (Wire.endTransmission(false) != 0) return false;
    if (Wire.requestFrom((int)pins::kMpr121Address, (int)(2 * kChannels)) != 2 * kChannels) return false;
    for (uint8_t i = 0; i < kChannels; ++i) {
        uint16_t lo = (uint16_t)Wire.read();
        uint16_t hi = (uint16_t)Wire.read();
        counts[i] = (uint16_t)((hi << 8 | lo) & 0x3FF);
    }
    return true;
}

}  // namespace tg
