/*
 * The C codec's encoder and decoder (protocol/c/src/tg_codec.c) on frames built here: round
 * trips of every message type with pseudo-random field values, the sizing pass, a too-small
 * output buffer, a reader cut after each byte in turn, every single-bit corruption, the frame
 * size limits the firmware relies on, and the name <-> code helpers.
 */
#include <stdlib.h>
#include <string.h>

#include "tg_proto.h"
#include "tg_proto_desc.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static const uint8_t key[TG_KEY_BYTES] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

static uint32_t rng_state = 12345u;
static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

/* Fills fields with pseudo-random values (floats: multiples of 1/8, exact in f32). */
static void fill_fields(const tg_field_desc_t *fields, uint8_t n, uint8_t *base, int max_counts)
{
    for (uint8_t i = 0; i < n; i++) {
        const tg_field_desc_t *f = &fields[i];
        if (f->type == TG_FT_STRUCT || f->type == TG_FT_BYTES) {
            uint8_t count = max_counts ? f->count : (uint8_t)(rnd() % (f->count + 1u));
            base[f->len_offset] = count;
            if (f->type == TG_FT_BYTES) {
                for (uint8_t k = 0; k < count; k++) {
                    base[f->offset + k] = (uint8_t)rnd();
                }
            } else {
                for (uint8_t r = 0; r < count; r++) {
                    fill_fields(f->sub, f->nsub, base + f->offset + (size_t)r * f->elem_size, max_counts);
                }
            }
            continue;
        }
        uint8_t sz = tg_field_scalar_bytes(f->type);
        for (uint8_t k = 0; k < f->count; k++) {
            uint8_t *p = base + f->offset + (size_t)k * sz;
            if (f->type == TG_FT_F32) {
                float v = (float)((int32_t)(rnd() % 20001u) - 10000) / 8.0f;
                memcpy(p, &v, sizeof v);
            } else {
                uint32_t v = rnd() ^ (rnd() << 16);
                memcpy(p, &v, sz); /* any bit pattern is a valid integer of that size */
            }
        }
    }
}

static void random_frame(tg_frame_t *f, const tg_msg_desc_t *d, int max_counts)
{
    tg_frame_clear(f, d->id);
    f->header.src = (uint8_t)(rnd() % 4u);
    f->header.dst = (uint8_t)(rnd() % 16u);
    f->header.seq = (uint16_t)rnd();
    f->header.ack_seq = (uint16_t)rnd();
    f->header.flags = (uint8_t)(rnd() & TG_FLAGS_KNOWN);
    f->header.boot_id = rnd();
    f->header.counter = rnd();
    fill_fields(d->fields, d->nfields, (uint8_t *)&f->msg, max_counts);
}

static void test_round_trip_every_message_type(void)
{
    for (unsigned m = 0; m < TG_MSG_COUNT; m++) {
        for (int trial = 0; trial < 50; trial++) {
            tg_frame_t in, out;
            uint8_t a[TG_MAX_FRAME_BYTES], b[TG_MAX_FRAME_BYTES];
            size_t la = 0, lb = 0, size = 0;
            random_frame(&in, &tg_msg_descs[m], trial == 0);
            TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_encode_frame(&in, key, TG_TABLE_HASH, a, sizeof a, &la),
                                          tg_msg_descs[m].name);
            TEST_ASSERT_EQUAL_INT(TG_OK, tg_frame_size(&in, &size));
            TEST_ASSERT_EQUAL_UINT_MESSAGE(la, size, "sizing pass == encoded size");
            TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_decode_frame(a, la, key, TG_TABLE_HASH, &out),
                                          tg_msg_descs[m].name);
            TEST_ASSERT_EQUAL_UINT8(in.header.type, out.header.type);
            TEST_ASSERT_EQUAL_UINT8(in.header.src, out.header.src);
            TEST_ASSERT_EQUAL_UINT8(in.header.dst, out.header.dst);
            TEST_ASSERT_EQUAL_UINT16(in.header.seq, out.header.seq);
            TEST_ASSERT_EQUAL_UINT16(in.header.ack_seq, out.header.ack_seq);
            TEST_ASSERT_EQUAL_UINT8(in.header.flags, out.header.flags);
            TEST_ASSERT_EQUAL_UINT32(in.header.boot_id, out.header.boot_id);
            TEST_ASSERT_EQUAL_UINT32(in.header.counter, out.header.counter);
            TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&out, key, TG_TABLE_HASH, b, sizeof b, &lb));
            TEST_ASSERT_EQUAL_UINT(la, lb);
            TEST_ASSERT_EQUAL_MEMORY(a, b, la);
        }
    }
}

