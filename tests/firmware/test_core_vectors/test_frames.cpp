// The strut's frame handler against the shared golden vectors (protocol/vectors/vectors.json, via
// the protocol codec's generated header): every malformed, unauthenticated or replayed frame is
// rejected without changing anything the strut does; the valid base-station frames are acted on.
#include <string.h>

// The generated header is C; its partial aggregate initialisers are fine in C but C++ warns.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include "../test_protocol_vectors/vectors_gen.h"
#pragma GCC diagnostic pop
#include "sil_rig.h"
#include "unity.h"

using namespace tg;

namespace {

struct Snapshot {
    uint8_t state;
    uint16_t faults;
    uint8_t phase, step, loaded_prim;
    float target[2];
    float cmd[2];
    int sent;
    bool synced;
    int32_t offset;
};

Snapshot snap(SilRig &r)
{
    Snapshot s{};
    s.state = r.strut.state();
    s.faults = r.strut.faults();
    s.phase = r.strut.sequencer().phase();
    s.step = r.strut.sequencer().step();
    s.loaded_prim = r.strut.sequencer().loaded_count();
    s.target[0] = r.strut.target_mm(0);
    s.target[1] = r.strut.target_mm(1);
    s.cmd[0] = r.strut.motor_command(0);
    s.cmd[1] = r.strut.motor_command(1);
    s.sent = r.net.sent_count();
    s.synced = r.strut.clock_sync().synced();
    s.offset = r.strut.clock_sync().offset_ms();
    return s;
}

void assert_same(const Snapshot &a, const Snapshot &b, const char *name)
{
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(a.state, b.state, name);
    TEST_ASSERT_EQUAL_UINT16_MESSAGE(a.faults, b.faults, name);
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(a.phase, b.phase, name);
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(a.step, b.step, name);
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(a.loaded_prim, b.loaded_prim, name);
    TEST_ASSERT_TRUE_MESSAGE(a.target[0] == b.target[0] && a.target[1] == b.target[1], name);
    TEST_ASSERT_TRUE_MESSAGE(a.cmd[0] == b.cmd[0] && a.cmd[1] == b.cmd[1], name);
    TEST_ASSERT_EQUAL_INT_MESSAGE(a.sent, b.sent, name);  // no ACK / NACK / reply of any kind
    TEST_ASSERT_TRUE_MESSAGE(a.synced == b.synced && a.offset == b.offset, name);
}

// A strut (node 1) provisioned with the vectors' key, armed and holding, in a known state.
struct Armed {
    SilRig rig{0, tgv_key};
    SilRig *rigs[1] = {&rig};
    BaseSim base{tgv_key, rigs, 1};
    Armed()
    {
        rig.calibrate();
        base.link_and_arm(TG_NODE_STRUT0);
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_SET_TARGETS);
        for (int i = 0; i < 6; ++i) f.msg.set_targets.targets_dmm[i] = 1900;
        base.send(&f, TG_NODE_STRUT0);
        base.run_ms(50);
        base.hb_period_ms = 0;  // the test steps the strut itself from here on
    }
};
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_invalid_vectors_change_nothing(void)
{
    TEST_ASSERT_EQUAL_UINT32(TG_TABLE_HASH, TGV_TABLE_HASH);
    int checked = 0;
    for (size_t i = 0; i < TGV_N_INVALID; ++i) {
        const tgv_invalid_t &v = tgv_invalid[i];
        // A vector for a receiver built from another message table is valid for this build's
        // table (that is its point); the strut cannot be that receiver, so it is skipped here.
        if (v.has_receiver_table_hash) continue;
        Armed a;
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_HOLDING, a.rig.strut.state());
        for (size_t k = 0; k < v.n_preceded_by; ++k) a.rig.strut.handle_datagram(v.preceded_by[k].bytes, v.preceded_by[k].len);
        a.rig.net.clear_sent();
        Snapshot before = snap(a.rig);
        uint32_t ok_before = a.rig.strut.link().stats().rx_status[TG_OK];
        a.rig.strut.handle_datagram(v.bytes, v.len);
        assert_same(before, snap(a.rig), v.name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(ok_before, a.rig.strut.link().stats().rx_status[TG_OK], v.name);
        // the link counted the very error the vector names
        TEST_ASSERT_TRUE_MESSAGE(a.rig.strut.link().stats().rx_status[v.error] > 0, v.name);
        ++checked;
    }
    TEST_ASSERT_TRUE(checked >= (int)TGV_N_INVALID - 2);
}

