// plant_model.h: the built-in motor + tendon model of one strut (used by strut-sil by default and
// by the controller tests).
//
// Each motor: first-order speed response (time constant tau_s) to its command, no motion below
// the stiction command, full speed no_load_rpm at the winch (base_station/tensegrity_base/data/reference/robot_3bar.json:
// 220 rpm, winch radius 3.5 mm -> 80.6 mm/s, a 100 mm change in about 1.3 s at full command,
// about 2 s at the controller's default 70 % limit). Positive command (after polarity) unwinds:
// the tendon lengthens. Lengths stop at the physical ends [min_mm, max_mm] (the motor stalls
// there). The passive tendon stays near its in-structure length (passive_mm) with a small
// coupling to the mean actuated length. Sensor: C = m L + b per electrode, counts =
// I*T*1024/(C*Vdd) rounded to the MPR121's 10-bit integer, plus optional +-1 count noise.
#pragma once
#include <stdint.h>

namespace tg {

struct PlantSettings {
    float winch_radius_m = 0.0035f;
    float no_load_rpm = 220.0f;
    float tau_s = 0.03f;
    float stiction = 0.04f;
    float min_mm = 80.0f, max_mm = 260.0f;
    float passive_mm = 290.0f;
    float polarity[2] = {1.0f, 1.0f};  // the motors' wiring: -1 reverses a motor
    float cal_m[3] = {0.0f, 0.0f, 0.0f};  // the sensors' true calibration
    float cal_b[3] = {0.0f, 0.0f, 0.0f};
    float charge_ua = 42.0f, charge_us = 1.0f, vdd = 3.3f;
    bool noise = false;
    uint32_t seed = 1;
};

class PlantModel {
public:
    void configure(const PlantSettings &s);
    // Lengths at t = 0: motor tendons l0, l1, passive from settings.
    void reset(float l0_mm, float l1_mm);
    // Advances by dt_s with the driver commands cmd[2] in [-1, 1] (standby: both 0, coasting).
    void step(const float cmd[2], bool standby, float dt_s);
    // Electrode order: electrode e reads motor sensor_motor[e] (0, 1) or the passive tendon (-1).
    void set_electrode_map(const int8_t electrode_motor[3]);
    void counts(uint16_t out[3]);
    float length_mm(uint8_t motor) const { return len_[motor]; }
    float passive_mm() const { return passive_; }
    float speed_mm_s(uint8_t motor) const { return speed_[motor]; }
    // Holds motor m's tendon still whatever the command (a jammed winch or a slack tendon whose
    // length cannot grow: winding in against it stalls, paying out is slack-held; failsafe.h).
    void jam(uint8_t m, bool on) { jam_[m] = on; }
    // Moves motor m's tendon by mm whatever the motor does (the structure stretching it), for the
    // slack rule's release test.
    void displace(uint8_t m, float mm) { len_[m] += mm; }
    // Forces electrode e's reading (0xFFFF: back to the model), for sensor-fault tests.
    void force_counts(uint8_t e, uint16_t c) { forced_[e] = c; }

private:
    uint16_t counts_for(uint8_t e, float l_mm);
    PlantSettings s_{};
    float max_speed_mm_s_ = 80.6f;
    float len_[2] = {150.0f, 150.0f};
    float speed_[2] = {0.0f, 0.0f};
    float passive_ = 290.0f;
    int8_t electrode_motor_[3] = {0, 1, -1};
    bool jam_[2] = {false, false};
    uint16_t forced_[3] = {0xFFFF, 0xFFFF, 0xFFFF};
    uint32_t rng_ = 1;
};

}  // namespace tg
