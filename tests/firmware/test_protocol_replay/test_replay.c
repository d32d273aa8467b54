/*
 * Decode step 9 (SPEC section 4): the replay guard and the one-call receiver; and SPEC
 * section 5's serial-number comparison of 16-bit seq across the wrap-around.
 */
#include <string.h>

#include "tg_proto.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static const uint8_t key[TG_KEY_BYTES] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

static tg_header_t hdr(uint8_t src, uint32_t boot_id, uint32_t counter)
{
    tg_header_t h;
    memset(&h, 0, sizeof h);
    h.type = TG_MSG_TELEMETRY;
    h.src = src;
    h.boot_id = boot_id;
    h.counter = counter;
    return h;
}

static void test_guard_accepts_only_newer(void)
{
    tg_replay_guard_t g;
    tg_header_t h;
    tg_replay_init(&g);
    h = hdr(1, 5, 10);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &h)); /* first frame from node 1 */
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &h)); /* same counter twice */
    h = hdr(1, 5, 9);
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &h)); /* older counter */
    h = hdr(1, 5, 11);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &h));
    h = hdr(1, 4, 1000);
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &h)); /* older boot, larger counter */
    h = hdr(1, 6, 1);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &h)); /* the sender rebooted */
    h = hdr(1, 5, 12);
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &h)); /* a frame of the previous boot */
}

static void test_guard_is_per_node_and_check_changes_nothing(void)
{
    tg_replay_guard_t g;
    tg_header_t a = hdr(0, 7, 100), b = hdr(3, 1, 1), c = hdr(15, 0, 0);
    tg_replay_init(&g);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &a));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_check(&g, &b));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_check(&g, &b)); /* check alone records nothing */
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &b));
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_check(&g, &b));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &c)); /* (0, 0) is fine as a first frame */
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &a));
    a = hdr(TG_REPLAY_NODES, 1, 1); /* no slot for this node: never accepted */
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &a));
}

static void test_guard_counter_at_top_of_range(void)
{
    tg_replay_guard_t g;
    tg_header_t h = hdr(2, 9, 0xFFFFFFFFu);
    tg_replay_init(&g);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &h));
    h = hdr(2, 9, 0);
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_replay_accept(&g, &h)); /* counters do not wrap */
    h = hdr(2, 10, 1);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_replay_accept(&g, &h));
}

/* The receiver runs steps 1-9 and counts each outcome by code. */
static void test_receiver_decodes_guards_and_counts(void)
{
    tg_receiver_t rx;
    tg_frame_t f, out;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_receiver_init(&rx, NULL, TG_TABLE_HASH));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_receiver_init(&rx, key, TG_TABLE_HASH));
    tg_frame_clear(&f, TG_MSG_HEARTBEAT);
    f.header.src = TG_NODE_BASE;
    f.header.dst = TG_NODE_ALL_STRUTS;
    f.header.boot_id = 3;
    f.header.counter = 1;
    f.msg.heartbeat.base_time_ms = 123456u;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_receive(&rx, buf, len, &out));
    TEST_ASSERT_EQUAL_UINT32(123456u, out.msg.heartbeat.base_time_ms);
    TEST_ASSERT_EQUAL_INT(TG_ERR_REPLAY, tg_receive(&rx, buf, len, &out)); /* the same datagram again */
    TEST_ASSERT_EQUAL_INT(TG_ERR_TRUNCATED, tg_receive(&rx, buf, len - 1u, &out));
    buf[len - 1u] ^= 0x80u;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_MAC, tg_receive(&rx, buf, len, &out));
    f.header.counter = 2;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_receive(&rx, buf, len, &out));
    TEST_ASSERT_EQUAL_UINT32(2u, rx.counts[TG_OK]);
    TEST_ASSERT_EQUAL_UINT32(1u, rx.counts[TG_ERR_REPLAY]);
    TEST_ASSERT_EQUAL_UINT32(1u, rx.counts[TG_ERR_TRUNCATED]);
    TEST_ASSERT_EQUAL_UINT32(1u, rx.counts[TG_ERR_BAD_MAC]);
    TEST_ASSERT_EQUAL_UINT32(0u, rx.counts[TG_ERR_BAD_MAGIC]);
}

/* A frame that fails any step leaves the guard untouched: a forged frame with a huge counter
 * must not lock out the real sender. */
static void test_failed_frame_does_not_advance_guard(void)
{
    tg_receiver_t rx;
    tg_frame_t f, out;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_receiver_init(&rx, key, TG_TABLE_HASH));
    tg_frame_clear(&f, TG_MSG_ARM);
    f.header.boot_id = 1;
    f.header.counter = 0xFFFFFFF0u;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    buf[len - 1u] ^= 1u; /* forged: bad MAC */
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_MAC, tg_receive(&rx, buf, len, &out));
    f.header.counter = 1;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_receive(&rx, buf, len, &out));
}

static void test_seq_serial_arithmetic_across_wrap(void)
{
    TEST_ASSERT_TRUE(tg_seq_newer(1, 0));
    TEST_ASSERT_FALSE(tg_seq_newer(0, 1));
    TEST_ASSERT_FALSE(tg_seq_newer(7, 7)); /* equal: the same frame again */
    TEST_ASSERT_TRUE(tg_seq_newer(0, 65535)); /* wrap */
    TEST_ASSERT_TRUE(tg_seq_newer(5, 65530));
    TEST_ASSERT_FALSE(tg_seq_newer(65530, 5));
    TEST_ASSERT_TRUE(tg_seq_newer(0x7FFF, 0));
    TEST_ASSERT_FALSE(tg_seq_newer(0x8000, 0)); /* half the circle away: neither is newer */
    TEST_ASSERT_FALSE(tg_seq_newer(0, 0x8000));
    TEST_ASSERT_EQUAL_INT(2, tg_seq_diff(1, 65535));
    TEST_ASSERT_EQUAL_INT(-2, tg_seq_diff(65535, 1));
    TEST_ASSERT_EQUAL_INT(-32768, tg_seq_diff(0x8000, 0));
    TEST_ASSERT_EQUAL_INT(32767, tg_seq_diff(0x7FFF, 0));
    /* a sender counting through the wrap: every next seq is newer than the previous one and
     * than the 100 before it, and older than the 100 after it */
    for (uint32_t i = 0; i < 70000u; i++) {
        uint16_t s = (uint16_t)i;
        TEST_ASSERT_TRUE(tg_seq_newer((uint16_t)(s + 1u), s));
        TEST_ASSERT_TRUE(tg_seq_newer(s, (uint16_t)(s - 100u)));
        TEST_ASSERT_FALSE(tg_seq_newer(s, (uint16_t)(s + 100u)));
    }
}

int main(void)
{
    (void)UNITY_BEGIN();
    RUN_TEST(test_guard_accepts_only_newer);
    RUN_TEST(test_guard_is_per_node_and_check_changes_nothing);
    RUN_TEST(test_guard_counter_at_top_of_range);
    RUN_TEST(test_receiver_decodes_guards_and_counts);
    RUN_TEST(test_failed_frame_does_not_advance_guard);
    RUN_TEST(test_seq_serial_arithmetic_across_wrap);
    return UNITY_END();
}
