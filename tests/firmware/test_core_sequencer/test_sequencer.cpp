// Primitive sequencing across three struts (firmware/core/sequencer.h, strut.h), each a strut on
// the built-in plant, driven through real encoded frames by a minimal base station (sil_rig.h):
// a step advances only when all three struts reported it, the per-step timeout holds the strut
// and raises STEP_TIMEOUT, ESTOP latches until ARM, and the struts start steps together.
#include <math.h>
#include <string.h>

#include "sil_rig.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {9, 8, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6,
                          7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22};

struct Robot {
    SilRig r0{0, kKey, 200.0f, 200.0f, 1000};
    SilRig r1{1, kKey, 200.0f, 200.0f, 7345};  // booted at other times: other local clocks
    SilRig r2{2, kKey, 200.0f, 200.0f, 23};
    SilRig *rigs[3] = {&r0, &r1, &r2};
    BaseSim base{kKey, rigs, 3};
    Robot()
    {
        for (SilRig *r : rigs) r->calibrate();
        base.run_ms(300);
    }
    void cmd(uint8_t type, uint8_t dst = TG_NODE_ALL_STRUTS)
    {
        tg_frame_t f;
        tg_frame_clear(&f, type);
        base.send(&f, dst);
    }
    // Loads a primitive with per-strut targets: tgt[strut][step][motor] in mm.
    void load(uint8_t id, uint8_t nsteps, const float tgt[3][4][2], uint16_t tol_dmm, uint16_t timeout_ms)
    {
        for (uint8_t s = 0; s < 3; ++s) {
            tg_frame_t f;
            tg_frame_clear(&f, TG_MSG_LOAD_PRIMITIVE);
            f.msg.load_primitive.primitive_id = id;
            f.msg.load_primitive.steps_count = nsteps;
            for (uint8_t k = 0; k < nsteps; ++k) {
                f.msg.load_primitive.steps[k].target_dmm[0] = (uint16_t)(tgt[s][k][0] * 10.0f);
                f.msg.load_primitive.steps[k].target_dmm[1] = (uint16_t)(tgt[s][k][1] * 10.0f);
                f.msg.load_primitive.steps[k].tolerance_dmm = tol_dmm;
                f.msg.load_primitive.steps[k].timeout_ms = timeout_ms;
            }
            base.send(&f, (uint8_t)(TG_NODE_STRUT0 + s));
        }
        base.run_ms(10);
    }
    void execute(uint8_t id, uint16_t exec_id, uint32_t delay_ms)
    {
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_EXECUTE);
        f.msg.execute.primitive_id = id;
        f.msg.execute.exec_id = exec_id;
        f.msg.execute.start_time_ms = base.base_ms + delay_ms;
        base.send(&f, TG_NODE_ALL_STRUTS);
    }
};

// Two steps; strut 2's second step asks for a long move so that it reaches it last.
const float kRoll[3][4][2] = {
    {{180, 210}, {150, 150}, {0, 0}, {0, 0}},
    {{190, 190}, {160, 170}, {0, 0}, {0, 0}},
    {{210, 180}, {110, 230}, {0, 0}, {0, 0}},
};

