// Provisioning and configuration (firmware/core/console.h, config.h, strut.h): the USB-serial
// console sets id, WiFi credentials, key and parameters and never prints a secret back; CONFIG
// over the protocol sets / gets / saves with range checks; the record persists across a reboot
// with a boot id that increases; a corrupted record falls back to the unprovisioned defaults.
#include <string.h>

#include "console.h"
#include "sil_rig.h"
#include "text.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {0xA5, 0x5A, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16,
                          17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 0xEE};

// Runs one console line, returns everything it printed.
const char *run(Console &con, Config &c, const char *line, bool locked = false)
{
    static char all[2048];
    all[0] = '\0';
    bool more = true;
    for (int row = 0; more && row < 30; ++row) {
        char reply[Console::kReplyMax];
        Console::Action a = con.execute(line, c, locked, reply, sizeof reply, &more);
        (void)a;
        strncat(all, reply, sizeof all - strlen(all) - 1);
    }
    return all;
}

// A memory-backed storage that survives "reboots" of the strut object.
class SharedStorage : public Storage {
public:
    unsigned char rec[kMaxRecord] = {};
    size_t len = 0;

protected:
    bool hook_load(void *buf, size_t n) override
    {
        if (n != len) return false;
        memcpy(buf, rec, n);
        return true;
    }
    bool hook_save(const void *buf, size_t n) override
    {
        memcpy(rec, buf, n);
        len = n;
        return true;
    }
};
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_console_provisions_and_masks_secrets(void)
{
    Console con;
    Config c;
    config_defaults(c);
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "id 2"), "ok"));
    TEST_ASSERT_EQUAL_UINT8(2, c.strut_id);
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "ssid robolab"), "ok"));
    const char *r = run(con, c, "pass hunter2-very-secret");
    TEST_ASSERT_NULL(strstr(r, "hunter2"));
    TEST_ASSERT_EQUAL_STRING("hunter2-very-secret", c.wifi_pass);
    r = run(con, c, "key a55a0304050607080910111213141516171819202122232425262728293031ee");
    TEST_ASSERT_NOT_NULL(strstr(r, "ok key set"));
    TEST_ASSERT_EQUAL_UINT8(1, c.key_set);
    TEST_ASSERT_EQUAL_HEX8(0xA5, c.key[0]);
    TEST_ASSERT_EQUAL_HEX8(0xEE, c.key[31]);
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set CAL_M 1 0.0466"), "ok"));
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.0466f, c.cal_m[1]);
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "base 192.168.4.2 9750"), "ok"));
    TEST_ASSERT_EQUAL_UINT8(192, c.base_ip[0]);
    // show prints everything but the secrets
    r = run(con, c, "show");
    TEST_ASSERT_NOT_NULL(strstr(r, "strut_id 2"));
    TEST_ASSERT_NOT_NULL(strstr(r, "ssid 'robolab'"));
    TEST_ASSERT_NOT_NULL(strstr(r, "pass set (19 chars)"));
    TEST_ASSERT_NOT_NULL(strstr(r, "key set"));
    TEST_ASSERT_NOT_NULL(strstr(r, "CAL_M"));
    TEST_ASSERT_NOT_NULL(strstr(r, "HEARTBEAT_TIMEOUT_MS 200.0000"));
    TEST_ASSERT_NULL(strstr(r, "hunter2"));
    TEST_ASSERT_NULL(strstr(r, "a55a"));
    TEST_ASSERT_NULL(strstr(r, "A55A"));
}

void test_console_rejects_bad_input_plainly(void)
{
    Console con;
    Config c;
    config_defaults(c);
    Config before = c;
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "id 7"), "error"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "key 00ff"), "error: usage: key"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set KP 0 -1"), "rejected"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set KP 5 0.1"), "rejected"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set HEARTBEAT_TIMEOUT_MS 0 400"), "rejected"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set LEN_MIN_MM 0 250"), "rejected"));  // above LEN_MAX
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set NOPE 0 1"), "error"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "frobnicate"), "unknown command"));
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "ssid 123456789012345678901234567890123"), "error"));
    TEST_ASSERT_EQUAL_MEMORY(&before, &c, sizeof c);
    // armed: changes refused
    TEST_ASSERT_NOT_NULL(strstr(run(con, c, "set KP 0 0.05", true), "armed"));
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, before.kp[0], c.kp[0]);
}

void test_console_line_assembly(void)
{
    Console con;
    const char *in = "get KP 1\r\n";
    bool ready = false;
    for (const char *p = in; *p; ++p) ready = con.feed(*p) || ready;
    TEST_ASSERT_TRUE(ready);
    TEST_ASSERT_EQUAL_STRING("get KP 1", con.line());
    // an overlong line is dropped whole, not executed in pieces
    for (int i = 0; i < 300; ++i) TEST_ASSERT_FALSE(con.feed('x'));
    TEST_ASSERT_FALSE(con.feed('\n'));
}

void test_text_helpers(void)
{
    float v = 0.0f;
    TEST_ASSERT_TRUE(parse_float("0.0466", &v));
    TEST_ASSERT_FLOAT_WITHIN(1e-7f, 0.0466f, v);
    TEST_ASSERT_TRUE(parse_float("-12.5", &v));
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, -12.5f, v);
    TEST_ASSERT_TRUE(parse_float("1e-3", &v));
    TEST_ASSERT_FLOAT_WITHIN(1e-8f, 0.001f, v);
    TEST_ASSERT_FALSE(parse_float("1.2.3", &v));
    TEST_ASSERT_FALSE(parse_float("", &v));
    TEST_ASSERT_FALSE(parse_float("abc", &v));
    char b[32];
    TextBuf t(b, sizeof b);
    t.f32(-3.14159f, 3).ch(' ').u32(4294967295u).ch(' ').i32(-7);
    TEST_ASSERT_EQUAL_STRING("-3.142 4294967295 -7", b);
    TextBuf tiny(b, 4);
    tiny.str("overflowing");
    TEST_ASSERT_EQUAL_STRING("ove", b);
}

