/*
 * BLAKE2s, written from RFC 7693 (M-J. Saarinen, J-P. Aumasson, "The BLAKE2 Cryptographic Hash
 * and Message Authentication Code (MAC)", 2015): the IV of section 2.6 and SIGMA of section 2.7, G of
 * section 3.1, F of section 3.2, the keyed init / update / final of section 3.3 and Appendix C.
 * Hand-written because the SAMD21 firmware links it and no library for it can be linked there
 * (no heap, no OS). Portable C99, 32-bit arithmetic only, byte-order independent.
 */
#include "tg_blake2s.h"

#include <string.h>

static const uint32_t tg_b2s_iv[8] = {0x6A09E667u, 0xBB67AE85u, 0x3C6EF372u, 0xA54FF53Au,
                                      0x510E527Fu, 0x9B05688Cu, 0x1F83D9ABu, 0x5BE0CD19u};

static const uint8_t tg_b2s_sigma[10][16] = {
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15},
    {14, 10, 4, 8, 9, 15, 13, 6, 1, 12, 0, 2, 11, 7, 5, 3},
    {11, 8, 12, 0, 5, 2, 15, 13, 10, 14, 3, 6, 7, 1, 9, 4},
    {7, 9, 3, 1, 13, 12, 11, 14, 2, 6, 5, 10, 4, 0, 15, 8},
    {9, 0, 5, 7, 2, 4, 10, 15, 14, 1, 11, 12, 6, 8, 3, 13},
    {2, 12, 6, 10, 0, 11, 8, 3, 4, 13, 7, 5, 15, 14, 1, 9},
    {12, 5, 1, 15, 14, 13, 4, 10, 0, 7, 6, 3, 9, 2, 8, 11},
    {13, 11, 7, 14, 12, 1, 3, 9, 5, 0, 15, 4, 8, 6, 2, 10},
    {6, 15, 14, 9, 11, 3, 0, 8, 12, 2, 13, 7, 1, 4, 10, 5},
    {10, 2, 8, 4, 7, 6, 1, 5, 15, 11, 9, 14, 3, 12, 13, 0},
};

static uint32_t tg_rotr32(uint32_t x, unsigned n) { return (x >> n) | (x << (32u - n)); }

static uint32_t tg_load32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* RFC 7693 section 3.1: the mixing function G with rotations (R1..R4) = (16, 12, 8, 7). */
#define TG_B2S_G(a, b, c, d, x, y)            \
    do {                                      \
        v[a] = v[a] + v[b] + (x);             \
        v[d] = tg_rotr32(v[d] ^ v[a], 16u);   \
        v[c] = v[c] + v[d];                   \
        v[b] = tg_rotr32(v[b] ^ v[c], 12u);   \
        v[a] = v[a] + v[b] + (y);             \
        v[d] = tg_rotr32(v[d] ^ v[a], 8u);    \
        v[c] = v[c] + v[d];                   \
        v[b] = tg_rotr32(v[b] ^ v[c], 7u);    \
    } while (0)

/* RFC 7693 section 3.2: the compression function F, 10 rounds. last: final block flag. */
static void tg_b2s_compress(tg_blake2s_t *s, const uint8_t block[TG_BLAKE2S_BLOCK_BYTES], int last)
{
    uint32_t m[16];
    uint32_t v[16];
    for (unsigned i = 0; i < 16u; i++) {
        m[i] = tg_load32(block + 4u * i);
    }
    for (unsigned i = 0; i < 8u; i++) {
        v[i] = s->h[i];
        v[i + 8u] = tg_b2s_iv[i];
    }
    v[12] ^= s->t[0];
    v[13] ^= s->t[1];
    if (last) {
        v[14] = ~v[14];
    }
    for (unsigned r = 0; r < 10u; r++) {
        const uint8_t *sg = tg_b2s_sigma[r];
        TG_B2S_G(0, 4, 8, 12, m[sg[0]], m[sg[1]]);
        TG_B2S_G(1, 5, 9, 13, m[sg[2]], m[sg[3]]);
        TG_B2S_G(2, 6, 10, 14, m[sg[4]], m[sg[5]]);
        TG_B2S_G(3, 7, 11, 15, m[sg[6]], m[sg[7]]);
        TG_B2S_G(0, 5, 10, 15, m[sg[8]], m[sg[9]]);
        TG_B2S_G(1, 6, 11, 12, m[sg[10]], m[sg[11]]);
        TG_B2S_G(2, 7, 8, 13, m[sg[12]], m[sg[13]]);
        TG_B2S_G(3, 4, 9, 14, m[sg[14]], m[sg[15]]);
    }
    for (unsigned i = 0; i < 8u; i++) {
        s->h[i] ^= v[i] ^ v[i + 8u];
    }
}

static void tg_b2s_count(tg_blake2s_t *s, uint32_t n)
{
    s->t[0] += n;
    if (s->t[0] < n) {
        s->t[1]++;
    }
}

