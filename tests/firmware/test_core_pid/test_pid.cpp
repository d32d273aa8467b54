// Tendon controller on the built-in plant model (firmware/core/pid.h, plant_model.h):
// step response settles within tolerance without overshooting by more than 5 mm, anti-windup after
// a long saturation, derivative on measurement (no kick on a target step), deadband and stiction.
#include <math.h>

#include "config.h"
#include "pid.h"
#include "plant_model.h"
#include "sil_rig.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16,
                          17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};

PidSettings default_settings()
{
    Config c;
    config_defaults(c);
    return PidSettings{c.kp[0], c.ki[0], c.kd[0], c.max_pwm[0], c.min_pwm[0], c.deadband_mm[0], 0.02f};
}

struct Response {
    float overshoot_mm;   // beyond the target, in the direction of travel
    float settle_s;       // last time |error| > tol
    float final_err_mm;
};

// Closed loop of one tendon on the plant at 200 Hz, measured exactly (no sensor in the loop).
Response step_response(float from_mm, float to_mm, float tol_mm, float seconds, PlantModel *plant_out = nullptr)
{
    PlantSettings ps;
    PlantModel plant;
    plant.configure(ps);
    plant.reset(from_mm, from_mm);
    TendonPid pid;
    const float dt = 0.005f;
    pid.configure(default_settings(), dt);
    pid.reset(from_mm);
    Response r{0.0f, 0.0f, 0.0f};
    float dir = to_mm > from_mm ? 1.0f : -1.0f;
    int n = (int)(seconds / dt);
    for (int i = 0; i < n; ++i) {
        float u = pid.update(to_mm, plant.length_mm(0));
        float cmd[2] = {u, 0.0f};
        for (int k = 0; k < 5; ++k) plant.step(cmd, false, dt / 5.0f);
        float e = plant.length_mm(0) - to_mm;
        if (dir * e > r.overshoot_mm) r.overshoot_mm = dir * e;
        if (fabsf(e) > tol_mm) r.settle_s = (float)(i + 1) * dt;
    }
    r.final_err_mm = plant.length_mm(0) - to_mm;
    if (plant_out) *plant_out = plant;
    return r;
}
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_step_up_100mm_settles_without_overshoot(void)
{
    Response r = step_response(120.0f, 220.0f, 3.0f, 5.0f);
    TEST_ASSERT_LESS_OR_EQUAL_MESSAGE(5, (int)ceilf(r.overshoot_mm), "overshoot above 5 mm");
    // 100 mm at the 70 % PWM limit (56 mm/s) takes about 1.8 s; allow the approach
    TEST_ASSERT_TRUE_MESSAGE(r.settle_s < 3.0f, "did not settle within 3 s");
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 0.0f, r.final_err_mm);
}

void test_step_down_settles_without_overshoot(void)
{
    Response r = step_response(230.0f, 140.0f, 3.0f, 5.0f);
    TEST_ASSERT_TRUE_MESSAGE(r.overshoot_mm <= 5.0f, "overshoot above 5 mm");
    TEST_ASSERT_TRUE(r.settle_s < 3.0f);
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 0.0f, r.final_err_mm);
}

void test_small_step_settles(void)
{
    Response r = step_response(200.0f, 206.0f, 2.0f, 2.0f);
    TEST_ASSERT_TRUE(r.overshoot_mm <= 5.0f);
    TEST_ASSERT_TRUE(r.settle_s < 1.0f);
}

void test_anti_windup_after_long_saturation(void)
{
    // A jammed winch holds the tendon at 150 mm for 5 s with the target at 220 mm: the output
    // saturates. The integral must stay clamped, so once the jam clears the tendon does not
    // overshoot by more than 5 mm.
    PlantSettings ps;
    PlantModel plant;
    plant.configure(ps);
    plant.reset(150.0f, 150.0f);
    TendonPid pid;
    PidSettings s = default_settings();
    s.ki = 0.2f;  // a large integral gain makes windup visible
    const float dt = 0.005f;
    pid.configure(s, dt);
    pid.reset(150.0f);
    plant.jam(0, true);
    for (int i = 0; i < 1000; ++i) {
        float u = pid.update(220.0f, plant.length_mm(0));
        float cmd[2] = {u, 0.0f};
        plant.step(cmd, false, dt);
        TEST_ASSERT_TRUE(pid.integral() <= s.max_pwm + 1e-6f);
    }
    TEST_ASSERT_TRUE(pid.saturated());
    // conditional integration: saturated towards the error, so the integral did not grow at all
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, pid.integral());
    plant.jam(0, false);
    float over = 0.0f;
    for (int i = 0; i < 1200; ++i) {
        float u = pid.update(220.0f, plant.length_mm(0));
        float cmd[2] = {u, 0.0f};
        plant.step(cmd, false, dt);
        if (plant.length_mm(0) - 220.0f > over) over = plant.length_mm(0) - 220.0f;
    }
    TEST_ASSERT_TRUE_MESSAGE(over <= 5.0f, "overshoot after saturation above 5 mm");
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 220.0f, plant.length_mm(0));
}

