// The slack rule (firmware/core/failsafe.h TendonGuard, protocol/SPEC.md section 6 "Slack tendons"):
// a tendon paid out at full command whose length stops growing is slack-held after kSlackMs
// (300 ms) plus the stall detector's confirm samples: braked, no fault, arrived for STEP_REACHED;
// a new target or a length stretched past target + tolerance releases it; winding in against a
// jam is still MOTOR_STALL after STALL_MS (600 ms); a tendon that lengthens (even slowly) or a
// late tick is never judged slack. The guard alone at 200 Hz, then a strut on the built-in plant
// (jammed winch: robot_3bar.json's 220 rpm / 3.5 mm winch, 80.6 mm/s unjammed).
#include <stdlib.h>
#include <string.h>

#include "one_strut_fixture.h"
#include "sil_rig.h"
#include "text.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {0x51, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
constexpr float kMaxPwm = 0.7f;  // config default MAX_PWM
constexpr uint32_t kTickMs = 5;  // 200 Hz (LOOP_HZ default)

// Runs the guard on a constant command and length from t0 every kTickMs; returns the first time
// it reported `want` (0 when it never did within span_ms).
uint32_t first_state(TendonGuard &g, TendonGuard::State want, float u, float len, float target, uint32_t t0,
                     uint32_t span_ms)
{
    for (uint32_t t = t0; t <= t0 + span_ms; t += kTickMs) {
        float out = 1.0f;
        if (g.update(u, len, target, 3.0f, t, &out) == want) return t;
    }
    return 0;
}

struct One : OneStrut {
    One() : OneStrut(kKey) {}
    // Runs until motor m's slack-held flag equals `held` (1 ms steps); ms it took, -1 if not in span.
    int run_until_held(uint8_t m, bool held, int span_ms)
    {
        for (int ms = 1; ms <= span_ms; ++ms) {
            base.run_ms(1);
            if (rig.strut.slack_held(m) == held) return ms;
        }
        return -1;
    }
    int count_logs(uint16_t code) const
    {
        int n = 0;
        for (int i = 0; i < base.count(); ++i) {
            const tg_frame_t &g = base.frame(i);
            if (g.header.type == TG_MSG_LOG && g.msg.log.code == code) ++n;
        }
        return n;
    }
    float length(uint8_t m) { return rig.plant.model().length_mm(m); }
    // Loads a two-step primitive (targets in 0.1 mm per step and motor; 3 mm tolerance, 5 s timeout).
    void load_two_steps(uint8_t primitive_id, const uint16_t (&tgt)[2][2])
    {
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_LOAD_PRIMITIVE);
        f.msg.load_primitive.primitive_id = primitive_id;
        f.msg.load_primitive.steps_count = 2;
        for (int k = 0; k < 2; ++k) {
            f.msg.load_primitive.steps[k].target_dmm[0] = tgt[k][0];
            f.msg.load_primitive.steps[k].target_dmm[1] = tgt[k][1];
            f.msg.load_primitive.steps[k].tolerance_dmm = 30;
            f.msg.load_primitive.steps[k].timeout_ms = 5000;
        }
        base.send(&f, TG_NODE_STRUT1);
        base.run_ms(20);
    }
    // EXECUTE of a loaded primitive, starting 50 ms from now on the base clock.
    void execute(uint8_t primitive_id, uint32_t exec_id)
    {
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_EXECUTE);
        f.msg.execute.primitive_id = primitive_id;
        f.msg.execute.exec_id = exec_id;
        f.msg.execute.start_time_ms = base.base_ms + 50;
        base.send(&f, TG_NODE_ALL_STRUTS);
    }
};
}  // namespace

void setUp(void) {}
void tearDown(void) {}

// ---------------------------------------------------------------------------- the guard alone

