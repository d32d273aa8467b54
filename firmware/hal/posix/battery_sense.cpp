// battery_sense.cpp (POSIX): see battery_sense.h.
#include "battery_sense.h"

#include <string.h>

#include "text.h"

namespace tg {

bool PosixBattery::set_profile(const char *text, uint32_t start_ms, const char **why)
{
    int n = 0;
    uint32_t at[kMaxSteps];
    float v[kMaxSteps];
    const char *p = text;
    while (p != nullptr && *p != '\0') {
        if (n == kMaxSteps) return (*why = "more than 8 steps"), false;
        char item[32];
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        if (len == 0 || len >= sizeof item) return (*why = "an empty or over-long step"), false;
        memcpy(item, p, len);
        item[len] = '\0';
        char *atsign = strchr(item, '@');
        float t_s = 0.0f;
        if (atsign != nullptr) {
            *atsign = '\0';
            if (!parse_float(atsign + 1, &t_s) || !(t_s >= 0.0f && t_s < 86400.0f))
                return (*why = "a step time that is not 0..86400 s"), false;
        }
        if (!parse_float(item, &v[n]) || !(v[n] >= 0.0f && v[n] <= 30.0f))
            return (*why = "a voltage that is not 0..30 V"), false;
        at[n] = start_ms + (uint32_t)(t_s * 1000.0f);
        if (n > 0 && at[n] <= at[n - 1]) return (*why = "step times that do not rise"), false;
        ++n;
        p = comma ? comma + 1 : nullptr;
    }
    if (n == 0) return (*why = "no step"), false;
    n_ = n;
    memcpy(at_ms_, at, sizeof at);
    memcpy(volts_, v, sizeof v);
    return true;
}

void PosixBattery::set_volts(float v)
{
    n_ = 1;
    at_ms_[0] = 0;
    volts_[0] = v;
}

bool PosixBattery::hook_read(float *volts)
{
    if (n_ == 0) return false;
    uint32_t now = clock_->now_ms();
    float v = volts_[0];
    for (int i = 0; i < n_; ++i) {
        if ((int32_t)(now - at_ms_[i]) >= 0) v = volts_[i];
    }
    *volts = v;
    return true;
}

}  // namespace tg
