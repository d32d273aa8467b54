/*
 * tg_blake2s.h: BLAKE2s (RFC 7693), keyed, with any digest length 1..32 bytes.
 *
 * Written here from RFC 7693 (sections 2.1-3.3 and Appendix C) because the frame MAC must run on
 * the SAMD21 with no heap and no library we can link there. The digest length is part of the
 * parameter block, so BLAKE2s with digest_len 8 is not a truncated BLAKE2s-256.
 * Checked against RFC 7693 Appendix B ("abc"), the BLAKE2 reference keyed KAT and Python hashlib
 * (tests/firmware/test_protocol_blake2s, tests/python/protocol_c).
 */
#ifndef TG_BLAKE2S_H
#define TG_BLAKE2S_H

#include <stddef.h>
#include <stdint.h>

#include "tg_proto_gen.h" /* tg_status_t */

#ifdef __cplusplus
extern "C" {
#endif

#define TG_BLAKE2S_BLOCK_BYTES 64u
#define TG_BLAKE2S_MAX_DIGEST_BYTES 32u
#define TG_BLAKE2S_MAX_KEY_BYTES 32u

typedef struct tg_blake2s_state {
    uint32_t h[8];                       /* chained state */
    uint32_t t[2];                       /* total bytes compressed, 64-bit counter as two words */
    uint8_t buf[TG_BLAKE2S_BLOCK_BYTES]; /* pending input (the last block is held back) */
    uint8_t buf_len;                     /* bytes pending in buf, 0..64 */
    uint8_t digest_len;                  /* 1..32 */
    uint8_t finished;                    /* 1 after tg_blake2s_final: further use is an error */
    uint8_t prekeyed;                    /* started by tg_blake2s_init_prekeyed: the message must not be empty */
} tg_blake2s_t;

/* The state after a keyed hash has absorbed its key block: computed once per key, it saves one
 * compression (about half the cost of a frame MAC) on every message hashed with that key. */
typedef struct tg_blake2s_prekeyed {
    uint32_t h[8];
    uint8_t digest_len;
} tg_blake2s_prekeyed_t;

/* Starts a hash of digest_len bytes (1..32) with key[0 .. key_len), key_len 0..32 (0: unkeyed,
 * key may be NULL). TG_ERR_BAD_FIELD for lengths out of range. */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s_init(tg_blake2s_t *s, size_t digest_len,
                                                                const void *key, size_t key_len);
/* Absorbs in[0 .. len). TG_ERR_BAD_FIELD after final (or on an uninitialised state). */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s_update(tg_blake2s_t *s, const void *in, size_t len);
/* Writes the digest (digest_len bytes) to out; out_cap must be >= digest_len
 * (TG_ERR_BUFFER_TOO_SMALL otherwise). The state is then finished. */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s_final(tg_blake2s_t *s, void *out, size_t out_cap);
/* Absorbs the key block of a keyed hash of digest_len bytes (1..32) with key_len 1..32 bytes.
 * TG_ERR_BAD_FIELD for lengths out of range. */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s_prekey(tg_blake2s_prekeyed_t *pk, size_t digest_len,
                                                                  const void *key, size_t key_len);
/* Starts a hash from a prekeyed state: then update / final as after tg_blake2s_init with the same key
 * and digest length, except that the message must not be empty (final returns TG_ERR_BAD_FIELD). */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s_init_prekeyed(tg_blake2s_t *s,
                                                                         const tg_blake2s_prekeyed_t *pk);
/* One-shot: init, update, final. */
__attribute__((warn_unused_result)) tg_status_t tg_blake2s(void *out, size_t digest_len, const void *key,
                                                           size_t key_len, const void *in, size_t in_len);

#ifdef __cplusplus
}
#endif
#endif /* TG_BLAKE2S_H */
