// Failsafes (firmware/core/failsafe.h, strut.h) on a strut on the built-in plant: motors brake and
// the driver goes to standby within 250 ms of the last valid heartbeat (simulated time); tendon
// lengths stay inside the hard limits under hostile SET_TARGETS; winding in against a jammed winch
// is detected as a stall and stops that motor (paying out against one is the slack rule's,
// test_core_slack); a sensor fault stops the affected motor; every stop is reported.
#include <math.h>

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
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_heartbeat_loss_stops_motors_within_250ms(void)
{
    One o;
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, o.rig.strut.state());
    o.targets(1200, 2300);  // a long move: both motors at full command
    o.base.run_ms(200);
    TEST_ASSERT_TRUE(fabsf(o.rig.motors.command(0)) > 0.5f);
    TEST_ASSERT_FALSE(o.rig.motors.in_standby());
    // the base station goes silent right after a heartbeat
    o.base.heartbeat();
    o.base.hb_period_ms = 0;
    uint32_t t_last_hb = o.rig.local_ms();
    uint32_t t_brake = 0, t_standby = 0;
    for (int ms = 0; ms < 600; ++ms) {
        o.base.run_ms(1);
        uint32_t age = o.rig.local_ms() - t_last_hb;
        if (!t_brake && o.rig.motors.command(0) == 0.0f && o.rig.motors.command(1) == 0.0f) t_brake = age;
        if (!t_standby && o.rig.motors.in_standby()) t_standby = age;
    }
    TEST_ASSERT_TRUE_MESSAGE(t_brake > 0 && t_brake <= 250, "motors not braked within 250 ms");
    TEST_ASSERT_TRUE_MESSAGE(t_standby > 0 && t_standby <= 250, "driver not in standby within 250 ms");
    TEST_ASSERT_TRUE(t_brake >= 150);  // and not before the timeout (200 ms by default)
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, o.rig.strut.state());
    int fi = o.base.last(TG_MSG_FAULT);
    TEST_ASSERT_TRUE(fi >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_HEARTBEAT_LOST_BIT, o.base.frame(fi).msg.fault.cause);
    // the tendons stop moving
    float l0 = o.rig.plant.model().length_mm(0);
    o.base.run_ms(500);
    TEST_ASSERT_FLOAT_WITHIN(0.5f, l0, o.rig.plant.model().length_mm(0));
    // heartbeats return: the strut stays disarmed until an explicit ARM
    o.base.hb_period_ms = 100;
    o.base.run_ms(300);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, o.rig.strut.state());
}

void test_arm_refused_without_heartbeat(void)
{
    SilRig rig{0, kKey};
    rig.calibrate();
    SilRig *rigs[1] = {&rig};
    BaseSim base{kKey, rigs, 1};
    base.hb_period_ms = 0;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ARM);
    base.send(&f, TG_NODE_STRUT0);
    base.run_ms(30);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, rig.strut.state());
    int ni = base.last(TG_MSG_NACK);
    TEST_ASSERT_TRUE(ni >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_NOT_ARMED, base.frame(ni).msg.nack.error);
}

void test_hard_limits_hold_under_hostile_targets(void)
{
    One o;
    const Config &c = o.rig.strut.config();
    const uint16_t hostile[][2] = {{0, 65534}, {65534, 0}, {1, 3000}, {2500, 999}, {0, 0}, {65534, 65534}};
    float lo = 1e9f, hi = 0.0f;
    for (const auto &h : hostile) {
        o.targets(h[0], h[1]);
        for (int t = 0; t < 3000; t += 10) {
            o.base.run_ms(10);
            for (int m = 0; m < 2; ++m) {
                float l = o.rig.plant.model().length_mm((uint8_t)m);
                if (l < lo) lo = l;
                if (l > hi) hi = l;
            }
        }
        TEST_ASSERT_TRUE(o.rig.strut.state() == TG_STATE_HOLDING);
        TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_LIMIT_CLAMPED) != 0);
    }
    // within the configured limits, allowing the 1 mm sensor quantisation and the deadband
    TEST_ASSERT_TRUE_MESSAGE(lo >= c.len_min_mm[0] - 3.0f, "tendon below LEN_MIN_MM");
    TEST_ASSERT_TRUE_MESSAGE(hi <= c.len_max_mm[0] + 3.0f, "tendon above LEN_MAX_MM");
    // and it did go to the limits (so the test can fail)
    TEST_ASSERT_TRUE(lo <= c.len_min_mm[0] + 3.0f);
    TEST_ASSERT_TRUE(hi >= c.len_max_mm[0] - 3.0f);
    // an in-range target clears the flag
    o.targets(1800, 1900);
    o.base.run_ms(50);
    TEST_ASSERT_EQUAL_UINT16(0, o.rig.strut.faults() & TG_FAULT_LIMIT_CLAMPED);
}

