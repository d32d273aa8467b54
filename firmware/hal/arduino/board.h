// board.h (Arduino): the strut board: every HAL object and the core, and what the sketch's
// setup() and loop() do with them (main.cpp holds the one static instance; the host harness in
// tests/firmware/test_arduino_* builds fresh ones against fakes of the Arduino libraries).
//
// setup() does every blocking initialisation (USB serial, motor pins and TCC0, the MPR121, the ADC,
// NINA module's 760 ms first call, the configuration load and boot count) and only then arms the
// 500 ms watchdog. loop() runs Strut::poll(), one console packet and the LED, each bounded well
// below the watchdog period: the WiFi status is polled every 100 ms (one SPI round trip), a
// console packet waits at most the CDC's 70 ms timeout, an I2C burst is only started on an idle
// bus.
#pragma once
#include "battery_sense.h"
#include "board_libs.h"
#include "clock.h"
#include "console_port.h"
#include "datagram_link.h"
#include "motor_driver.h"
#include "storage.h"
#include "strain_sensor.h"
#include "strut.h"

namespace tg {

class Board {
public:
    static constexpr int kWatchdogMs = 500;  // far above the worst loop pass, far below a runaway
    Board();
    void setup();
    void loop();
    Strut &strut() { return strut_; }
    ArduinoConsolePort &console() { return console_; }
    ArduinoDatagram &net() { return net_; }
    ArduinoMotorDriver &motors() { return motors_; }

private:
    ArduinoClock clock_;
    ArduinoMotorDriver motors_;
    ArduinoStrainSensor strain_;
    ArduinoDatagram net_;
    ArduinoStorage storage_;
    ArduinoConsolePort console_;
    ArduinoBattery battery_;
    Strut strut_;
};

}  // namespace tg