int ack_count(const BaseSim &b, uint8_t type)
{
    int n = 0;
    for (int i = 0; i < b.count(); ++i) {
        const tg_frame_t &f = b.frame(i);
        if (f.header.type == TG_MSG_ACK && f.msg.ack.acked_type == type) ++n;
    }
    return n;
}
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_step_advances_only_when_all_three_reached(void)
{
    Robot rb;
    rb.load(3, 2, kRoll, 30, 8000);
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, r->strut.state());
    rb.base.clear();
    rb.execute(3, 41, 100);
    // no STEP_ADVANCE from the base station: everyone reaches step 0 and then holds it
    rb.base.run_ms(2500);
    TEST_ASSERT_EQUAL_INT(3, rb.base.count_type(TG_MSG_STEP_REACHED));
    for (SilRig *r : rb.rigs) {
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_RUNNING, r->strut.state());
        TEST_ASSERT_EQUAL_UINT8(0, r->strut.sequencer().step());
        // holding step 0's targets, not moving on to step 1
        float t[2];
        TEST_ASSERT_TRUE(r->strut.sequencer().targets_mm(t));
        TEST_ASSERT_FLOAT_WITHIN(0.01f, kRoll[r->id][0][0], t[0]);
    }
    // a STEP_ADVANCE for the wrong exec id is refused and changes nothing
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_STEP_ADVANCE);
    f.msg.step_advance.exec_id = 40;
    f.msg.step_advance.primitive_id = 3;
    f.msg.step_advance.step = 1;
    rb.base.send(&f, TG_NODE_ALL_STRUTS);
    rb.base.run_ms(50);
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(0, r->strut.sequencer().step());
    TEST_ASSERT_EQUAL_INT(3, rb.base.count_type(TG_MSG_NACK));
}

void test_base_rule_runs_primitive_to_completion_in_lockstep(void)
{
    Robot rb;
    rb.load(3, 2, kRoll, 30, 8000);
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.base.auto_advance = true;
    rb.base.clear();
    rb.execute(3, 42, 150);
    // the base station's rule (advance once all three reached) runs the two steps
    int advance_seen_before_all = 0;
    for (int t = 0; t < 6000; t += 10) {
        rb.base.run_ms(10);
        // while any strut is still short of step 1's tolerance, nobody may be past step 1
        int reached1 = 0;
        for (int i = 0; i < rb.base.count(); ++i) {
            const tg_frame_t &g = rb.base.frame(i);
            if (g.header.type == TG_MSG_STEP_REACHED && g.msg.step_reached.step == 1) ++reached1;
        }
        for (SilRig *r : rb.rigs) {
            if (reached1 < 3 && r->strut.state() == TG_STATE_HOLDING) ++advance_seen_before_all;
        }
    }
    TEST_ASSERT_EQUAL_INT(0, advance_seen_before_all);
    for (SilRig *r : rb.rigs) {
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, r->strut.state());
        TEST_ASSERT_FLOAT_WITHIN(3.5f, kRoll[r->id][1][0], r->plant.model().length_mm(0));
        TEST_ASSERT_FLOAT_WITHIN(3.5f, kRoll[r->id][1][1], r->plant.model().length_mm(1));
    }
    TEST_ASSERT_EQUAL_INT(6, rb.base.count_type(TG_MSG_STEP_REACHED));
    // each strut logged step_start for steps 0 and 1 with its estimate of the base clock:
    // the three agree within 20 ms
    uint32_t t_start[2][3] = {};
    int seen = 0;
    for (int i = 0; i < rb.base.count(); ++i) {
        const tg_frame_t &g = rb.base.frame(i);
        if (g.header.type != TG_MSG_LOG || g.msg.log.code != kLogStepStart) continue;
        char text[80] = {};
        memcpy(text, g.msg.log.text, g.msg.log.text_len);
        const char *st = strstr(text, "step=");
        const char *tm = strstr(text, "t_ms=");
        TEST_ASSERT_NOT_NULL(st);
        TEST_ASSERT_NOT_NULL(tm);
        int step = st[5] - '0';
        t_start[step][g.header.src - 1] = (uint32_t)strtoul(tm + 5, nullptr, 10);
        ++seen;
    }
    TEST_ASSERT_EQUAL_INT(6, seen);
    for (int s = 0; s < 2; ++s) {
        for (int k = 1; k < 3; ++k) {
            int32_t d = (int32_t)(t_start[s][k] - t_start[s][0]);
            TEST_ASSERT_INT_WITHIN(20, 0, d);
        }
    }
    TEST_ASSERT_EQUAL_INT(3, rb.base.count_type(TG_MSG_LOG) - 6);  // plus one primitive_done each
}

