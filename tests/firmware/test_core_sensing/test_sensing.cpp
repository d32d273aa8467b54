// Sensing (firmware/core/sensing.h): MPR121 counts -> capacitance -> length with the per-tendon
// linear model, against the real calibration in
// shared/reference/strain_calibration_open_source_platform.json (embedded in
// firmware/hal/posix/reference_calibration.h, which tests/python/firmware checks against the
// JSON), the median filter, and the detection of impossible readings.
#include <math.h>

#include "reference_calibration.h"
#include "sensing.h"
#include "tg_proto_gen.h"
#include "unity.h"

using namespace tg;

namespace {
// sensors of strut 0 read tendons 4, 2, 8 (robot_3bar.json motors.sensors_read_by_strut)
const uint8_t kTendons[3] = {4, 2, 8};

SensingSettings settings_for(const uint8_t tendons[3])
{
    SensingSettings s{};
    for (int i = 0; i < 3; ++i) {
        s.cal_m[i] = kRefCalM[tendons[i]];
        s.cal_b[i] = kRefCalB[tendons[i]];
        s.min_mm[i] = 60.0f;
        s.max_mm[i] = 360.0f;
    }
    s.charge_ua = 42.0f;
    s.charge_us = 1.0f;
    s.vdd = 3.3f;
    s.lpf_tau_s = 0.0f;  // no low-pass: the tests look at single samples
    return s;
}

uint16_t counts_for(uint8_t tendon, float l_mm)
{
    float c = kRefCalM[tendon] * l_mm + kRefCalB[tendon];
    return (uint16_t)(42.0f * 1.0f * 1024.0f / 3.3f / c + 0.5f);
}

void feed(Sensing &s, uint16_t a, uint16_t b, uint16_t c, uint32_t t_ms, int n = 1, bool driven = false)
{
    uint16_t counts[3] = {a, b, c};
    bool d[3] = {driven, driven, false};
    for (int i = 0; i < n; ++i) s.update(counts, true, t_ms + (uint32_t)i * 5u, d);
}
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_capacitance_from_counts_matches_robot_constant(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    // 42 uA * 1 us * 1024 / 3.3 V = 13033 pF*count (robot_3bar.json strain_sensors)
    TEST_ASSERT_FLOAT_WITHIN(1.0f, 13033.0f, s.capacitance_pf(1));
    TEST_ASSERT_FLOAT_WITHIN(0.01f, 13032.7f / 555.0f, s.capacitance_pf(555));
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, s.capacitance_pf(0));
}

void test_length_round_trip_every_tendon_within_quantisation(void)
{
    // For every tendon of the real calibration: L -> C -> 10-bit counts -> L, across the
    // calibration points (actuated 100..220 mm, passive 250..330 mm). One count is about 1 mm.
    for (uint8_t t = 0; t < 9; ++t) {
        uint8_t tendons[3] = {t, t, t};
        Sensing s;
        s.configure(settings_for(tendons), 0.005f);
        float lo = t < 6 ? 100.0f : 250.0f, hi = t < 6 ? 220.0f : 330.0f;
        for (float l = lo; l <= hi + 0.1f; l += 10.0f) {
            uint16_t c = counts_for(t, l);
            float back = s.length_from_counts(0, c);
            // half a count of quantisation in length: dL = C^2 / (13033 m) / 2
            float cap = kRefCalM[t] * l + kRefCalB[t];
            float half_count_mm = cap * cap / (13033.0f * kRefCalM[t]) * 0.5f;
            TEST_ASSERT_FLOAT_WITHIN(half_count_mm + 0.05f, l, back);
        }
    }
}

void test_linear_model_inverse(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    // tendon 4: m = 0.0462 pF/mm, b = 14.854 pF; at 200 mm C = 24.094 pF, counts = 540.9
    uint16_t c = counts_for(4, 200.0f);
    TEST_ASSERT_EQUAL_UINT16(541, c);
    TEST_ASSERT_FLOAT_WITHIN(1.0f, 200.0f, s.length_from_counts(0, c));
    // longer tendon -> more capacitance -> fewer counts
    TEST_ASSERT_TRUE(counts_for(4, 220.0f) < counts_for(4, 200.0f));
}

void test_median_rejects_single_spike(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t a = counts_for(4, 200.0f), b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    feed(s, a, b, c, 0, 5);
    float before = s.length_mm(0);
    feed(s, (uint16_t)(a - 150), b, c, 30);  // one wild sample (about +150 mm)
    TEST_ASSERT_FLOAT_WITHIN(0.5f, before, s.length_mm(0));
    TEST_ASSERT_EQUAL_UINT16(0, s.all_faults());
    TEST_ASSERT_TRUE(s.valid(0) && s.valid(1) && s.valid(2));
}

void test_out_of_range_is_a_sensor_fault(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t a = counts_for(4, 200.0f), b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    feed(s, a, b, c, 0, 5);
    feed(s, a, 1023, c, 30, 4);  // railed electrode (open / shorted)
    TEST_ASSERT_EQUAL_UINT16(TG_FAULT_SENSOR_RANGE, s.faults(1));
    TEST_ASSERT_FALSE(s.valid(1));
    TEST_ASSERT_TRUE(s.valid(0));
    // a length outside the configured range (here 20 mm) as well
    Sensing s2;
    s2.configure(settings_for(kTendons), 0.005f);
    feed(s2, counts_for(4, 20.0f), b, c, 0, 4);
    TEST_ASSERT_EQUAL_UINT16(TG_FAULT_SENSOR_RANGE, s2.faults(0));
}

