// config.h: the strut's persisted configuration: identity, secrets, controller gains,
// calibration, limits. Nothing of it is in source: a fresh board boots unprovisioned (no strut
// id, no key, no calibration) and is provisioned over USB serial (console.h) or the protocol's
// CONFIG message; the tuning values below are safe defaults that CONFIG overrides.
//
// Units: lengths in mm (names say _mm), times in ms, PWM as a fraction 0..1 of full scale,
// capacitance in pF. A tendon length is whatever the strain calibration measures, and that is the
// robot file's one convention (base_station/tensegrity_base/tendon_length.py): the distance between
// the tendon's attachment points, cap centre to cap centre on the published builds. The gait
// targets (100 + pos x RANGE mm) and LEN_MIN_MM / LEN_MAX_MM (100 / 240) are in it too. Gains act on millimetres: KP is PWM fraction per mm, KI per mm*s, KD per mm/s.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace tg {

constexpr uint16_t kConfigVersion = 1;
constexpr uint8_t kUnsetStrut = 255;
constexpr size_t kSsidMax = 32;
constexpr size_t kPassMax = 63;
constexpr size_t kKeyBytes = 32;

struct Config {
    uint16_t version;
    uint16_t size;
    uint32_t boot_count;  // incremented at every boot; the protocol's boot_id
    uint8_t strut_id;     // 0..2, kUnsetStrut when not provisioned
    uint8_t key_set;      // 1 when key holds the robot key
    uint8_t key[kKeyBytes];
    char wifi_ssid[kSsidMax + 1];
    char wifi_pass[kPassMax + 1];
    uint8_t base_ip[4];  // base station address (board build; SIL takes it from the command line)
    uint16_t base_port;
    uint16_t local_port;

    float kp[2], ki[2], kd[2];
    float cal_m[3], cal_b[3];  // C[pF] = m * L[mm] + b, per electrode; m == 0: not calibrated
    float len_min_mm[2], len_max_mm[2];
    float dir_flip[2];  // +1 or -1: motor polarity (positive command lengthens the tendon)
    float loop_hz;
    float deadband_mm[2], min_pwm[2], max_pwm[2];
    float heartbeat_timeout_ms;
    float stall_ms;
    float sensor_min_mm[3], sensor_max_mm[3];
    uint32_t checksum;  // BLAKE2s-32 of all bytes before it
};

// Result of a CONFIG set / console set, as a protocol NACK code (0 = accepted).
enum ConfigError : uint8_t { kConfigOk = 0, kConfigBadArgument = 3 };

// Unprovisioned configuration with the safe tuning defaults.
void config_defaults(Config &c);
// true when c is provisioned enough to arm: strut id, key and calibration present and the
// limits consistent. why (optional) gets a short reason when false.
bool config_ready(const Config &c, const char **why);
// Seals c (version, size, checksum) for storage.
void config_seal(Config &c);
// true when a stored record is intact (version, size, checksum).
bool config_intact(const Config &c);

// Sets parameter `param` (messages.json config_params code) at `index`; checks the range and the
// consistency (LEN_MIN < LEN_MAX ...). Returns kConfigOk or kConfigBadArgument; c is unchanged
// on failure.
uint8_t config_set(Config &c, uint8_t param, uint8_t index, float value);
// Reads parameter `param` at `index`; false for an unknown param or index.
bool config_get(const Config &c, uint8_t param, uint8_t index, float *value);
// Number of indices of param (2 per motor, 3 per sensor, 1 for globals), 0 when unknown.
uint8_t config_param_count(uint8_t param);
// Name of param ("KP") and back; nullptr / false when unknown.
const char *config_param_name(uint8_t param);
bool config_param_from_name(const char *name, uint8_t *param);

}  // namespace tg