void test_config_over_protocol_set_get_save(void)
{
    SilRig rig{0, kKey};
    SilRig *rigs[1] = {&rig};
    BaseSim base{kKey, rigs, 1};
    base.run_ms(100);
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_CONFIG);
    f.msg.config.op = 0;
    f.msg.config.entries_count = 2;
    f.msg.config.entries[0] = {TG_PARAM_KP, 1, 0.05f};
    f.msg.config.entries[1] = {TG_PARAM_CAL_B, 2, 13.5f};
    base.send(&f, TG_NODE_STRUT0);
    base.run_ms(10);
    TEST_ASSERT_EQUAL_UINT8(TG_MSG_CONFIG, base.frame(base.last(TG_MSG_ACK)).msg.ack.acked_type);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.05f, rig.strut.config().kp[1]);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 13.5f, rig.strut.config().cal_b[2]);
    // a bad entry rejects the whole set (all or nothing)
    f.msg.config.entries[0] = {TG_PARAM_KD, 0, 0.004f};
    f.msg.config.entries[1] = {TG_PARAM_DIR_FLIP, 0, 0.5f};
    base.send(&f, TG_NODE_STRUT0);
    base.run_ms(10);
    int ni = base.last(TG_MSG_NACK);
    TEST_ASSERT_TRUE(ni >= 0);
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_BAD_ARGUMENT, base.frame(ni).msg.nack.error);
    TEST_ASSERT_EQUAL_UINT16(1, base.frame(ni).msg.nack.detail);
    TEST_ASSERT_TRUE(rig.strut.config().kd[0] != 0.004f);
    // get: answered with a CONFIG report
    tg_frame_clear(&f, TG_MSG_CONFIG);
    f.msg.config.op = 1;
    f.msg.config.entries_count = 1;
    f.msg.config.entries[0] = {TG_PARAM_KP, 1, 0.0f};
    base.send(&f, TG_NODE_STRUT0);
    base.run_ms(10);
    int ri = base.last(TG_MSG_CONFIG);
    TEST_ASSERT_TRUE(ri >= 0);
    TEST_ASSERT_EQUAL_UINT8(3, base.frame(ri).msg.config.op);
    TEST_ASSERT_FLOAT_WITHIN(1e-6f, 0.05f, base.frame(ri).msg.config.entries[0].value);
    // save to a storage that fails: NACK STORAGE
    rig.storage.fail_writes(true);
    tg_frame_clear(&f, TG_MSG_CONFIG);
    f.msg.config.op = 2;
    base.send(&f, TG_NODE_STRUT0);
    base.run_ms(10);
    TEST_ASSERT_EQUAL_UINT8(TG_NACK_STORAGE, base.frame(base.last(TG_MSG_NACK)).msg.nack.error);
}

void test_config_persists_and_boot_id_increases(void)
{
    PosixClock clock(PosixClock::kStepped);
    PlantPort plant;
    PlantSettings ps;
    int8_t emap[3] = {1, 0, -1};
    plant.use_builtin(ps, 200.0f, 200.0f, emap);
    PosixMotorDriver motors(&plant);
    PosixStrainSensor strain(&plant);
    MemoryDatagram net;
    PosixConsolePort con(false);
    SharedStorage store;
    uint32_t boot1 = 0;
    {
        Strut s(StrutHal{&clock, &motors, &strain, &net, &store, &con});
        s.begin();
        TEST_ASSERT_EQUAL_UINT8(kUnsetStrut, s.config().strut_id);
        boot1 = s.config().boot_count;
        Config c = s.config();
        TEST_ASSERT_EQUAL_UINT8(kConfigOk, config_set(c, TG_PARAM_STALL_MS, 0, 900.0f));
        s.apply_config(c);
        s.provision(1, kKey);
        TEST_ASSERT_TRUE(s.save_config());
    }
    {
        Strut s(StrutHal{&clock, &motors, &strain, &net, &store, &con});
        s.begin();
        TEST_ASSERT_EQUAL_UINT8(1, s.config().strut_id);
        TEST_ASSERT_EQUAL_UINT8(1, s.config().key_set);
        TEST_ASSERT_EQUAL_MEMORY(kKey, s.config().key, 32);
        TEST_ASSERT_FLOAT_WITHIN(1e-6f, 900.0f, s.config().stall_ms);
        TEST_ASSERT_EQUAL_UINT32(boot1 + 1, s.config().boot_count);
    }
    // a corrupted record is not trusted: defaults (unprovisioned), boot count restarts
    store.rec[10] ^= 0xFF;
    {
        Strut s(StrutHal{&clock, &motors, &strain, &net, &store, &con});
        s.begin();
        TEST_ASSERT_EQUAL_UINT8(kUnsetStrut, s.config().strut_id);
        TEST_ASSERT_EQUAL_UINT8(0, s.config().key_set);
        TEST_ASSERT_EQUAL_UINT8(TG_STATE_DISARMED, s.state());
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_console_provisions_and_masks_secrets);
    RUN_TEST(test_console_rejects_bad_input_plainly);
    RUN_TEST(test_console_line_assembly);
    RUN_TEST(test_text_helpers);
    RUN_TEST(test_config_over_protocol_set_get_save);
    RUN_TEST(test_config_persists_and_boot_id_increases);
    return UNITY_END();
}