/* Field values land where the table says: spot checks on TELEMETRY's wire layout. */
static void test_telemetry_wire_layout(void)
{
    tg_frame_t f;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    tg_frame_clear(&f, TG_MSG_TELEMETRY);
    f.header.src = TG_NODE_STRUT1;
    f.header.counter = 0x01020304u;
    f.msg.telemetry.time_ms = 0xA1B2C3D4u;
    f.msg.telemetry.length_dmm[2] = 0x1234u;
    f.msg.telemetry.motor_cmd[0] = -2;
    f.msg.telemetry.loop_mean_us = 0xBEEFu;
    f.msg.telemetry.battery_dv = 78u;
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_EQUAL_UINT(TG_TELEMETRY_MAX_FRAME_BYTES, len);
    TEST_ASSERT_EQUAL_HEX8(0x54, buf[0]);
    TEST_ASSERT_EQUAL_HEX8(0x47, buf[1]);
    TEST_ASSERT_EQUAL_HEX8(TG_MSG_TELEMETRY, buf[3]);
    TEST_ASSERT_EQUAL_HEX8(TG_NODE_STRUT1, buf[4]);
    TEST_ASSERT_EQUAL_HEX8(TG_TABLE_TAG & 0xFFu, buf[6]);
    TEST_ASSERT_EQUAL_HEX8(TG_TABLE_TAG >> 8, buf[7]);
    TEST_ASSERT_EQUAL_HEX8(34, buf[13]);
    TEST_ASSERT_EQUAL_HEX8(0x04, buf[18]);
    TEST_ASSERT_EQUAL_HEX8(0x01, buf[21]);
    TEST_ASSERT_EQUAL_HEX8(0xD4, buf[22]);
    TEST_ASSERT_EQUAL_HEX8(0xA1, buf[25]);
    TEST_ASSERT_EQUAL_HEX8(0x34, buf[22 + 7 + 4]);
    TEST_ASSERT_EQUAL_HEX8(0x12, buf[22 + 7 + 5]);
    TEST_ASSERT_EQUAL_HEX8(0xFE, buf[22 + 7 + 12]);
    TEST_ASSERT_EQUAL_HEX8(0xFF, buf[22 + 7 + 13]);
    TEST_ASSERT_EQUAL_HEX8(0xEF, buf[22 + 31]);
    TEST_ASSERT_EQUAL_HEX8(0xBE, buf[22 + 32]);
    TEST_ASSERT_EQUAL_HEX8(78, buf[22 + 33]);
}

/* A datagram cut after each byte in turn (in an exact-size heap copy, so ASan sees any
 * over-read) never decodes; it is TRUNCATED. */
static void test_reader_cut_after_each_byte_is_truncated(void)
{
    for (unsigned m = 0; m < TG_MSG_COUNT; m++) {
        tg_frame_t f, out;
        uint8_t buf[TG_MAX_FRAME_BYTES];
        size_t len = 0;
        random_frame(&f, &tg_msg_descs[m], 1);
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
        for (size_t cut = 0; cut < len; cut++) {
            uint8_t *copy = (uint8_t *)malloc(cut ? cut : 1u);
            TEST_ASSERT_NOT_NULL(copy);
            memcpy(copy, buf, cut);
            TEST_ASSERT_EQUAL_INT_MESSAGE(TG_ERR_TRUNCATED, tg_decode_frame(copy, cut, key, TG_TABLE_HASH, &out),
                                          tg_msg_descs[m].name);
            free(copy);
        }
    }
}