void test_guard_holds_a_still_tendon_paid_out_at_full_after_300ms_and_3_samples(void)
{
    TendonGuard g;
    g.configure(600, kMaxPwm);
    // full command (0.9 * 0.7 = 0.63 and above) paying out, length still: held at anchor + 300 ms
    // on the third sample past 300 ms (1300, 1305, 1310), the output 0 from then on
    uint32_t t = first_state(g, TendonGuard::kSlack, 0.65f, 150.0f, 200.0f, 1000, 2000);
    TEST_ASSERT_EQUAL_UINT32(1000 + SlackDetector::kSlackMs + 2 * kTickMs, t);
    TEST_ASSERT_TRUE(g.newly_held());
    TEST_ASSERT_TRUE(g.held());
    float out = 1.0f;
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kSlack, g.update(0.7f, 150.0f, 200.0f, 3.0f, t + 5, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, out);
    TEST_ASSERT_FALSE(g.newly_held());
    // held for good while nothing changes, never a stall (STALL_MS 600 ms is long past)
    TEST_ASSERT_EQUAL_UINT32(0, first_state(g, TendonGuard::kStall, 0.7f, 150.0f, 200.0f, t + 10, 5000));
    TEST_ASSERT_EQUAL_UINT32(0, first_state(g, TendonGuard::kRun, 0.7f, 150.0f, 200.0f, t + 10, 5000));
    // below full command nothing is judged: a fresh guard at 0.6 never holds
    TendonGuard h;
    h.configure(600, kMaxPwm);
    TEST_ASSERT_EQUAL_UINT32(0, first_state(h, TendonGuard::kSlack, 0.6f, 150.0f, 200.0f, 1000, 3000));
    // and one sample below full restarts the 300 ms
    TendonGuard k;
    k.configure(600, kMaxPwm);
    TEST_ASSERT_EQUAL_UINT32(0, first_state(k, TendonGuard::kSlack, 0.7f, 150.0f, 200.0f, 1000, 250));
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, k.update(0.2f, 150.0f, 200.0f, 3.0f, 1255, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.2f, out);  // the command passes through while running
    TEST_ASSERT_EQUAL_UINT32(1260 + 300 + 10, first_state(k, TendonGuard::kSlack, 0.7f, 150.0f, 200.0f, 1260, 1000));
}

void test_guard_never_holds_a_lengthening_tendon(void)
{
    // 45 mm/s (a loaded winch at full command) and 10 mm/s (2 mm in 200 ms, inside 300 ms)
    const float speeds[] = {45.0f, 10.0f};
    for (float v : speeds) {
        TendonGuard g;
        g.configure(600, kMaxPwm);
        for (uint32_t t = 0; t <= 3000; t += kTickMs) {
            float len = 120.0f + v * 0.001f * (float)t;
            float out = 0.0f;
            TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, len, 240.0f, 3.0f, 1000 + t, &out));
            TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.7f, out);
        }
    }
}

// The same late-tick case as the stall detector's (test_core_failsafe): the length after a 700 ms
// gap is stale for two samples (median of three); only fresh samples may judge.
void test_guard_late_tick_is_not_a_false_slack(void)
{
    TendonGuard g;
    g.configure(600, kMaxPwm);
    float out = 0.0f;
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 150.0f, 220.0f, 3.0f, 1000, &out));
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 150.5f, 220.0f, 3.0f, 1010, &out));
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 150.5f, 220.0f, 3.0f, 1710, &out));  // stale
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 151.0f, 220.0f, 3.0f, 1720, &out));  // lags
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 180.0f, 220.0f, 3.0f, 1730, &out));  // fresh
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.7f, out);
    // a real slack from here on is still caught within 300 ms plus two ticks (100 Hz here)
    uint32_t t = 1730;
    TendonGuard::State s = TendonGuard::kRun;
    while (s == TendonGuard::kRun && t < 3000) {
        t += 10;
        s = g.update(0.7f, 180.0f, 220.0f, 3.0f, t, &out);
    }
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kSlack, s);
    TEST_ASSERT_UINT32_WITHIN(10, 1730 + 300 + 20, t);
}

void test_guard_releases_on_a_new_target_or_a_stretch_past_tolerance(void)
{
    TendonGuard g;
    g.configure(600, kMaxPwm);
    uint32_t t = first_state(g, TendonGuard::kSlack, 0.7f, 150.0f, 200.0f, 1000, 1000);
    TEST_ASSERT_TRUE(t > 0);
    float out = 1.0f;
    // shorter (more slack) or up to target + tol: still held
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kSlack, g.update(0.7f, 140.0f, 200.0f, 3.0f, t + 5, &out));
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kSlack, g.update(-0.7f, 203.0f, 200.0f, 3.0f, t + 10, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, out);
    // stretched past target + tol: the controller's wind-in command applies at once
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(-0.5f, 203.5f, 200.0f, 3.0f, t + 15, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, -0.5f, out);
    TEST_ASSERT_FALSE(g.held());
    // held again (fresh detectors: a full 300 ms from the first full-command sample), then a new
    // target releases it on that tick
    uint32_t t2 = first_state(g, TendonGuard::kSlack, 0.7f, 150.0f, 200.0f, t + 20, 1000);
    TEST_ASSERT_EQUAL_UINT32(t + 20 + 300 + 10, t2);
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(0.7f, 150.0f, 210.0f, 3.0f, t2 + 5, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.7f, out);
    TEST_ASSERT_FALSE(g.held());
}