void test_stall_stops_that_motor_and_reports(void)
{
    One o;
    o.rig.plant.model().jam(1, true);
    o.targets(1800, 1200);  // motor 1 cannot wind in (200 -> 120 mm)
    o.base.run_ms(1500);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_MOTOR_STALL_1) != 0);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, o.rig.motors.command(1));
    int fi = o.base.last(TG_MSG_FAULT);
    TEST_ASSERT_TRUE(fi >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_MOTOR_STALL_1_BIT, o.base.frame(fi).msg.fault.cause);
    TEST_ASSERT_EQUAL_UINT8(wiring_for(1)->motor_tendon[1], o.base.frame(fi).msg.fault.tendon);
    // motor 0 keeps servoing to its target
    o.base.run_ms(1000);
    TEST_ASSERT_FLOAT_WITHIN(4.0f, 180.0f, o.rig.plant.model().length_mm(0));
    // SET_TARGETS is refused while the fault stands; ARM clears it
    o.base.clear();
    o.targets(1900, 1900);
    o.base.run_ms(20);
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_FAULT_ACTIVE, o.base.frame(o.base.last(TG_MSG_NACK)).msg.nack.error);
    o.rig.plant.model().jam(1, false);
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ARM);
    o.base.send(&f, TG_NODE_STRUT1);
    o.base.run_ms(20);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, o.rig.strut.state());
}

void test_sensor_fault_stops_the_affected_motor(void)
{
    One o;
    o.targets(1700, 2200);
    o.base.run_ms(300);
    const StrutWiring *w = wiring_for(1);
    o.rig.plant.model().force_counts(w->motor_sensor[0], 1023);  // motor 0's electrode rails
    o.base.run_ms(100);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_SENSOR_RANGE) != 0);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, o.rig.motors.command(0));
    int fi = o.base.last(TG_MSG_FAULT);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_SENSOR_RANGE_BIT, o.base.frame(fi).msg.fault.cause);
    TEST_ASSERT_EQUAL_UINT8(w->motor_tendon[0], o.base.frame(fi).msg.fault.tendon);
    // motor 1 continues to its target
    o.base.run_ms(2000);
    TEST_ASSERT_FLOAT_WITHIN(4.0f, 220.0f, o.rig.plant.model().length_mm(1));
}

void test_i2c_failure_stops_both_motors(void)
{
    One o;
    o.targets(1500, 2300);
    o.base.run_ms(100);
    o.rig.strain.fail_reads(true);
    o.base.run_ms(50);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_FAULT, o.rig.strut.state());
    TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_SENSOR_I2C) != 0);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, o.rig.motors.command(0));
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0f, o.rig.motors.command(1));
}

void test_link_down_disarms(void)
{
    One o;
    o.targets(1500, 2300);
    o.base.run_ms(100);
    o.rig.net.set_up(false);  // WiFi lost
    o.base.run_ms(5);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, o.rig.strut.state());
    TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_LINK_DOWN) != 0);
    o.base.run_ms(50);
    TEST_ASSERT_TRUE(o.rig.motors.in_standby());
}

void test_boot_comes_up_disarmed_in_standby(void)
{
    SilRig rig{2, kKey};
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, rig.strut.state());
    TEST_ASSERT_TRUE(rig.motors.in_standby());
    // not calibrated yet: CONFIG_INVALID is reported and ARM is refused
    TEST_ASSERT_TRUE((rig.strut.faults() & TG_FAULT_CONFIG_INVALID) != 0);
    SilRig *rigs[1] = {&rig};
    BaseSim base{kKey, rigs, 1};
    base.link_and_arm(TG_NODE_STRUT2);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, rig.strut.state());
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_FAULT_ACTIVE, base.frame(base.last(TG_MSG_NACK)).msg.nack.error);
}

