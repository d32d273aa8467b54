// sensing.h: MPR121 counts -> capacitance -> tendon length, filtering, and the detection of
// impossible readings.
//
// Capacitance: C[pF] = I_charge[uA] * T_charge[us] * 1024 / (counts * Vdd[V]) (MPR121 data sheet;
// the robot used 42 uA, 1 us, 3.3 V: C = 13033 / counts). Length: L[mm] = (C - b) / m with the
// per-electrode calibration C = m L + b. Filtering: a median of the last 3 counts, then a
// first-order low-pass on the length. Faults (latched until clear_faults()):
//   SENSOR_I2C    3 bus reads in a row failed
//   SENSOR_RANGE  counts 0 or 1023 (open / shorted electrode) or length outside
//                 [sensor_min_mm, sensor_max_mm] for 3 samples in a row
//   SENSOR_JUMP   the median length moved away from the filtered length by more than
//                 kJumpMm + kJumpRateMmS * (time since the oldest sample behind the filtered
//                 value): a rate check, not a per-sample one, so a late control tick (a busy
//                 SIL host, a long I2C stall) that sees a real tendon move of 60 ms is no fault,
//                 while 60 mm within three on-time samples still is (a winch moves about 0.4 mm
//                 per 5 ms tick). A move larger than kJumpMm that passes the rate check re-seeds
//                 the low-pass: the filter's fixed step is meant for on-time samples only.
//   SENSOR_STUCK  counts bit-identical for kStuckMs while that tendon's motor is driven
#pragma once
#include <stdint.h>

namespace tg {

struct SensingSettings {
    float cal_m[3], cal_b[3];
    float min_mm[3], max_mm[3];
    float charge_ua;  // MPR121 charge current
    float charge_us;  // MPR121 charge time
    float vdd;        // supply voltage
    float lpf_tau_s;  // length low-pass time constant
};

class Sensing {
public:
    static constexpr float kJumpMm = 25.0f;
    // Fastest believable tendon speed: about 6x the winch's no-load speed (220 rpm at a 3.5 mm
    // winch radius = 80.6 mm/s, robot_3bar.json motors), so the SIL's 4x motor model
    // (strut-sil --plant-speed 4) still passes.
    static constexpr float kJumpRateMmS = 500.0f;
    static constexpr uint32_t kStuckMs = 1500;
    static constexpr uint8_t kRangeSamples = 3;
    static constexpr uint8_t kI2cSamples = 3;

    void configure(const SensingSettings &s, float dt_s);
    // One sample. counts: electrode counts (ignored when !bus_ok). driven[i]: the motor on
    // electrode i's tendon is commanded (enables the stuck check).
    void update(const uint16_t counts[3], bool bus_ok, uint32_t now_ms, const bool driven[3]);
    float length_mm(uint8_t i) const { return len_[i]; }
    uint16_t counts(uint8_t i) const { return median_[i]; }
    bool valid(uint8_t i) const { return have_[i] && faults_[i] == 0; }
    // Fault bits (messages.json fault_bits masks) of electrode i, and of all three OR-ed.
    uint16_t faults(uint8_t i) const { return faults_[i]; }
    uint16_t all_faults() const { return (uint16_t)(faults_[0] | faults_[1] | faults_[2]); }
    void clear_faults();

    float capacitance_pf(uint16_t counts) const;
    float length_from_counts(uint8_t i, uint16_t counts) const;

private:
    SensingSettings s_{};
    float k_ = 0.0f;  // I*T*1024/Vdd
    float alpha_ = 1.0f;
    uint16_t hist_[3][3] = {};
    uint32_t hist_ms_[3][3] = {};  // sample time of each history entry
    uint8_t nhist_[3] = {};
    uint16_t median_[3] = {};
    float len_[3] = {};
    bool have_[3] = {};
    uint16_t faults_[3] = {};
    uint8_t range_run_[3] = {};
    uint8_t i2c_run_ = 0;
    uint16_t last_raw_[3] = {};
    uint32_t same_since_ms_[3] = {};
};

}  // namespace tg