/* Every single-bit change of a valid frame is rejected (and never decodes as something else). */
static void test_every_bit_flip_is_rejected(void)
{
    tg_frame_t f, out;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    random_frame(&f, tg_msg_desc(TG_MSG_LOAD_PRIMITIVE), 0);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    for (size_t i = 0; i < len; i++) {
        for (unsigned bit = 0; bit < 8u; bit++) {
            buf[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_NOT_EQUAL(TG_OK, tg_decode_frame(buf, len, key, TG_TABLE_HASH, &out));
            buf[i] ^= (uint8_t)(1u << bit);
        }
    }
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_decode_frame(buf, len, key, TG_TABLE_HASH, &out));
}

static void test_wrong_key_or_table_is_rejected(void)
{
    tg_frame_t f, out;
    uint8_t buf[TG_MAX_FRAME_BYTES], other[TG_KEY_BYTES];
    size_t len = 0;
    random_frame(&f, tg_msg_desc(TG_MSG_HEARTBEAT), 0);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    memcpy(other, key, sizeof other);
    other[31] ^= 1u;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_MAC, tg_decode_frame(buf, len, other, TG_TABLE_HASH, &out));
    TEST_ASSERT_EQUAL_INT(TG_ERR_TABLE_MISMATCH, tg_decode_frame(buf, len, key, TG_TABLE_HASH ^ 1u, &out));
    /* same table_tag, other high bits: only the MAC can tell (SPEC section 3) */
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_MAC, tg_decode_frame(buf, len, key, TG_TABLE_HASH ^ 0x10000u, &out));
}

/* Too small an output buffer fails with BUFFER_TOO_SMALL and writes nothing past its end. */
static void test_encode_into_too_small_buffer_fails_cleanly(void)
{
    tg_frame_t f;
    uint8_t buf[TG_MAX_FRAME_BYTES + 16];
    size_t need = 0, len = 12345u;
    random_frame(&f, tg_msg_desc(TG_MSG_CONFIG), 1);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_frame_size(&f, &need));
    for (size_t cap = 0; cap < need; cap++) {
        memset(buf, 0xA5, sizeof buf);
        TEST_ASSERT_EQUAL_INT(TG_ERR_BUFFER_TOO_SMALL, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, cap, &len));
        for (size_t i = cap; i < sizeof buf; i++) {
            TEST_ASSERT_EQUAL_HEX8(0xA5, buf[i]);
        }
        TEST_ASSERT_EQUAL_UINT(12345u, len);
    }
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, need, &len));
    TEST_ASSERT_EQUAL_UINT(need, len);
}

static void test_encode_rejects_what_the_decoder_would(void)
{
    tg_frame_t f;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    tg_frame_clear(&f, 200u);
    TEST_ASSERT_EQUAL_INT(TG_ERR_UNKNOWN_TYPE, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    tg_frame_clear(&f, TG_MSG_ARM);
    f.header.flags = 0x08u;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    tg_frame_clear(&f, TG_MSG_LOAD_PRIMITIVE);
    f.msg.load_primitive.steps_count = TG_LOAD_PRIMITIVE_STEPS_MAX + 1u;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    tg_frame_clear(&f, TG_MSG_LOG);
    f.msg.log.text_len = TG_LOG_TEXT_MAX + 1u;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_frame_size(&f, &len));
}

/* The firmware sizes its buffers on these: a telemetry frame fits 64 bytes, a 16-step
 * LOAD_PRIMITIVE fits the 256-byte frame limit. */
