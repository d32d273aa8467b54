// plant_model.cpp: see plant_model.h.
#include "plant_model.h"

namespace tg {

void PlantModel::configure(const PlantSettings &s)
{
    s_ = s;
    // rpm -> rad/s -> mm/s at the winch surface
    max_speed_mm_s_ = s.no_load_rpm * (2.0f * 3.14159265f / 60.0f) * s.winch_radius_m * 1000.0f;
    rng_ = s.seed ? s.seed : 1u;
}

void PlantModel::reset(float l0_mm, float l1_mm)
{
    len_[0] = l0_mm;
    len_[1] = l1_mm;
    speed_[0] = speed_[1] = 0.0f;
    passive_ = s_.passive_mm;
}

void PlantModel::set_electrode_map(const int8_t electrode_motor[3])
{
    for (int e = 0; e < 3; ++e) electrode_motor_[e] = electrode_motor[e];
}

void PlantModel::step(const float cmd[2], bool standby, float dt_s)
{
    float a = s_.tau_s > 0.0f ? dt_s / (s_.tau_s + dt_s) : 1.0f;
    for (int m = 0; m < 2; ++m) {
        float c = standby ? 0.0f : cmd[m] * s_.polarity[m];
        if (c > 1.0f) c = 1.0f;
        if (c < -1.0f) c = -1.0f;
        if (c < s_.stiction && c > -s_.stiction) c = 0.0f;
        speed_[m] += a * (c * max_speed_mm_s_ - speed_[m]);
        if (jam_[m]) speed_[m] = 0.0f;
        len_[m] += speed_[m] * dt_s;
        if (len_[m] < s_.min_mm) {
            len_[m] = s_.min_mm;
            speed_[m] = 0.0f;
        }
        if (len_[m] > s_.max_mm) {
            len_[m] = s_.max_mm;
            speed_[m] = 0.0f;
        }
    }
    // passive spring: stretched a little when the actuated tendons are long
    passive_ = s_.passive_mm + 0.1f * (0.5f * (len_[0] + len_[1]) - 170.0f);
}

uint16_t PlantModel::counts_for(uint8_t e, float l_mm)
{
    float c_pf = s_.cal_m[e] * l_mm + s_.cal_b[e];
    if (!(c_pf > 0.0f)) return 0;
    float k = s_.charge_ua * s_.charge_us * 1024.0f / s_.vdd;
    float counts = k / c_pf;
    if (s_.noise) {
        rng_ = rng_ * 1664525u + 1013904223u;  // LCG: repeatable noise, no libc state
        counts += (float)((int32_t)((rng_ >> 16) % 3u) - 1);  // -1, 0 or +1 count
    }
    if (counts < 0.0f) counts = 0.0f;
    if (counts > 1023.0f) counts = 1023.0f;
    return (uint16_t)(counts + 0.5f);
}

void PlantModel::counts(uint16_t out[3])
{
    for (uint8_t e = 0; e < 3; ++e) {
        if (forced_[e] != 0xFFFF) {
            out[e] = forced_[e];
            continue;
        }
        int8_t m = electrode_motor_[e];
        out[e] = counts_for(e, m >= 0 ? len_[m] : passive_);
    }
}

}  // namespace tg
