/*
 * Every golden vector of protocol/vectors/vectors.json (made by the Python codec), embedded by
 * protocol/tools/gen_c.py into vectors_gen.h, through the C codec:
 *   valid:   decodes, to the header recorded in FRAME_JSON; the recorded frame encodes to exactly
 *            the vector's bytes; decode then encode gives the bytes back; the sizing pass agrees
 *   invalid: a fresh receiver (replay guard included) accepts the preceded_by frames, then
 *            rejects the vector with the recorded error code
 */
#include <stdio.h>
#include <string.h>

#include "tg_proto.h"
#include "unity.h"
#include "vectors_gen.h"

void setUp(void) {}
void tearDown(void) {}

static void test_vector_table_hash_is_ours(void) { TEST_ASSERT_EQUAL_HEX32(TG_TABLE_HASH, TGV_TABLE_HASH); }

static void test_valid_vectors_decode_and_encode_byte_exact(void)
{
    for (size_t i = 0; i < TGV_N_VALID; i++) {
        const tgv_valid_t *v = &tgv_valid[i];
        tg_frame_t got;
        uint8_t out[TG_MAX_FRAME_BYTES];
        size_t len = 0, size = 0;
        TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_decode_frame(v->bytes, v->len, tgv_key, TGV_TABLE_HASH, &got),
                                      v->name);
        TEST_ASSERT_EQUAL_UINT8_MESSAGE(v->frame.header.type, got.header.type, v->name);
        TEST_ASSERT_EQUAL_UINT8_MESSAGE(v->frame.header.src, got.header.src, v->name);
        TEST_ASSERT_EQUAL_UINT8_MESSAGE(v->frame.header.dst, got.header.dst, v->name);
        TEST_ASSERT_EQUAL_UINT16_MESSAGE(v->frame.header.seq, got.header.seq, v->name);
        TEST_ASSERT_EQUAL_UINT16_MESSAGE(v->frame.header.ack_seq, got.header.ack_seq, v->name);
        TEST_ASSERT_EQUAL_UINT8_MESSAGE(v->frame.header.flags, got.header.flags, v->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->frame.header.boot_id, got.header.boot_id, v->name);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(v->frame.header.counter, got.header.counter, v->name);
        /* the recorded frame (every field from FRAME_JSON) encodes to the vector's bytes */
        TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_encode_frame(&v->frame, tgv_key, TGV_TABLE_HASH, out, sizeof out, &len),
                                      v->name);
        TEST_ASSERT_EQUAL_UINT_MESSAGE(v->len, len, v->name);
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(v->bytes, out, v->len, v->name);
        /* and so does what we decoded: the decode lost nothing */
        memset(out, 0, sizeof out);
        TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_encode_frame(&got, tgv_key, TGV_TABLE_HASH, out, sizeof out, &len),
                                      v->name);
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(v->bytes, out, v->len, v->name);
        TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_frame_size(&got, &size), v->name);
        TEST_ASSERT_EQUAL_UINT_MESSAGE(v->len, size, v->name);
    }
}

static void test_every_message_type_has_a_valid_vector(void)
{
    for (uint8_t t = 0; t < 255u; t++) {
        int found = 0;
        if (tg_msg_type_name(t) == NULL) {
            continue;
        }
        for (size_t i = 0; i < TGV_N_VALID; i++) {
            found |= tgv_valid[i].frame.header.type == t;
        }
        TEST_ASSERT_TRUE_MESSAGE(found, tg_msg_type_name(t));
    }
}

static void test_invalid_vectors_fail_with_their_code(void)
{
    for (size_t i = 0; i < TGV_N_INVALID; i++) {
        const tgv_invalid_t *v = &tgv_invalid[i];
        tg_receiver_t rx;
        tg_frame_t f;
        char msg[200];
        uint32_t th = v->has_receiver_table_hash ? v->receiver_table_hash : TGV_TABLE_HASH;
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_receiver_init(&rx, tgv_key, th));
        for (size_t j = 0; j < v->n_preceded_by; j++) {
            snprintf(msg, sizeof msg, "%s: preceded_by[%u]", v->name, (unsigned)j);
            TEST_ASSERT_EQUAL_INT_MESSAGE(TG_OK, tg_receive(&rx, v->preceded_by[j].bytes, v->preceded_by[j].len, &f),
                                          msg);
        }
        snprintf(msg, sizeof msg, "%s: expected %s", v->name, tg_status_name(v->error));
        TEST_ASSERT_EQUAL_INT_MESSAGE(v->error, tg_receive(&rx, v->bytes, v->len, &f), msg);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(1u, rx.counts[v->error], msg);
    }
}

int main(void)
{
    (void)UNITY_BEGIN();
    RUN_TEST(test_vector_table_hash_is_ours);
    RUN_TEST(test_valid_vectors_decode_and_encode_byte_exact);
    RUN_TEST(test_every_message_type_has_a_valid_vector);
    RUN_TEST(test_invalid_vectors_fail_with_their_code);
    return UNITY_END();
}
