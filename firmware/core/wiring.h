// wiring.h: which tendons each strut drives and senses (base_station/tensegrity_base/data/reference/robot_3bar.json,
// motors.strut_of_motor and motors.sensors_read_by_strut; hardware/pin_map.json repeats them).
// A pytest test (tests/python/firmware/test_wiring_table.py) checks this table against the JSON.
#pragma once
#include <stdint.h>

namespace tg {

constexpr uint8_t kStruts = 3;
constexpr uint8_t kNoTendon = 255;

struct StrutWiring {
    uint8_t motor_tendon[2];   // tendon wound by motor 0 / motor 1 (actuated tendons 0..5)
    uint8_t sensor_tendon[3];  // tendon read by MPR121 electrode 0 / 1 / 2 (tendons 0..8)
    uint8_t motor_sensor[2];   // electrode (0..2) that reads motor m's tendon
};

// The wiring of strut id 0..2; nullptr for any other id.
const StrutWiring *wiring_for(uint8_t strut_id);

}  // namespace tg
