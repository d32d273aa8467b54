// Low battery (firmware/core/battery.h) on a strut on the built-in plant: the pack voltage is in
// TELEMETRY (battery_dv); a pack below 6.6 V (filtered) for 1 s brakes both motors, sends FAULT
// BATTERY_LOW and leaves the strut in FAULT; a short dip under motor load does not; ARM is refused
// until the pack is above 7.0 V again (hysteresis).
#include <math.h>

#include "battery.h"
#include "one_strut_fixture.h"
#include "sil_rig.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {0x42, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

struct One : OneStrut {
    One() : OneStrut(kKey) {}
};

void arm(One &o)
{
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ARM);
    o.base.send(&f, TG_NODE_STRUT1);
    o.base.run_ms(30);
}
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_pack_voltage_is_in_telemetry(void)
{
    One o;
    o.base.run_ms(200);
    TEST_ASSERT_EQUAL_UINT(0, o.base.last_telemetry[TG_NODE_STRUT1].battery_dv);  // not measured yet
    o.rig.battery.set_volts(7.83f);
    o.base.run_ms(300);
    TEST_ASSERT_EQUAL_UINT(78, o.base.last_telemetry[TG_NODE_STRUT1].battery_dv);
    TEST_ASSERT_EQUAL_UINT(0, o.base.last_telemetry[TG_NODE_STRUT1].fault_flags & TG_FAULT_BATTERY_LOW);
}

void test_low_pack_brakes_and_faults(void)
{
    One o;
    o.rig.battery.set_volts(7.8f);
    o.base.run_ms(300);
    o.rig.battery.set_volts(6.2f);
    uint32_t t0 = o.rig.local_ms(), t_fault = 0;
    bool driven_before = false;
    for (int ms = 0; ms < 3000 && !t_fault; ++ms) {
        if (ms % 600 == 0) o.targets(ms % 1200 == 0 ? 1000 : 2400, 2000);  // keep motor 0 moving
        o.base.run_ms(1);
        if (o.base.last(TG_MSG_FAULT) >= 0) t_fault = o.rig.local_ms() - t0;
        else driven_before = fabsf(o.rig.motors.command(0)) > 0.1f;
    }
    TEST_ASSERT_TRUE_MESSAGE(t_fault > 0, "no FAULT on a 6.2 V pack");
    TEST_ASSERT_TRUE_MESSAGE(driven_before, "motor 0 was not driven when the pack fell (test setup)");
    TEST_ASSERT_TRUE_MESSAGE(t_fault >= BatteryMonitor::kHoldMs, "faulted before the 1 s hold");
    TEST_ASSERT_TRUE_MESSAGE(t_fault <= 2500, "faulted more than 2.5 s after the pack fell");
    TEST_ASSERT_EQUAL_FLOAT(0.0f, o.rig.motors.command(0));
    TEST_ASSERT_EQUAL_FLOAT(0.0f, o.rig.motors.command(1));
    o.targets(1000, 2400);  // a FAULT strut does not move again
    o.base.run_ms(100);
    TEST_ASSERT_EQUAL_FLOAT(0.0f, o.rig.motors.command(0));
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    int fi = o.base.last(TG_MSG_FAULT);
    TEST_ASSERT_TRUE(fi >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_BATTERY_LOW_BIT, o.base.frame(fi).msg.fault.cause);
    o.base.run_ms(200);
    TEST_ASSERT_TRUE(o.rig.motors.in_standby());
    TEST_ASSERT_TRUE(o.base.last_telemetry[TG_NODE_STRUT1].fault_flags & TG_FAULT_BATTERY_LOW);
    TEST_ASSERT_UINT_WITHIN(3, 62, o.base.last_telemetry[TG_NODE_STRUT1].battery_dv);
}

void test_short_dip_under_load_is_no_fault(void)
{
    One o;
    o.rig.battery.set_volts(7.8f);
    o.base.run_ms(500);
    o.rig.battery.set_volts(6.0f);  // 300 ms of motor-current sag
    o.base.run_ms(300);
    o.rig.battery.set_volts(7.6f);
    o.base.run_ms(1500);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, o.rig.strut.state());
    TEST_ASSERT_EQUAL_INT(-1, o.base.last(TG_MSG_FAULT));
}

void test_arm_is_refused_until_the_pack_recovers_past_hysteresis(void)
{
    One o;
    o.rig.battery.set_volts(6.3f);
    o.base.run_ms(2500);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    o.rig.battery.set_volts(6.8f);  // above the trip level, below the release level
    o.base.run_ms(3000);
    o.base.clear();
    arm(o);
    int ni = o.base.last(TG_MSG_NACK);
    TEST_ASSERT_TRUE_MESSAGE(ni >= 0, "ARM accepted at 6.8 V, inside the hysteresis band");
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_FAULT_ACTIVE, o.base.frame(ni).msg.nack.error);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    o.rig.battery.set_volts(7.4f);
    o.base.run_ms(3000);
    arm(o);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, o.rig.strut.state());
    TEST_ASSERT_EQUAL_UINT(0, o.base.last_telemetry[TG_NODE_STRUT1].fault_flags & TG_FAULT_BATTERY_LOW);
}

void test_monitor_filters_samples_and_holds(void)
{
    struct Fixed : BatterySense {
        float v = 0.0f;
        bool ok = true;
        bool hook_read(float *out) override
        {
            *out = v;
            return ok;
        }
    } s;
    BatteryMonitor m;
    m.update(nullptr, 0);
    TEST_ASSERT_FALSE(m.measured());
    s.v = 8.0f;
    m.update(&s, 0);
    TEST_ASSERT_EQUAL_UINT(80, m.decivolts());
    s.ok = false;  // a lost reading: not measured, and no trip
    m.update(&s, 100);
    TEST_ASSERT_FALSE(m.measured());
    TEST_ASSERT_FALSE(m.low());
    s.ok = true;
    s.v = NAN;  // not a reading either (hal_battery range check)
    m.update(&s, 200);
    TEST_ASSERT_FALSE(m.measured());
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_pack_voltage_is_in_telemetry);
    RUN_TEST(test_low_pack_brakes_and_faults);
    RUN_TEST(test_short_dip_under_load_is_no_fault);
    RUN_TEST(test_arm_is_refused_until_the_pack_recovers_past_hysteresis);
    RUN_TEST(test_monitor_filters_samples_and_holds);
    return UNITY_END();
}
