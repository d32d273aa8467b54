/*
 * BLAKE2s (protocol/c/src/tg_blake2s.c) against published vectors:
 *   - RFC 7693 Appendix B: BLAKE2s-256("abc") = 508c5e8c...86675982
 *   - the BLAKE2 reference keyed KAT (blake2-kat.h / https://blake2.net/blake2s-test.txt):
 *     key = 00 01 .. 1f, input = the first i bytes of 00 01 02 .., digest 32 bytes; entries
 *     0, 1 and 255 as published there, the block-boundary entries 63, 64, 65 from the same
 *     table (values cross-checked with Python hashlib.blake2s)
 *   - digest length 8 with the test key (what the frame MAC uses), from Python hashlib
 * and against hashlib again, for random inputs, in tests/python/protocol_c.
 */
#include <string.h>

#include "tg_blake2s.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static void hex_to_bytes(const char *hex, uint8_t *out, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned hi = (unsigned)(hex[2 * i] <= '9' ? hex[2 * i] - '0' : hex[2 * i] - 'a' + 10);
        unsigned lo = (unsigned)(hex[2 * i + 1] <= '9' ? hex[2 * i + 1] - '0' : hex[2 * i + 1] - 'a' + 10);
        out[i] = (uint8_t)((hi << 4) | lo);
    }
}

static uint8_t test_key[32];
static uint8_t kat_input[256];

static void fill_kat(void)
{
    for (unsigned i = 0; i < 32u; i++) {
        test_key[i] = (uint8_t)i;
    }
    for (unsigned i = 0; i < 256u; i++) {
        kat_input[i] = (uint8_t)i;
    }
}

static void test_rfc7693_abc(void)
{
    uint8_t expect[32], got[32];
    hex_to_bytes("508c5e8c327c14e2e1a72ba34eeb452f37458b209ed63a294d999b4c86675982", expect, 32);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(got, 32, NULL, 0, "abc", 3));
    TEST_ASSERT_EQUAL_MEMORY(expect, got, 32);
}

static void check_kat(size_t len, const char *hex)
{
    uint8_t expect[32], got[32];
    hex_to_bytes(hex, expect, 32);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(got, 32, test_key, 32, kat_input, len));
    TEST_ASSERT_EQUAL_MEMORY_MESSAGE(expect, got, 32, hex);
}

static void test_keyed_kat(void)
{
    fill_kat();
    check_kat(0, "48a8997da407876b3d79c0d92325ad3b89cbb754d86ab71aee047ad345fd2c49");
    check_kat(1, "40d15fee7c328830166ac3f918650f807e7e01e177258cdc0a39b11f598066f1");
    check_kat(63, "c65382513f07460da39833cb666c5ed82e61b9e998f4b0c4287cee56c3cc9bcd");
    check_kat(64, "8975b0577fd35566d750b362b0897a26c399136df07bababbde6203ff2954ed4");
    check_kat(65, "21fe0ceb0052be7fb0f004187cacd7de67fa6eb0938d927677f2398c132317a8");
    check_kat(255, "3fb735061abc519dfe979e54c1ee5bfad0a9d858b3315bad34bde999efd724dd");
}

/* digest_len is in the parameter block: BLAKE2s-64 is not the first 8 bytes of BLAKE2s-256. */
static void test_digest_len_8_is_not_truncation(void)
{
    uint8_t expect[8], got[8], full[32];
    fill_kat();
    hex_to_bytes("b2c4b44381d30ac8", expect, 8);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(got, 8, test_key, 32, "abc", 3));
    TEST_ASSERT_EQUAL_MEMORY(expect, got, 8);
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(full, 32, test_key, 32, "abc", 3));
    TEST_ASSERT_TRUE(memcmp(full, got, 8) != 0);
}

/* Feeding the input in pieces of every size gives the one-shot digest (buffering across blocks). */
static void test_incremental_equals_one_shot(void)
{
    uint8_t one[32], inc[32];
    fill_kat();
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(one, 32, test_key, 32, kat_input, 200));
    for (size_t piece = 1; piece <= 130u; piece++) {
        tg_blake2s_t s;
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_init(&s, 32, test_key, 32));
        for (size_t off = 0; off < 200u; off += piece) {
            size_t n = 200u - off < piece ? 200u - off : piece;
            TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_update(&s, kat_input + off, n));
        }
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_final(&s, inc, sizeof inc));
        TEST_ASSERT_EQUAL_MEMORY(one, inc, 32);
    }
}

static void test_bad_arguments_are_errors(void)
{
    tg_blake2s_t s;
    uint8_t out[32];
    fill_kat();
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_init(&s, 0, NULL, 0));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_init(&s, 33, NULL, 0));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_init(&s, 32, test_key, 33));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_init(&s, 32, NULL, 4));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_init(&s, 16, test_key, 32));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BUFFER_TOO_SMALL, tg_blake2s_final(&s, out, 15));
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_final(&s, out, 16));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_update(&s, "x", 1));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_final(&s, out, 16));
}

/* A prekeyed start gives the same digest as a keyed init, for every message length 1..200;
 * an empty message cannot be finished from a prekeyed state (the key block is then the last). */
static void test_prekeyed_equals_keyed(void)
{
    tg_blake2s_prekeyed_t pk;
    fill_kat();
    TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_prekey(&pk, 8, test_key, 32));
    for (size_t len = 1; len <= 200u; len++) {
        uint8_t a[8], b[8];
        tg_blake2s_t s;
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s(a, 8, test_key, 32, kat_input, len));
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_init_prekeyed(&s, &pk));
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_update(&s, kat_input, len));
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_final(&s, b, sizeof b));
        TEST_ASSERT_EQUAL_MEMORY(a, b, 8);
    }
    {
        tg_blake2s_t s;
        uint8_t out[8];
        TEST_ASSERT_EQUAL_INT(TG_OK, tg_blake2s_init_prekeyed(&s, &pk));
        TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_final(&s, out, sizeof out));
    }
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_prekey(&pk, 8, test_key, 0));
    TEST_ASSERT_EQUAL_INT(TG_ERR_BAD_FIELD, tg_blake2s_prekey(&pk, 0, test_key, 32));
}

int main(void)
{
    (void)UNITY_BEGIN();
    RUN_TEST(test_rfc7693_abc);
    RUN_TEST(test_keyed_kat);
    RUN_TEST(test_digest_len_8_is_not_truncation);
    RUN_TEST(test_incremental_equals_one_shot);
    RUN_TEST(test_bad_arguments_are_errors);
    RUN_TEST(test_prekeyed_equals_keyed);
    return UNITY_END();
}