void test_derivative_on_measurement_no_kick(void)
{
    TendonPid pid;
    PidSettings s = default_settings();
    s.kd = 0.05f;
    s.max_pwm = 1.0f;
    pid.configure(s, 0.005f);
    pid.reset(200.0f);
    // a 5 mm target step with the measurement still: the output is kp*e + ki*e*dt, no d-term spike
    float u = pid.update(205.0f, 200.0f);
    TEST_ASSERT_FLOAT_WITHIN(1e-4f, s.kp * 5.0f + s.ki * 5.0f * 0.005f, u);
    // a measurement move produces a derivative term of the opposite sign
    float u2 = pid.update(205.0f, 200.5f);
    TEST_ASSERT_TRUE(u2 < s.kp * 4.5f + pid.integral());
}

void test_deadband_and_minimum_pwm(void)
{
    TendonPid pid;
    PidSettings s = default_settings();
    s.kp = 0.01f;  // small enough that just outside the deadband kp*e is below min_pwm
    pid.configure(s, 0.005f);
    pid.reset(200.0f);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, pid.update(200.0f + s.deadband_mm * 0.9f, 200.0f));
    // just outside the deadband the output is raised to the stiction floor
    float u = pid.update(200.0f - s.deadband_mm * 1.1f, 200.0f);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, -s.min_pwm, u);
    // never beyond the output limit
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, s.max_pwm, pid.update(400.0f, 100.0f));
}

void test_strut_set_targets_settles_through_sensors(void)
{
    // The whole strut (sensing with 10-bit counts, filter, PID, direction, plant) on the built-in
    // plant: SET_TARGETS 150 / 230 mm from 200 / 200 mm.
    SilRig rig(0, kKey, 200.0f, 200.0f);
    rig.calibrate();
    SilRig *rigs[] = {&rig};
    BaseSim base(kKey, rigs, 1);
    base.link_and_arm(TG_NODE_STRUT0);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, rig.strut.state());
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_SET_TARGETS);
    for (int i = 0; i < 6; ++i) f.msg.set_targets.targets_dmm[i] = 0xFFFF;
    const StrutWiring *w = wiring_for(0);
    f.msg.set_targets.targets_dmm[w->motor_tendon[0]] = 1500;
    f.msg.set_targets.targets_dmm[w->motor_tendon[1]] = 2300;
    base.send(&f, TG_NODE_STRUT0);
    float max0 = 0.0f, min0 = 1e9f, max1 = 0.0f;
    for (int t = 0; t < 3000; t += 10) {
        base.run_ms(10);
        float l0 = rig.plant.model().length_mm(0), l1 = rig.plant.model().length_mm(1);
        if (l0 < min0) min0 = l0;
        if (l0 > max0) max0 = l0;
        if (l1 > max1) max1 = l1;
    }
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, rig.strut.state());
    TEST_ASSERT_FLOAT_WITHIN(4.0f, 150.0f, rig.plant.model().length_mm(0));
    TEST_ASSERT_FLOAT_WITHIN(4.0f, 230.0f, rig.plant.model().length_mm(1));
    TEST_ASSERT_TRUE_MESSAGE(min0 >= 145.0f, "motor 0 overshoot above 5 mm");
    TEST_ASSERT_TRUE_MESSAGE(max1 <= 235.0f, "motor 1 overshoot above 5 mm");
    TEST_ASSERT_TRUE(max0 <= 200.5f);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_step_up_100mm_settles_without_overshoot);
    RUN_TEST(test_step_down_settles_without_overshoot);
    RUN_TEST(test_small_step_settles);
    RUN_TEST(test_anti_windup_after_long_saturation);
    RUN_TEST(test_derivative_on_measurement_no_kick);
    RUN_TEST(test_deadband_and_minimum_pwm);
    RUN_TEST(test_strut_set_targets_settles_through_sensors);
    return UNITY_END();
}