void test_sudden_jump_is_a_sensor_fault(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t a = counts_for(4, 200.0f), b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    feed(s, a, b, c, 0, 5);
    feed(s, counts_for(4, 140.0f), b, c, 30, 3);  // 60 mm in 10 ms: no winch does that
    TEST_ASSERT_TRUE((s.faults(0) & TG_FAULT_SENSOR_JUMP) != 0);
    TEST_ASSERT_EQUAL_UINT16(0, s.faults(1));
}

// A strut process descheduled for 200 ms (a loaded SIL host: strut.cpp then restarts its tick
// schedule and flags LOOP_OVERRUN) while its tendon winds at 4x the winch's no-load speed
// (80.6 mm/s, robot_3bar.json; the SIL bench's --plant-speed 4) reads a real 64 mm move in one
// sample. That is no sensor fault, and the filtered length (with the strut's 10 ms low-pass,
// strut.cpp kLengthTauS) follows the tendon again within a few samples.
void test_late_tick_during_a_fast_move_is_not_a_jump(void)
{
    SensingSettings st = settings_for(kTendons);
    st.lpf_tau_s = 0.01f;
    Sensing s;
    s.configure(st, 0.005f);
    const float v_mm_ms = 4.0f * 80.6f / 1000.0f;
    const uint16_t b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    uint32_t t = 0;
    for (; t <= 100; t += 5) feed(s, counts_for(4, 110.0f + v_mm_ms * (float)t), b, c, t, 1, true);
    TEST_ASSERT_EQUAL_UINT16(0, s.all_faults());
    for (t = 300; t <= 330; t += 5) {  // the first sample 200 ms late, then on time again
        feed(s, counts_for(4, 110.0f + v_mm_ms * (float)t), b, c, t, 1, true);
        TEST_ASSERT_EQUAL_UINT16_MESSAGE(0, s.all_faults(), "a late sample of a real move raised a fault");
    }
    TEST_ASSERT_TRUE(s.valid(0));
    // median (one sample behind) + low-pass lag at 0.32 mm/ms: about 5 mm, plus quantisation
    TEST_ASSERT_FLOAT_WITHIN(8.0f, 110.0f + v_mm_ms * 330.0f, s.length_mm(0));
}

// The rate check still catches what no tendon does: 80 mm across a 40 ms gap (2000 mm/s, the
// check allows 25 mm + 500 mm/s), and 60 mm between on-time samples (test above).
void test_jump_faster_than_any_tendon_across_a_gap_is_a_fault(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    feed(s, counts_for(4, 200.0f), b, c, 0, 5);
    feed(s, counts_for(4, 120.0f), b, c, 60, 3);
    TEST_ASSERT_TRUE((s.faults(0) & TG_FAULT_SENSOR_JUMP) != 0);
    TEST_ASSERT_EQUAL_UINT16(0, s.faults(1));
}

void test_stuck_reading_while_driven_is_a_fault(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t a = counts_for(4, 200.0f), b = counts_for(2, 180.0f), c = counts_for(8, 290.0f);
    // not driven: identical counts for 3 s are fine (a tendon at rest)
    feed(s, a, b, c, 0, 600, false);
    TEST_ASSERT_EQUAL_UINT16(0, s.all_faults());
    // driven: identical counts for longer than kStuckMs is a stuck sensor
    feed(s, a, b, c, 3000, 400, true);
    TEST_ASSERT_TRUE((s.faults(0) & TG_FAULT_SENSOR_STUCK) != 0);
    TEST_ASSERT_TRUE((s.faults(2) & TG_FAULT_SENSOR_STUCK) == 0);  // passive: never driven
}

void test_bus_failure_is_an_i2c_fault_and_clears(void)
{
    Sensing s;
    s.configure(settings_for(kTendons), 0.005f);
    uint16_t counts[3] = {0, 0, 0};
    bool d[3] = {false, false, false};
    for (int i = 0; i < 2; ++i) s.update(counts, false, (uint32_t)i * 5u, d);
    TEST_ASSERT_EQUAL_UINT16(0, s.all_faults());  // two failed reads are tolerated
    s.update(counts, false, 10, d);
    TEST_ASSERT_TRUE((s.all_faults() & TG_FAULT_SENSOR_I2C) != 0);
    s.clear_faults();
    feed(s, counts_for(4, 200.0f), counts_for(2, 180.0f), counts_for(8, 290.0f), 20, 3);
    TEST_ASSERT_EQUAL_UINT16(0, s.all_faults());
    TEST_ASSERT_FLOAT_WITHIN(1.0f, 180.0f, s.length_mm(1));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_capacitance_from_counts_matches_robot_constant);
    RUN_TEST(test_length_round_trip_every_tendon_within_quantisation);
    RUN_TEST(test_linear_model_inverse);
    RUN_TEST(test_median_rejects_single_spike);
    RUN_TEST(test_out_of_range_is_a_sensor_fault);
    RUN_TEST(test_sudden_jump_is_a_sensor_fault);
    RUN_TEST(test_late_tick_during_a_fast_move_is_not_a_jump);
    RUN_TEST(test_jump_faster_than_any_tendon_across_a_gap_is_a_fault);
    RUN_TEST(test_stuck_reading_while_driven_is_a_fault);
    RUN_TEST(test_bus_failure_is_an_i2c_fault_and_clears);
    return UNITY_END();
}