// A late tick (the SIL host descheduled the strut for 700 ms while the motor ran) hands the detector
// a length that is still the one from before the gap: that alone is not a stall. A real jam, at
// 100 Hz, is still one within stall_ms plus two ticks. A stall is judged while winding in only
// (negative command): paying out against a jam is the slack rule's (tests/firmware/test_core_slack).
void test_stall_detector_needs_fresh_samples_after_a_late_tick(void)
{
    StallDetector d;
    d.configure(600, 0.7f);
    TEST_ASSERT_FALSE(d.update(-0.7f, 180.0f, 1000));
    TEST_ASSERT_FALSE(d.update(-0.7f, 179.5f, 1010));
    TEST_ASSERT_FALSE(d.update(-0.7f, 179.5f, 1710));  // late tick, stale length
    TEST_ASSERT_FALSE(d.update(-0.7f, 179.0f, 1720));  // the median still lags
    TEST_ASSERT_FALSE(d.update(-0.7f, 150.0f, 1730));  // fresh: it had moved 30 mm
    // a jam from here on
    uint32_t t = 1730;
    bool stalled = false;
    while (!stalled && t < 3000) {
        t += 10;
        stalled = d.update(-0.7f, 150.0f, t);
    }
    TEST_ASSERT_TRUE(stalled);
    TEST_ASSERT_UINT32_WITHIN(10, 1730 + 600 + 20, t);
    // below full command nothing is judged, and the count starts again
    TEST_ASSERT_FALSE(d.update(-0.2f, 150.0f, t + 10));
    TEST_ASSERT_FALSE(d.update(-0.7f, 150.0f, t + 20));
    // paying out at full command without motion is never a stall, however long
    d.reset();
    for (uint32_t k = 0; k < 300; ++k) TEST_ASSERT_FALSE(d.update(0.7f, 150.0f, 5000 + 10 * k));
}

// The heartbeat is judged at the last read of the receive queue: a strut that was stalled itself
// (a descheduled SIL process, a long blocking call) reads the heartbeats that queued meanwhile before
// it can fault; a base station that is really gone is caught at the next receive pass.
void test_heartbeat_is_judged_when_the_receive_queue_was_last_read(void)
{
    HeartbeatWatch w;
    w.configure(200);
    TEST_ASSERT_TRUE(w.expired(0));  // none seen yet
    w.feed(1000);
    w.drained(1005);
    TEST_ASSERT_FALSE(w.expired(1450));  // stalled 445 ms after reading the queue: not judged yet
    w.feed(1450);                        // the pass after the stall reads a queued heartbeat first
    w.drained(1451);
    TEST_ASSERT_FALSE(w.expired(1452));
    w.drained(1651);                     // a pass 201 ms after it, and still none: lost
    TEST_ASSERT_TRUE(w.expired(1652));
    TEST_ASSERT_EQUAL_UINT32(202, w.age_ms(1652));
}

// Regression (issue 20, "spurious HELLOs"): an armed strut that receives heartbeats sent HELLO every
// 1.0-1.5 s. poll() read now_ms at the start of the pass, the heartbeat was stamped with a later
// reading, and the unsigned age (stale now - newer stamp) wrapped past the 3 s HELLO silence. On a
// stepped clock that only moves between passes it never showed; here the clock moves with every
// read, as a real one does.
void test_no_hello_while_heartbeats_arrive_on_a_moving_clock(void)
{
    One o;
    o.rig.clock.set_read_step_us(40);
    o.base.hb_period_ms = 20;
    o.base.run_ms(200);
    o.base.clear();
    o.base.run_ms(5000);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, o.rig.strut.state());
    TEST_ASSERT_EQUAL_INT_MESSAGE(0, o.base.count_type(TG_MSG_HELLO), "HELLO sent while heartbeats arrive");
    // and HELLO does resume once the heartbeats stop for longer than the silence (3 s)
    o.base.hb_period_ms = 0;
    o.base.run_ms(4500);
    TEST_ASSERT_TRUE(o.base.count_type(TG_MSG_HELLO) >= 1);
}

