// sensing.cpp: see sensing.h.
#include "sensing.h"

#include "tg_proto_gen.h"

namespace tg {

static uint16_t median3(uint16_t a, uint16_t b, uint16_t c)
{
    if (a > b) {
        uint16_t t = a;
        a = b;
        b = t;
    }
    if (b > c) b = c;
    return a > b ? a : b;
}

void Sensing::configure(const SensingSettings &s, float dt_s)
{
    s_ = s;
    k_ = s.vdd > 0.0f ? s.charge_ua * s.charge_us * 1024.0f / s.vdd : 0.0f;
    alpha_ = s.lpf_tau_s > 0.0f ? dt_s / (s.lpf_tau_s + dt_s) : 1.0f;
}

float Sensing::capacitance_pf(uint16_t c) const { return c == 0 ? 0.0f : k_ / (float)c; }

float Sensing::length_from_counts(uint8_t i, uint16_t c) const
{
    if (i >= 3 || c == 0 || s_.cal_m[i] <= 0.0f) return 0.0f;
    return (capacitance_pf(c) - s_.cal_b[i]) / s_.cal_m[i];
}

void Sensing::clear_faults()
{
    for (uint8_t i = 0; i < 3; ++i) {
        faults_[i] = 0;
        range_run_[i] = 0;
        nhist_[i] = 0;
        have_[i] = false;
    }
    i2c_run_ = 0;
}

void Sensing::update(const uint16_t counts[3], bool bus_ok, uint32_t now_ms, const bool driven[3])
{
    if (!bus_ok) {
        if (i2c_run_ < 255) ++i2c_run_;
        if (i2c_run_ >= kI2cSamples) {
            for (uint8_t i = 0; i < 3; ++i) faults_[i] |= TG_FAULT_SENSOR_I2C;
        }
        return;
    }
    i2c_run_ = 0;
    for (uint8_t i = 0; i < 3; ++i) {
        uint16_t c = counts[i];
        // stuck: identical raw counts while the tendon is being driven
        if (c != last_raw_[i] || !driven[i]) {
            last_raw_[i] = c;
            same_since_ms_[i] = now_ms;
        } else if ((uint32_t)(now_ms - same_since_ms_[i]) >= kStuckMs) {
            faults_[i] |= TG_FAULT_SENSOR_STUCK;
        }
        // median of the last three samples; `oldest_ms` is the time of the sample that leaves the
        // window, the oldest one the filtered length can rest on
        uint32_t oldest_ms = hist_ms_[i][0];
        hist_[i][0] = hist_[i][1];
        hist_[i][1] = hist_[i][2];
        hist_[i][2] = c;
        hist_ms_[i][0] = hist_ms_[i][1];
        hist_ms_[i][1] = hist_ms_[i][2];
        hist_ms_[i][2] = now_ms;
        if (nhist_[i] < 3) {
            ++nhist_[i];
            if (nhist_[i] == 1) {
                hist_[i][0] = hist_[i][1] = c;
                hist_ms_[i][0] = hist_ms_[i][1] = now_ms;
                oldest_ms = now_ms;
            }
        }
        uint16_t med = median3(hist_[i][0], hist_[i][1], hist_[i][2]);
        median_[i] = med;
        if (s_.cal_m[i] <= 0.0f) {  // not calibrated: no length (CONFIG_INVALID says why)
            have_[i] = false;
            continue;
        }
        bool rail = (med == 0 || med >= 1023);
        float l = rail ? 0.0f : length_from_counts(i, med);
        bool out = rail || !(l >= s_.min_mm[i] && l <= s_.max_mm[i]);
        if (out) {
            if (range_run_[i] < 255) ++range_run_[i];
            if (range_run_[i] >= kRangeSamples) faults_[i] |= TG_FAULT_SENSOR_RANGE;
            continue;  // never feed an impossible length into the filter
        }
        range_run_[i] = 0;
        if (!have_[i]) {
            len_[i] = l;
            have_[i] = true;
            continue;
        }
        float jump = l - len_[i];
        float span_s = (float)(uint32_t)(now_ms - oldest_ms) * 0.001f;
        float limit = kJumpMm + kJumpRateMmS * span_s;
        if (jump > limit || jump < -limit) {
            faults_[i] |= TG_FAULT_SENSOR_JUMP;
            continue;
        }
        if (jump > kJumpMm || jump < -kJumpMm) {
            len_[i] = l;  // a real move across a late sample: no low-pass across the gap
            continue;
        }
        len_[i] += alpha_ * (l - len_[i]);
    }
}

}  // namespace tg
