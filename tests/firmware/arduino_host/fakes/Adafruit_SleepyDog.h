// Adafruit_SleepyDog.h (fake, host): the SAMD watchdog of Adafruit SleepyDog 1.6.5 on fake time.
// enable(ms) picks the largest period of 2^n WDT cycles (1024 Hz) not above ms, as
// WatchdogSAMD::enable does, and returns it in ms.
#pragma once
#include "Arduino.h"

class WatchdogSAMD {
public:
    int enable(int max_period_ms = 0, bool is_for_sleep = false);
    void reset();
    void disable();
};
extern WatchdogSAMD Watchdog;