void test_guard_winding_in_against_a_jam_stalls_after_600ms_and_latches(void)
{
    TendonGuard g;
    g.configure(600, kMaxPwm);
    uint32_t t = first_state(g, TendonGuard::kStall, -0.7f, 200.0f, 150.0f, 1000, 2000);
    TEST_ASSERT_EQUAL_UINT32(1000 + 600 + 2 * kTickMs, t);
    float out = 1.0f;
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kStall, g.update(0.0f, 200.0f, 180.0f, 3.0f, t + 5, &out));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, out);
    g.reset();
    TEST_ASSERT_EQUAL_UINT8(TendonGuard::kRun, g.update(-0.7f, 200.0f, 150.0f, 3.0f, t + 10, &out));
    // even with STALL_MS at its 100 ms minimum, paying out against a jam is slack, never a stall
    TendonGuard s;
    s.configure(100, kMaxPwm);
    TEST_ASSERT_EQUAL_UINT32(0, first_state(s, TendonGuard::kStall, 0.7f, 150.0f, 200.0f, 1000, 3000));
    TEST_ASSERT_TRUE(s.held());
}

// ------------------------------------------------------------------------ a strut on the plant

void test_strut_holds_a_jammed_payout_braked_without_fault(void)
{
    One o;
    o.rig.plant.model().jam(0, true);
    o.base.clear();
    o.targets(2300, 2000);  // motor 0 asked to pay out 30 mm: full command, the length does not grow
    int ms = o.run_until_held(0, true, 2000);
    // 300 ms + 3 samples, plus the PID's rise to full command and the frame's trip
    TEST_ASSERT_TRUE_MESSAGE(ms >= 300 && ms <= 400, "not slack-held 300-400 ms after the payout began");
    o.base.run_ms(2000);  // far past STALL_MS: under the old rule this was MOTOR_STALL at 600 ms
    TEST_ASSERT_TRUE(o.rig.strut.slack_held(0));
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, o.rig.strut.state());
    TEST_ASSERT_EQUAL_UINT16(0, o.rig.strut.faults() & (TG_FAULT_MOTOR_STALL_0 | TG_FAULT_MOTOR_STALL_1));
    TEST_ASSERT_EQUAL_INT(0, o.base.count_type(TG_MSG_FAULT));
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, o.rig.motors.command(0));  // braked
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, o.rig.strut.motor_command(0));
    TEST_ASSERT_FALSE(o.rig.strut.slack_held(1));
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 200.0f, o.length(1));  // the other motor holds its target
    // one LOG line, naming the tendon, its length and its target (the in-memory link is lossless)
    TEST_ASSERT_EQUAL_INT(1, o.count_logs(kLogSlack));
    const tg_frame_t &lg = o.base.frame(o.base.last(TG_MSG_LOG));
    char text[80] = {};
    memcpy(text, lg.msg.log.text, lg.msg.log.text_len);
    char want[80] = {};
    TextBuf tb(want, sizeof want);
    tb.str("slack tendon=").u32(o.w->motor_tendon[0]).str(" len_mm=");
    TEST_ASSERT_EQUAL_MEMORY(want, text, strlen(want));
    TEST_ASSERT_NOT_NULL(strstr(text, " target_mm=230.0"));
    float logged = strtof(text + strlen(want), nullptr);
    TEST_ASSERT_FLOAT_WITHIN(2.0f, 200.0f, logged);
}

