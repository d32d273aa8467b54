// main.cpp (Arduino): the sketch entry of the strut firmware (`pio run -e nano33iot`).
// setup() builds the HAL objects and the core; loop() runs Strut::poll() and feeds the SAMD21
// watchdog. All objects are static: no heap after start-up.
#include <Adafruit_SleepyDog.h>
#include <Arduino.h>

#include "clock.h"
#include "console_port.h"
#include "datagram_link.h"
#include "motor_driver.h"
#include "pins.h"
#include "storage.h"
#include "strain_sensor.h"
#include "strut.h"

namespace {
constexpr int kWatchdogMs = 500;  // far above the worst loop, far below a runaway
tg::ArduinoClock g_clock;
tg::ArduinoMotorDriver g_motors;
tg::ArduinoStrainSensor g_strain;
tg::ArduinoDatagram g_net;
tg::ArduinoStorage g_storage;
tg::ArduinoConsolePort g_console;
tg::Strut g_strut(tg::StrutHal{&g_clock, &g_motors, &g_strain, &g_net, &g_storage, &g_console});
}  // namespace

static_assert(sizeof(tg::Strut) < 8192, "the core's state must leave the SAMD21's RAM to the libraries");

void setup()
{
    pinMode(tg::pins::kPinSTATUS_LED, OUTPUT);
    digitalWrite(tg::pins::kPinSTATUS_LED, LOW);
    Serial.begin(115200);  // USB CDC: the baud rate is nominal; never wait for a host
    g_motors.begin();      // driver in standby first: boot comes up disarmed
    (void)g_strain.begin();  // a missing MPR121 shows as SENSOR_I2C; the strut will not arm
    g_strut.begin();
    const tg::Config &c = g_strut.config();
    g_net.configure(c.wifi_ssid, c.wifi_pass, c.base_ip, c.base_port, c.local_port);
    Watchdog.enable(kWatchdogMs);
}

void loop()
{
    g_strut.poll();
    Watchdog.reset();
    // status LED: solid when armed, slow blink when disarmed
    bool armed = g_strut.state() == TG_STATE_ARMED_IDLE || g_strut.state() == TG_STATE_HOLDING ||
                 g_strut.state() == TG_STATE_RUNNING;
    digitalWrite(tg::pins::kPinSTATUS_LED, armed || ((millis() / 500u) & 1u) ? HIGH : LOW);
}
