// battery_sense.h (POSIX): the pack voltage in SIL, from a profile: a list of (from_ms, volts)
// steps on the strut's clock (strut-sil --battery, the test rig). Without a profile the pack is
// not measured (read() false), as on a board without the divider.
#pragma once
#include <stdint.h>

#include "hal_battery.h"
#include "hal_clock.h"

namespace tg {

class PosixBattery : public BatterySense {
public:
    static constexpr int kMaxSteps = 8;
    explicit PosixBattery(Clock *clock) : clock_(clock) {}
    // Parses "V[@T_S],V[@T_S]...": volts V from T_S seconds after start_ms (the first step's T_S
    // may be left out: from the start). Steps in rising time. false (profile unchanged) on a
    // bad text; why gets the reason.
    bool set_profile(const char *text, uint32_t start_ms, const char **why);
    // A constant pack voltage from now on (tests).
    void set_volts(float v);

protected:
    bool hook_read(float *volts) override;

private:
    Clock *clock_;
    int n_ = 0;
    uint32_t at_ms_[kMaxSteps] = {};
    float volts_[kMaxSteps] = {};
};

}  // namespace tg