void test_strut_releases_when_the_tendon_is_stretched_past_target_plus_tolerance(void)
{
    One o;
    o.rig.plant.model().jam(0, true);
    o.targets(2300, 2000);
    TEST_ASSERT_TRUE(o.run_until_held(0, true, 1000) > 0);
    o.rig.plant.model().jam(0, false);  // braked: it stays where it is
    o.base.run_ms(500);
    TEST_ASSERT_TRUE(o.rig.strut.slack_held(0));
    TEST_ASSERT_FLOAT_WITHIN(1.0f, 200.0f, o.length(0));
    // the structure stretches the tendon at 100 mm/s; held up to 230 + 1.5 mm (SET_TARGETS: the
    // deadband is the tolerance), released past it
    float released_at = -1.0f;
    for (int k = 0; k < 40 && released_at < 0.0f; ++k) {
        o.rig.plant.model().displace(0, 1.0f);
        o.base.run_ms(10);
        if (!o.rig.strut.slack_held(0)) released_at = o.rig.strut.motor_length_mm(0);
    }
    TEST_ASSERT_TRUE_MESSAGE(released_at > 0.0f, "never released while stretched past the target");
    TEST_ASSERT_TRUE(released_at > 230.0f + 1.5f);
    TEST_ASSERT_TRUE(released_at < 230.0f + 1.5f + 4.0f);
    // normal control winds it back in to the target
    o.base.run_ms(1500);
    TEST_ASSERT_FALSE(o.rig.strut.slack_held(0));
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 230.0f, o.length(0));
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, o.rig.strut.state());
}

void test_strut_releases_on_a_new_target(void)
{
    One o;
    o.rig.plant.model().jam(0, true);
    o.targets(2300, 2000);
    TEST_ASSERT_TRUE(o.run_until_held(0, true, 1000) > 0);
    o.base.run_ms(200);
    o.rig.plant.model().jam(0, false);
    o.targets(2150, 0xFFFF);  // a new target: released at once, and reached
    TEST_ASSERT_TRUE(o.run_until_held(0, false, 20) > 0);
    o.base.run_ms(1500);
    TEST_ASSERT_FALSE(o.rig.strut.slack_held(0));
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 215.0f, o.length(0));
    // "leave unchanged" (65535) is no new target: a held tendon stays held
    o.rig.plant.model().jam(0, true);
    o.targets(2300, 2000);
    TEST_ASSERT_TRUE(o.run_until_held(0, true, 1000) > 0);
    o.targets(0xFFFF, 1900);
    o.base.run_ms(300);
    TEST_ASSERT_TRUE(o.rig.strut.slack_held(0));
}

void test_strut_winding_in_against_a_jam_still_faults_after_600ms(void)
{
    One o;
    o.rig.plant.model().jam(0, true);
    o.base.clear();
    o.targets(1500, 2000);  // motor 0 asked to wind in 50 mm
    int ms = -1;
    for (int k = 1; k <= 2000 && ms < 0; ++k) {
        o.base.run_ms(1);
        TEST_ASSERT_FALSE(o.rig.strut.slack_held(0));
        if (o.rig.strut.state() == TG_STATE_FAULT) ms = k;
    }
    TEST_ASSERT_TRUE_MESSAGE(ms >= 600 && ms <= 700, "MOTOR_STALL not 600-700 ms after winding in began");
    TEST_ASSERT_TRUE((o.rig.strut.faults() & TG_FAULT_MOTOR_STALL_0) != 0);
    TEST_ASSERT_FLOAT_WITHIN(1e-9f, 0.0f, o.rig.motors.command(0));
    o.base.run_ms(20);
    int fi = o.base.last(TG_MSG_FAULT);
    TEST_ASSERT_TRUE(fi >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_MOTOR_STALL_0_BIT, o.base.frame(fi).msg.fault.cause);
    TEST_ASSERT_EQUAL_INT(0, o.count_logs(kLogSlack));
}

void test_strut_lengthening_freely_is_never_held(void)
{
    One o;
    o.targets(2400, 1200);  // 40 mm out and 80 mm in at full command on a free plant
    for (int k = 0; k < 2500; ++k) {
        o.base.run_ms(1);
        TEST_ASSERT_FALSE(o.rig.strut.slack_held(0));
        TEST_ASSERT_FALSE(o.rig.strut.slack_held(1));
    }
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 240.0f, o.length(0));
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 120.0f, o.length(1));
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, o.rig.strut.state());
}