static void test_frame_size_limits(void)
{
    tg_frame_t f;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    random_frame(&f, tg_msg_desc(TG_MSG_TELEMETRY), 1);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_LESS_OR_EQUAL(64, len);
    TEST_ASSERT_LESS_OR_EQUAL(64, TG_TELEMETRY_MAX_FRAME_BYTES);
    random_frame(&f, tg_msg_desc(TG_MSG_LOAD_PRIMITIVE), 1);
    TEST_ASSERT_EQUAL_UINT(16, f.msg.load_primitive.steps_count);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len));
    TEST_ASSERT_LESS_OR_EQUAL(256, len);
    TEST_ASSERT_EQUAL_UINT(TG_LOAD_PRIMITIVE_MAX_FRAME_BYTES, len);
}

/* A prepared key (tg_key_init) encodes and decodes exactly as the raw key does. */
static void test_prepared_key_matches_raw_key(void)
{
    tg_key_t prepared;
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_key_init(&prepared, NULL));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_key_init(&prepared, key));
    for (unsigned m = 0; m < TG_MSG_COUNT; m++) {
        tg_frame_t f, out;
        uint8_t a[TG_MAX_FRAME_BYTES], b[TG_MAX_FRAME_BYTES];
        size_t la = 0, lb = 0;
        random_frame(&f, &tg_msg_descs[m], 0);
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame(&f, key, TG_TABLE_HASH, a, sizeof a, &la));
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_encode_frame_prepared(&f, &prepared, TG_TABLE_HASH, b, sizeof b, &lb));
        TEST_ASSERT_EQUAL_UINT(la, lb);
        TEST_ASSERT_EQUAL_MEMORY(a, b, la);
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_decode_frame_prepared(a, la, &prepared, TG_TABLE_HASH, &out));
        a[la - 1u] ^= 4u;
        TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_MAC, tg_decode_frame_prepared(a, la, &prepared, TG_TABLE_HASH, &out));
    }
}

static void test_names_round_trip(void)
{
    for (unsigned s = 0; s < TG_STATUS_COUNT; s++) {
        tg_status_t back = TG_OK;
        const char *name = tg_status_name((tg_status_t)s);
        TEST_ASSERT_NOT_NULL(name);
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_status_from_name(name, &back));
        TEST_ASSERT_EQUAL_INT(s, back);
    }
    TEST_ASSERT_EQUAL_STRING("BAD_MAC", tg_status_name(TG_ERR_BAD_MAC));
    TEST_ASSERT_NULL(tg_status_name((tg_status_t)TG_STATUS_COUNT));
    {
        tg_status_t back = TG_OK;
        TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_status_from_name("NOT_AN_ERROR", &back));
    }
    for (unsigned t = 0; t < 256u; t++) {
        const char *name = tg_msg_type_name((uint8_t)t);
        uint8_t back = 0;
        if (name == NULL) {
            TEST_ASSERT_NULL(tg_msg_desc((uint8_t)t));
            continue;
        }
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_msg_type_from_name(name, &back));
        TEST_ASSERT_EQUAL_UINT8(t, back);
    }
    TEST_ASSERT_EQUAL_STRING("TELEMETRY", tg_msg_type_name(TG_MSG_TELEMETRY));
    {
        uint8_t back = 0;
        TEST_ASSERT_EQUAL_INT(TG_ERR_UNKNOWN_TYPE, tg_msg_type_from_name("TELEMETRYX", &back));
    }
}

int main(void)
{
    (void)UNITY_BEGIN();
    RUN_TEST(test_round_trip_every_message_type);
    RUN_TEST(test_telemetry_wire_layout);
    RUN_TEST(test_reader_cut_after_each_byte_is_truncated);
    RUN_TEST(test_every_bit_flip_is_rejected);
    RUN_TEST(test_wrong_key_or_table_is_rejected);
    RUN_TEST(test_encode_into_too_small_buffer_fails_cleanly);
    RUN_TEST(test_encode_rejects_what_the_decoder_would);
    RUN_TEST(test_frame_size_limits);
    RUN_TEST(test_prepared_key_matches_raw_key);
    RUN_TEST(test_names_round_trip);
    return UNITY_END();
}