tg_status_t tg_blake2s_init(tg_blake2s_t *s, size_t digest_len, const void *key, size_t key_len)
{
    if (s == NULL || digest_len < 1u || digest_len > TG_BLAKE2S_MAX_DIGEST_BYTES ||
        key_len > TG_BLAKE2S_MAX_KEY_BYTES || (key_len > 0u && key == NULL)) {
        return TG_ERR_BAD_FIELD;
    }
    memset(s, 0, sizeof(*s));
    for (unsigned i = 0; i < 8u; i++) {
        s->h[i] = tg_b2s_iv[i];
    }
    /* parameter block word 0: digest length, key length, fanout 1, depth 1 (RFC 7693 2.5) */
    s->h[0] ^= 0x01010000u ^ ((uint32_t)key_len << 8) ^ (uint32_t)digest_len;
    s->digest_len = (uint8_t)digest_len;
    if (key_len > 0u) {
        /* the key, zero-padded to a whole block, is the first block (RFC 7693 3.3) */
        memcpy(s->buf, key, key_len);
        s->buf_len = TG_BLAKE2S_BLOCK_BYTES;
    }
    return TG_OK;
}

tg_status_t tg_blake2s_prekey(tg_blake2s_prekeyed_t *pk, size_t digest_len, const void *key, size_t key_len)
{
    tg_blake2s_t s;
    tg_status_t st;
    if (pk == NULL || key_len < 1u) {
        return TG_ERR_BAD_FIELD;
    }
    st = tg_blake2s_init(&s, digest_len, key, key_len);
    if (st != TG_OK) {
        return st;
    }
    /* exactly what update does when the first message byte arrives: the key block is not the last */
    tg_b2s_count(&s, TG_BLAKE2S_BLOCK_BYTES);
    tg_b2s_compress(&s, s.buf, 0);
    memcpy(pk->h, s.h, sizeof pk->h);
    pk->digest_len = s.digest_len;
    memset(&s, 0, sizeof s); /* the key was in s.buf */
    return TG_OK;
}

tg_status_t tg_blake2s_init_prekeyed(tg_blake2s_t *s, const tg_blake2s_prekeyed_t *pk)
{
    if (s == NULL || pk == NULL || pk->digest_len < 1u || pk->digest_len > TG_BLAKE2S_MAX_DIGEST_BYTES) {
        return TG_ERR_BAD_FIELD;
    }
    memcpy(s->h, pk->h, sizeof s->h);
    s->t[0] = TG_BLAKE2S_BLOCK_BYTES;
    s->t[1] = 0;
    s->buf_len = 0;
    s->digest_len = pk->digest_len;
    s->finished = 0;
    s->prekeyed = 1;
    return TG_OK;
}

tg_status_t tg_blake2s_update(tg_blake2s_t *s, const void *in, size_t len)
{
    const uint8_t *p = (const uint8_t *)in;
    if (s == NULL || s->digest_len == 0u || s->finished || (len > 0u && in == NULL)) {
        return TG_ERR_BAD_FIELD;
    }
    while (len > 0u) {
        if (s->buf_len == TG_BLAKE2S_BLOCK_BYTES) {
            /* more input follows, so the held-back block is not the last one */
            tg_b2s_count(s, TG_BLAKE2S_BLOCK_BYTES);
            tg_b2s_compress(s, s->buf, 0);
            s->buf_len = 0;
        }
        size_t take = TG_BLAKE2S_BLOCK_BYTES - s->buf_len;
        if (take > len) {
            take = len;
        }
        memcpy(s->buf + s->buf_len, p, take);
        s->buf_len = (uint8_t)(s->buf_len + take);
        p += take;
        len -= take;
    }
    return TG_OK;
}

tg_status_t tg_blake2s_final(tg_blake2s_t *s, void *out, size_t out_cap)
{
    uint8_t *o = (uint8_t *)out;
    if (s == NULL || s->digest_len == 0u || s->finished || out == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    if (out_cap < s->digest_len) {
        return TG_ERR_BUFFER_TOO_SMALL;
    }
    if (s->prekeyed && s->t[0] == TG_BLAKE2S_BLOCK_BYTES && s->t[1] == 0u && s->buf_len == 0u) {
        return TG_ERR_BAD_FIELD; /* empty message: the key block would have had to be the last block */
    }
    tg_b2s_count(s, s->buf_len);
    memset(s->buf + s->buf_len, 0, TG_BLAKE2S_BLOCK_BYTES - s->buf_len);
    tg_b2s_compress(s, s->buf, 1);
    for (unsigned i = 0; i < s->digest_len; i++) {
        o[i] = (uint8_t)(s->h[i >> 2] >> (8u * (i & 3u)));
    }
    s->finished = 1;
    return TG_OK;
}

tg_status_t tg_blake2s(void *out, size_t digest_len, const void *key, size_t key_len, const void *in, size_t in_len)
{
    tg_blake2s_t s;
    tg_status_t st = tg_blake2s_init(&s, digest_len, key, key_len);
    if (st == TG_OK) {
        st = tg_blake2s_update(&s, in, in_len);
    }
    if (st == TG_OK) {
        st = tg_blake2s_final(&s, out, digest_len);
    }
    return st;
}
