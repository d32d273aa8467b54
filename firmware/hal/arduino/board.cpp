// board.cpp (Arduino): see board.h.
#include "board.h"

#include "pins.h"

namespace tg {

Board::Board() : strut_(StrutHal{&clock_, &motors_, &strain_, &net_, &storage_, &console_, &battery_}) {}

void Board::setup()
{
    pinMode(pins::kPinSTATUS_LED, OUTPUT);
    digitalWrite(pins::kPinSTATUS_LED, LOW);
    Serial.begin(115200);  // USB CDC: the baud rate is nominal; never wait for a host
    motors_.begin();       // driver in standby first: boot comes up disarmed
    (void)strain_.begin();  // a missing MPR121 shows as SENSOR_I2C; the strut will not arm
    battery_.begin();
    strut_.begin();
    net_.begin(&strut_.config());  // the NINA module's first call (about 760 ms) happens here
    Watchdog.enable(kWatchdogMs);  // armed only after every blocking call
}

void Board::loop()
{
    strut_.poll();
    console_.pump();
    Watchdog.reset();
    // status LED: solid when armed, slow blink when disarmed
    uint8_t s = strut_.state();
    bool armed = s == TG_STATE_ARMED_IDLE || s == TG_STATE_HOLDING || s == TG_STATE_RUNNING;
    digitalWrite(pins::kPinSTATUS_LED, armed || ((millis() / 500u) & 1u) ? HIGH : LOW);
}

}  // namespace tg