void test_step_timeout_holds_and_raises_fault(void)
{
    Robot rb;
    rb.load(5, 2, kRoll, 30, 700);  // 0.7 s: strut 2 cannot make its 100 mm move in time
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.base.auto_advance = true;
    rb.base.clear();
    rb.execute(5, 43, 50);
    rb.base.run_ms(4000);
    SilRig &r2 = rb.r2;
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, r2.strut.state());
    TEST_ASSERT_TRUE((r2.strut.faults() & TG_FAULT_STEP_TIMEOUT) != 0);
    int fi = rb.base.last(TG_MSG_FAULT, TG_NODE_STRUT2);
    TEST_ASSERT_TRUE(fi >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_FAULT_STEP_TIMEOUT_BIT, rb.base.frame(fi).msg.fault.cause);
    // a timed-out STEP_REACHED (status 1) was reported
    int ri = rb.base.last(TG_MSG_STEP_REACHED, TG_NODE_STRUT2);
    TEST_ASSERT_EQUAL_UINT8(1, rb.base.frame(ri).msg.step_reached.status);
    // safe hold: the motors stay where they were when the timeout hit
    float l0 = r2.plant.model().length_mm(0), l1 = r2.plant.model().length_mm(1);
    rb.base.run_ms(1000);
    TEST_ASSERT_FLOAT_WITHIN(3.0f, l0, r2.plant.model().length_mm(0));
    TEST_ASSERT_FLOAT_WITHIN(3.0f, l1, r2.plant.model().length_mm(1));
    TEST_ASSERT_TRUE(fabsf(l0 - kRoll[2][1][0]) > 5.0f);  // it had not got there
}

void test_estop_latches_until_arm(void)
{
    Robot rb;
    rb.load(3, 2, kRoll, 30, 8000);
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.execute(3, 44, 20);
    rb.base.run_ms(300);
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(TG_STATE_RUNNING, r->strut.state());
    rb.cmd(TG_MSG_ESTOP);
    rb.base.run_ms(50);
    for (SilRig *r : rb.rigs) {
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_ESTOP, r->strut.state());
        TEST_ASSERT_TRUE(r->motors.in_standby());
    }
    // DISARM, SET_TARGETS and EXECUTE do not clear the latch
    rb.cmd(TG_MSG_DISARM);
    rb.base.clear();
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_SET_TARGETS);
    for (int i = 0; i < 6; ++i) f.msg.set_targets.targets_dmm[i] = 1500;
    rb.base.send(&f, TG_NODE_ALL_STRUTS);
    rb.execute(3, 45, 20);
    rb.base.run_ms(500);
    int nacks_latched = 0;
    for (int i = 0; i < rb.base.count(); ++i) {
        const tg_frame_t &g = rb.base.frame(i);
        if (g.header.type == TG_MSG_NACK && g.msg.nack.error == TG_NACK_ESTOP_LATCHED) ++nacks_latched;
    }
    TEST_ASSERT_EQUAL_INT(6, nacks_latched);
    for (SilRig *r : rb.rigs) {
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_ESTOP, r->strut.state());
        TEST_ASSERT_TRUE(r->motors.in_standby());
    }
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    for (SilRig *r : rb.rigs) {
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, r->strut.state());
        TEST_ASSERT_EQUAL_UINT16(0, r->strut.faults() & TG_FAULT_ESTOP);
    }
}

void test_retried_execute_is_not_refused_as_busy(void)
{
    Robot rb;
    rb.load(3, 2, kRoll, 30, 8000);
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.base.clear();
    rb.execute(3, 46, 100);
    rb.base.run_ms(10);
    rb.base.resend_last_as_retry();  // as if the ACK had been lost
    rb.base.run_ms(10);
    TEST_ASSERT_EQUAL_INT(6, ack_count(rb.base, TG_MSG_EXECUTE));
    TEST_ASSERT_EQUAL_INT(0, rb.base.count_type(TG_MSG_NACK));
}