// A primitive on one strut: step 0 asks motor 0 to pay out 40 mm against a jam. The slack-held
// tendon counts as arrived (STEP_REACHED status 0, long before the step's timeout, with the real
// error); step 1's new target releases it and is reached by winding in.
void test_slack_tendon_counts_as_reached_for_the_step(void)
{
    One o;
    tg_frame_t f;
    const uint16_t tgt[2][2] = {{2400, 1900}, {1800, 1900}};
    o.load_two_steps(4, tgt);
    o.rig.plant.model().jam(0, true);
    o.base.clear();
    o.execute(4, 61);
    o.base.run_ms(1000);  // 50 ms + 300 ms + samples: reached well within 1 s (timeout 5 s)
    TEST_ASSERT_EQUAL_INT(1, o.base.count_type(TG_MSG_STEP_REACHED));
    const tg_msg_step_reached_t &r0 = o.base.frame(o.base.last(TG_MSG_STEP_REACHED)).msg.step_reached;
    TEST_ASSERT_EQUAL_UINT8(0, r0.step);
    TEST_ASSERT_EQUAL_UINT8(0, r0.status);
    TEST_ASSERT_INT_WITHIN(20, 400, r0.error_dmm[0]);  // 240 - 200 mm: the real error
    TEST_ASSERT_INT_WITHIN(30, 0, r0.error_dmm[1]);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_RUNNING, o.rig.strut.state());
    TEST_ASSERT_TRUE(o.rig.strut.slack_held(0));
    TEST_ASSERT_EQUAL_INT(0, o.base.count_type(TG_MSG_FAULT));
    // step 1 (180 mm): released, wound in (the jam cleared), reached
    o.rig.plant.model().jam(0, false);
    tg_frame_clear(&f, TG_MSG_STEP_ADVANCE);
    f.msg.step_advance.exec_id = 61;
    f.msg.step_advance.primitive_id = 4;
    f.msg.step_advance.step = 1;
    o.base.send(&f, TG_NODE_ALL_STRUTS);
    o.base.run_ms(30);
    TEST_ASSERT_FALSE(o.rig.strut.slack_held(0));
    TEST_ASSERT_EQUAL_INT(1, o.base.count_type(TG_MSG_STEP_REACHED));  // not on the stale hold
    o.base.run_ms(1500);
    TEST_ASSERT_EQUAL_INT(2, o.base.count_type(TG_MSG_STEP_REACHED));
    const tg_msg_step_reached_t &r1 = o.base.frame(o.base.last(TG_MSG_STEP_REACHED)).msg.step_reached;
    TEST_ASSERT_EQUAL_UINT8(1, r1.step);
    TEST_ASSERT_EQUAL_UINT8(0, r1.status);
    TEST_ASSERT_INT_WITHIN(30, 0, r1.error_dmm[0]);
    TEST_ASSERT_EQUAL_INT(0, o.base.count_type(TG_MSG_FAULT));
}

// A new step with the same target for the held tendon keeps it held; it counts as arrived for that
// step too (one tick after the step begins, never on the stale hold of the tick that begins it).
void test_a_step_with_the_same_target_keeps_the_hold_and_is_reached(void)
{
    One o;
    const uint16_t tgt[2][2] = {{2400, 1900}, {2400, 2100}};
    o.load_two_steps(5, tgt);
    o.rig.plant.model().jam(0, true);
    o.base.auto_advance = true;
    o.base.expect_steps(2);
    o.base.clear();
    o.execute(5, 62);
    o.base.run_ms(2500);
    TEST_ASSERT_EQUAL_INT(2, o.base.count_type(TG_MSG_STEP_REACHED));
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, o.rig.strut.state());  // the primitive ran to its end
    TEST_ASSERT_TRUE(o.rig.strut.slack_held(0));
    TEST_ASSERT_EQUAL_INT(1, o.count_logs(kLogSlack));  // held once, across both steps
    TEST_ASSERT_FLOAT_WITHIN(3.0f, 210.0f, o.length(1));
    TEST_ASSERT_EQUAL_INT(0, o.base.count_type(TG_MSG_FAULT));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_guard_holds_a_still_tendon_paid_out_at_full_after_300ms_and_3_samples);
    RUN_TEST(test_guard_never_holds_a_lengthening_tendon);
    RUN_TEST(test_guard_late_tick_is_not_a_false_slack);
    RUN_TEST(test_guard_releases_on_a_new_target_or_a_stretch_past_tolerance);
    RUN_TEST(test_guard_winding_in_against_a_jam_stalls_after_600ms_and_latches);
    RUN_TEST(test_strut_holds_a_jammed_payout_braked_without_fault);
    RUN_TEST(test_strut_releases_when_the_tendon_is_stretched_past_target_plus_tolerance);
    RUN_TEST(test_strut_releases_on_a_new_target);
    RUN_TEST(test_strut_winding_in_against_a_jam_still_faults_after_600ms);
    RUN_TEST(test_strut_lengthening_freely_is_never_held);
    RUN_TEST(test_slack_tendon_counts_as_reached_for_the_step);
    RUN_TEST(test_a_step_with_the_same_target_keeps_the_hold_and_is_reached);
    return UNITY_END();
}