void test_valid_strut_frames_are_not_commands(void)
{
    // Valid frames that a strut sends (HELLO, TELEMETRY...) or that are addressed elsewhere are
    // authentic but must not be acted on by a strut.
    int ignored = 0;
    for (size_t i = 0; i < TGV_N_VALID; ++i) {
        const tgv_valid_t &v = tgv_valid[i];
        bool from_base = v.frame.header.src == TG_NODE_BASE;
        bool to_us = v.frame.header.dst == TG_NODE_STRUT0 || v.frame.header.dst == TG_NODE_ALL_STRUTS;
        if (from_base && to_us) continue;
        Armed a;
        a.rig.net.clear_sent();
        Snapshot before = snap(a.rig);
        a.rig.strut.handle_datagram(v.bytes, v.len);
        assert_same(before, snap(a.rig), v.name);
        ++ignored;
    }
    TEST_ASSERT_TRUE(ignored > 0);
}

void test_valid_base_commands_are_acted_on(void)
{
    // The counterpart: each valid base-station command in the vectors addressed to strut 0 (or all
    // struts) does get an answer (ACK / NACK / reply) when it asks for one, so the rejection above
    // is not the handler ignoring everything.
    int answered = 0, asked = 0;
    for (size_t i = 0; i < TGV_N_VALID; ++i) {
        const tgv_valid_t &v = tgv_valid[i];
        if (v.frame.header.src != TG_NODE_BASE) continue;
        if (v.frame.header.dst != TG_NODE_STRUT0 && v.frame.header.dst != TG_NODE_ALL_STRUTS) continue;
        if (!(v.frame.header.flags & TG_FLAG_ACK_REQ)) continue;
        Armed a;
        a.rig.net.clear_sent();
        a.rig.strut.handle_datagram(v.bytes, v.len);
        ++asked;
        if (a.rig.net.sent_count() > 0) ++answered;
    }
    TEST_ASSERT_EQUAL_INT(asked, answered);
}

void test_estop_with_a_flipped_mac_bit_is_ignored(void)
{
    Armed a;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ESTOP);
    f.header.src = TG_NODE_BASE;
    f.header.dst = TG_NODE_STRUT0;
    f.header.seq = 900;
    f.header.flags = TG_FLAG_ACK_REQ;
    f.header.boot_id = 99;
    f.header.counter = 1;
    uint8_t buf[64];
    size_t n = 0;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, tgv_key, TG_TABLE_HASH, buf, sizeof buf, &n));
    buf[n - 1] ^= 0x01;
    a.rig.net.clear_sent();
    Snapshot before = snap(a.rig);
    a.rig.strut.handle_datagram(buf, n);
    assert_same(before, snap(a.rig), "ESTOP with bad MAC");
    buf[n - 1] ^= 0x01;  // the intact frame does stop the strut
    a.rig.strut.handle_datagram(buf, n);
    TEST_ASSERT_EQUAL_UINT8(TG_STATE_ESTOP, a.rig.strut.state());
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_invalid_vectors_change_nothing);
    RUN_TEST(test_valid_strut_frames_are_not_commands);
    RUN_TEST(test_valid_base_commands_are_acted_on);
    RUN_TEST(test_estop_with_a_flipped_mac_bit_is_ignored);
    return UNITY_END();
}