void test_execute_unknown_primitive_is_refused(void)
{
    Robot rb;
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.base.clear();
    rb.execute(77, 1, 10);
    rb.base.run_ms(20);
    int n = 0;
    for (int i = 0; i < rb.base.count(); ++i) {
        const tg_frame_t &g = rb.base.frame(i);
        if (g.header.type == TG_MSG_NACK && g.msg.nack.error == TG_NACK_UNKNOWN_PRIMITIVE) ++n;
    }
    TEST_ASSERT_EQUAL_INT(3, n);
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(TG_STATE_ARMED_IDLE, r->strut.state());
}

// Protocol version 2 (issue 20 item 3): STEP_ADVANCE carries the base-clock start time, so a strut
// that receives it only on a retry (its first copy lost) still begins the step with the others;
// one that receives it after the start time begins at once; a start time over 1 s ahead is refused.
void test_step_advance_start_time_aligns_a_late_strut(void)
{
    Robot rb;
    rb.load(3, 2, kRoll, 30, 8000);
    rb.cmd(TG_MSG_ARM);
    rb.base.run_ms(20);
    rb.execute(3, 43, 100);
    rb.base.run_ms(2500);  // every strut holds step 0 (no advance yet)
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(0, r->strut.sequencer().step());
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_STEP_ADVANCE);
    f.msg.step_advance.exec_id = 43;
    f.msg.step_advance.primitive_id = 3;
    f.msg.step_advance.step = 1;
    f.msg.step_advance.start_time_ms = rb.base.base_ms + 2000;  // too far ahead
    rb.base.clear();
    rb.base.send(&f, TG_NODE_ALL_STRUTS);
    rb.base.run_ms(20);
    TEST_ASSERT_EQUAL_INT(3, rb.base.count_type(TG_MSG_NACK));
    uint32_t start = rb.base.base_ms + 120;
    f.msg.step_advance.start_time_ms = start;
    rb.base.send(&f, TG_NODE_STRUT0);
    rb.base.send(&f, TG_NODE_STRUT1);
    uint32_t began[3] = {0, 0, 0};
    for (int ms = 0; ms < 300; ++ms) {
        if (ms == 70) rb.base.send(&f, TG_NODE_STRUT2);  // strut 2 gets it only on a "retry"
        rb.base.run_ms(1);
        for (int i = 0; i < 3; ++i) {
            if (!began[i] && rb.rigs[i]->strut.sequencer().step() == 1) began[i] = rb.base.base_ms;
        }
    }
    for (int i = 0; i < 3; ++i) {
        TEST_ASSERT_TRUE_MESSAGE(began[i] != 0, "a strut never began step 1");
        TEST_ASSERT_INT_WITHIN_MESSAGE(3, (int)start, (int)began[i], "step 1 not begun at its start time");
    }
    // the final advance reaches strut 2 after its start time: it ends the primitive at once
    f.msg.step_advance.step = 2;
    f.msg.step_advance.start_time_ms = rb.base.base_ms + 30;
    rb.base.run_ms(3000);  // let step 1 be reached
    f.msg.step_advance.start_time_ms = rb.base.base_ms + 30;
    rb.base.send(&f, TG_NODE_STRUT0);
    rb.base.send(&f, TG_NODE_STRUT1);
    rb.base.run_ms(60);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_RUNNING, rb.r2.strut.state());
    rb.base.send(&f, TG_NODE_STRUT2);
    rb.base.run_ms(10);
    for (SilRig *r : rb.rigs) TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, r->strut.state());
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_step_advances_only_when_all_three_reached);
    RUN_TEST(test_base_rule_runs_primitive_to_completion_in_lockstep);
    RUN_TEST(test_step_timeout_holds_and_raises_fault);
    RUN_TEST(test_estop_latches_until_arm);
    RUN_TEST(test_retried_execute_is_not_refused_as_busy);
    RUN_TEST(test_execute_unknown_primitive_is_refused);
    RUN_TEST(test_step_advance_start_time_aligns_a_late_strut);
    return UNITY_END();
}
