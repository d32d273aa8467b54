// Wire.h (fake, host): the SAMD core's TwoWire as the board layer uses it, on fake::i2c.
#pragma once
#include "Arduino.h"

class TwoWire {
public:
    void begin();  // resets the clock to 100 kHz, as SERCOM::initMasterWIRE(TWI_CLOCK) does
    void end() {}
    void setClock(uint32_t hz) { fake::i2c.clock_hz = hz; }
    void beginTransmission(uint8_t addr);
    size_t write(uint8_t b);
    uint8_t endTransmission(bool stop = true);
    uint8_t requestFrom(int addr, int n);
    int available();
    int read();

private:
    void transfer_bytes(size_t n);
    uint8_t addr_ = 0;
    std::vector<uint8_t> tx_, rx_;
    size_t rx_pos_ = 0;
};
extern TwoWire Wire;