// HEALTH (issue 20 item 6): every receive error is counted per codec error code, and oversized
// datagrams (dropped before decoding) are counted too; the strut reports them once a second.
void test_health_reports_every_receive_error_and_oversized_datagrams(void)
{
    One o;
    uint8_t big[Datagram::kMaxDatagram + 44] = {};
    o.base.send_raw(0, big, sizeof big);  // oversized
    uint8_t junk[40];
    for (int i = 0; i < 40; ++i) junk[i] = (uint8_t)(i * 7 + 1);
    o.base.send_raw(0, junk, sizeof junk);  // not a frame: BAD_MAGIC
    o.base.send_raw(0, junk, 5);            // shorter than a header: TRUNCATED
    o.base.clear();
    o.base.run_ms(1100);
    int hi = o.base.last(TG_MSG_HEALTH);
    TEST_ASSERT_TRUE_MESSAGE(hi >= 0, "no HEALTH within 1.1 s");
    const tg_msg_health_t &h = o.base.frame(hi).msg.health;
    TEST_ASSERT_EQUAL_UINT16(1, h.rx_oversized);
    TEST_ASSERT_EQUAL_UINT16(1, h.rx_errors[TG_ERR_BAD_MAGIC]);
    TEST_ASSERT_EQUAL_UINT16(1, h.rx_errors[TG_ERR_TRUNCATED]);
    TEST_ASSERT_EQUAL_UINT16(0, h.rx_errors[TG_ERR_BAD_MAC]);
    TEST_ASSERT_TRUE(h.rx_ok > 10);  // the heartbeats
    TEST_ASSERT_TRUE(h.heartbeat_max_gap_ms >= 99 && h.heartbeat_max_gap_ms <= 101);  // every 100 ms here
}

// Issue 20 item 4: the heartbeat stop does not wait for a control tick. With ticks 20 ms apart (a
// strut whose ticks run late, LOOP_OVERRUN on a loaded host, or LOOP_HZ 50) the brake still comes
// within a pass of the timeout, whatever the tick phase, and standby 30 ms after it.
void test_heartbeat_stop_is_independent_of_the_control_tick(void)
{
    uint32_t worst_brake = 0, worst_standby = 0;
    for (uint32_t phase = 0; phase < 20; phase += 3) {
        One o;
        Config c = o.rig.strut.config();
        TEST_ASSERT_EQUAL(kConfigOk, config_set(c, TG_PARAM_LOOP_HZ, 0, 50.0f));
        TEST_ASSERT_TRUE(o.rig.strut.apply_config(c));
        o.targets(1200, 2300);
        o.base.run_ms(200 + phase);
        TEST_ASSERT_TRUE(fabsf(o.rig.motors.command(0)) > 0.5f);
        o.base.heartbeat();
        o.base.hb_period_ms = 0;
        uint32_t t_last_hb = o.rig.local_ms();
        uint32_t t_brake = 0, t_standby = 0;
        for (int ms = 0; ms < 400 && !t_standby; ++ms) {
            o.base.run_ms(1);
            uint32_t age = o.rig.local_ms() - t_last_hb;
            if (!t_brake && o.rig.motors.command(0) == 0.0f && o.rig.motors.command(1) == 0.0f) t_brake = age;
            if (!t_standby && o.rig.motors.in_standby()) t_standby = age;
        }
        if (t_brake > worst_brake) worst_brake = t_brake;
        if (t_standby > worst_standby) worst_standby = t_standby;
    }
    TEST_ASSERT_TRUE_MESSAGE(worst_brake >= 200 && worst_brake <= 202, "brake waited for a tick");
    TEST_ASSERT_TRUE_MESSAGE(worst_standby <= 233, "standby waited for a tick");
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_heartbeat_loss_stops_motors_within_250ms);
    RUN_TEST(test_heartbeat_stop_is_independent_of_the_control_tick);
    RUN_TEST(test_heartbeat_is_judged_when_the_receive_queue_was_last_read);
    RUN_TEST(test_no_hello_while_heartbeats_arrive_on_a_moving_clock);
    RUN_TEST(test_health_reports_every_receive_error_and_oversized_datagrams);
    RUN_TEST(test_arm_refused_without_heartbeat);
    RUN_TEST(test_hard_limits_hold_under_hostile_targets);
    RUN_TEST(test_stall_stops_that_motor_and_reports);
    RUN_TEST(test_stall_detector_needs_fresh_samples_after_a_late_tick);
    RUN_TEST(test_sensor_fault_stops_the_affected_motor);
    RUN_TEST(test_i2c_failure_stops_both_motors);
    RUN_TEST(test_link_down_disarms);
    RUN_TEST(test_boot_comes_up_disarmed_in_standby);
    return UNITY_END();
}
