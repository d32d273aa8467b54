// config.cpp: defaults, validation, parameter access and sealing of the configuration record.
#include "config.h"

#include <string.h>

// tg_blake2s.h declares both `struct tg_blake2s` and a function `tg_blake2s`, which C++'s
// -Wshadow flags (reported to the protocol owner); the header is C and correct as C.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#include "tg_blake2s.h"
#pragma GCC diagnostic pop
#include "tg_proto_gen.h"

namespace tg {

namespace {

struct ParamInfo {
    uint8_t code;
    const char *name;
    uint8_t count;
    float lo, hi;
};

// Ranges are what a sane strut accepts; anything outside is BAD_ARGUMENT.
// HEARTBEAT_TIMEOUT_MS is capped at 200 ms so that brake + standby always land within 250 ms.
const ParamInfo kParams[] = {
    {TG_PARAM_KP, "KP", 2, 0.0f, 10.0f},
    {TG_PARAM_KI, "KI", 2, 0.0f, 50.0f},
    {TG_PARAM_KD, "KD", 2, 0.0f, 1.0f},
    {TG_PARAM_CAL_M, "CAL_M", 3, 0.0001f, 10.0f},
    {TG_PARAM_CAL_B, "CAL_B", 3, -1000.0f, 1000.0f},
    {TG_PARAM_LEN_MIN_MM, "LEN_MIN_MM", 2, 20.0f, 400.0f},
    {TG_PARAM_LEN_MAX_MM, "LEN_MAX_MM", 2, 20.0f, 400.0f},
    {TG_PARAM_DIR_FLIP, "DIR_FLIP", 2, -1.0f, 1.0f},
    {TG_PARAM_LOOP_HZ, "LOOP_HZ", 1, 50.0f, 1000.0f},
    {TG_PARAM_DEADBAND_MM, "DEADBAND_MM", 2, 0.0f, 20.0f},
    {TG_PARAM_MIN_PWM, "MIN_PWM", 2, 0.0f, 0.5f},
    {TG_PARAM_MAX_PWM, "MAX_PWM", 2, 0.05f, 1.0f},
    {TG_PARAM_HEARTBEAT_TIMEOUT_MS, "HEARTBEAT_TIMEOUT_MS", 1, 20.0f, 200.0f},
    {TG_PARAM_STALL_MS, "STALL_MS", 1, 100.0f, 10000.0f},
    {TG_PARAM_STRUT_ID, "STRUT_ID", 1, 0.0f, 2.0f},
    {TG_PARAM_SENSOR_MIN_MM, "SENSOR_MIN_MM", 3, 0.0f, 1000.0f},
    {TG_PARAM_SENSOR_MAX_MM, "SENSOR_MAX_MM", 3, 0.0f, 1000.0f},
};

const ParamInfo *info(uint8_t param)
{
    for (const ParamInfo &p : kParams) {
        if (p.code == param) return &p;
    }
    return nullptr;
}

float *slot(Config &c, uint8_t param, uint8_t i)
{
    switch (param) {
    case TG_PARAM_KP: return &c.kp[i];
    case TG_PARAM_KI: return &c.ki[i];
    case TG_PARAM_KD: return &c.kd[i];
    case TG_PARAM_CAL_M: return &c.cal_m[i];
    case TG_PARAM_CAL_B: return &c.cal_b[i];
    case TG_PARAM_LEN_MIN_MM: return &c.len_min_mm[i];
    case TG_PARAM_LEN_MAX_MM: return &c.len_max_mm[i];
    case TG_PARAM_DIR_FLIP: return &c.dir_flip[i];
    case TG_PARAM_LOOP_HZ: return &c.loop_hz;
    case TG_PARAM_DEADBAND_MM: return &c.deadband_mm[i];
    case TG_PARAM_MIN_PWM: return &c.min_pwm[i];
    case TG_PARAM_MAX_PWM: return &c.max_pwm[i];
    case TG_PARAM_HEARTBEAT_TIMEOUT_MS: return &c.heartbeat_timeout_ms;
    case TG_PARAM_STALL_MS: return &c.stall_ms;
    case TG_PARAM_SENSOR_MIN_MM: return &c.sensor_min_mm[i];
    case TG_PARAM_SENSOR_MAX_MM: return &c.sensor_max_mm[i];
    default: return nullptr;
    }
}

bool consistent(const Config &c)
{
    for (int m = 0; m < 2; ++m) {
        if (!(c.len_min_mm[m] < c.len_max_mm[m])) return false;
        if (!(c.min_pwm[m] <= c.max_pwm[m])) return false;
        if (c.dir_flip[m] != 1.0f && c.dir_flip[m] != -1.0f) return false;
    }
    for (int s = 0; s < 3; ++s) {
        if (!(c.sensor_min_mm[s] < c.sensor_max_mm[s])) return false;
    }
    return true;
}

uint32_t checksum_of(const Config &c)
{
    uint32_t h = 0;
    // 4-byte keyless BLAKE2s of the record before the checksum field; cannot fail for these sizes.
    if (tg_blake2s(&h, sizeof h, nullptr, 0, &c, offsetof(Config, checksum)) != TG_OK) return 0;
    return h;
}

}  // namespace

void config_defaults(Config &c)
{
    memset(&c, 0, sizeof c);
    c.version = kConfigVersion;
    c.size = (uint16_t)sizeof(Config);
    c.strut_id = kUnsetStrut;
    c.base_port = 9750;
    c.local_port = 9751;
    for (int m = 0; m < 2; ++m) {
        // The published gains (kp 10 on (L-100)/100 mm, output scaled to 70 %) give 0.07 per mm.
        c.kp[m] = 0.07f;
        c.ki[m] = 0.02f;
        c.kd[m] = 0.002f;
        // 100 mm is the published "0" of the gaits; sensors break above 240 mm.
        c.len_min_mm[m] = 100.0f;
        c.len_max_mm[m] = 240.0f;
        c.dir_flip[m] = 1.0f;
        c.deadband_mm[m] = 1.5f;
        c.min_pwm[m] = 0.08f;
        c.max_pwm[m] = 0.7f;
    }
    for (int s = 0; s < 3; ++s) {
        c.cal_m[s] = 0.0f;  // not calibrated
        c.cal_b[s] = 0.0f;
        c.sensor_min_mm[s] = 60.0f;
        c.sensor_max_mm[s] = 360.0f;
    }
    c.loop_hz = 200.0f;
    c.heartbeat_timeout_ms = 200.0f;
    c.stall_ms = 600.0f;
}

bool config_ready(const Config &c, const char **why)
{
    const char *r = nullptr;
    if (c.strut_id > 2) r = "strut id not set";
    else if (!c.key_set) r = "protocol key not set";
    else if (c.cal_m[0] <= 0.0f || c.cal_m[1] <= 0.0f || c.cal_m[2] <= 0.0f) r = "sensors not calibrated";
    else if (!consistent(c)) r = "limits inconsistent";
    if (why != nullptr) *why = r;
    return r == nullptr;
}

void config_seal(Config &c)
{
    c.version = kConfigVersion;
    c.size = (uint16_t)sizeof(Config);
    c.checksum = checksum_of(c);
}

bool config_intact(const Config &c)
{
    return c.version == kConfigVersion && c.size == sizeof(Config) && c.checksum == checksum_of(c);
}

uint8_t config_param_count(uint8_t param)
{
    const ParamInfo *p = info(param);
    return p != nullptr ? p->count : 0;
}

const char *config_param_name(uint8_t param)
{
    const ParamInfo *p = info(param);
    return p != nullptr ? p->name : nullptr;
}

bool config_param_from_name(const char *name, uint8_t *param)
{
    for (const ParamInfo &p : kParams) {
        const char *a = p.name, *b = name;
        while (*a && (*a == *b || *a == *b - ('a' - 'A'))) ++a, ++b;
        if (*a == '\0' && *b == '\0') {
            *param = p.code;
            return true;
        }
    }
    return false;
}

uint8_t config_set(Config &c, uint8_t param, uint8_t index, float value)
{
    const ParamInfo *p = info(param);
    if (p == nullptr || index >= p->count) return kConfigBadArgument;
    if (!(value >= p->lo && value <= p->hi)) return kConfigBadArgument;  // also rejects NaN
    if (param == TG_PARAM_STRUT_ID) {
        if (value != (float)(uint8_t)value) return kConfigBadArgument;
        c.strut_id = (uint8_t)value;
        return kConfigOk;
    }
    if (param == TG_PARAM_DIR_FLIP && value != 1.0f && value != -1.0f) return kConfigBadArgument;
    float *s = slot(c, param, index);
    float old = *s;
    *s = value;
    if (!consistent(c)) {
        *s = old;
        return kConfigBadArgument;
    }
    return kConfigOk;
}

bool config_get(const Config &c, uint8_t param, uint8_t index, float *value)
{
    const ParamInfo *p = info(param);
    if (p == nullptr || index >= p->count) return false;
    if (param == TG_PARAM_STRUT_ID) {
        *value = c.strut_id == kUnsetStrut ? -1.0f : (float)c.strut_id;
        return true;
    }
    *value = *slot(const_cast<Config &>(c), param, index);
    return true;
}

}  // namespace tg
