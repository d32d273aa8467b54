/*
 * tg_proto.h: the public API of the tensegrity strut protocol's C codec (protocol/SPEC.md).
 *
 * What the firmware and host tools include. C99, no heap, no double, fixed buffers, explicit
 * lengths. Every function that can fail returns a tg_status_t (names = messages.json
 * "codec_errors", TG_OK or TG_ERR_<NAME>) that the compiler makes you look at (warn_unused_result).
 *
 *   tg_proto_gen.h   generated from messages.json by protocol/tools/gen_c.py: constants, enums,
 *                    one struct per message (tg_msg_telemetry_t, ...), the tg_msg_t union
 *   tg_proto.h       this file: frame struct, encode / decode / replay guard / receiver, helpers
 *   tg_blake2s.h     BLAKE2s (RFC 7693), used for the frame MAC
 *   tg_proto_desc.h  the descriptor tables the codec is driven by (for tools that walk fields)
 *
 * Security model (which bytes are untrusted, what the decoder guarantees): see
 * protocol/c/README.md, "Security model". In short, every byte given to tg_decode_frame is
 * untrusted; the decoder never reads outside [buf, buf + len), never writes outside *out, and
 * returns TG_OK only for a frame whose MAC verified under the caller's key and table hash.
 */
#ifndef TG_PROTO_H
#define TG_PROTO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "tg_blake2s.h"
#include "tg_proto_gen.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__) || defined(__clang__)
#define TG_WUR __attribute__((warn_unused_result))
#else
#define TG_WUR
#endif

/* ---- frame ------------------------------------------------------------------------------- */

/* The header fields a sender chooses (SPEC section 1). magic, version, table_tag and payload_len
 * are implied: the encoder writes them, the decoder checks them. */
typedef struct tg_header {
    uint8_t type;      /* message id, tg_msg_type_t (TG_MSG_TELEMETRY, ...) */
    uint8_t src;       /* sending node: TG_NODE_BASE, TG_NODE_STRUT0..2 */
    uint8_t dst;       /* destination node, TG_NODE_ALL_STRUTS for a broadcast */
    uint16_t seq;      /* sender's sequence number (wraps; compare with tg_seq_newer) */
    uint16_t ack_seq;  /* highest seq received from dst; valid when flags has TG_FLAG_ACK_VALID */
    uint8_t flags;     /* TG_FLAG_ACK_REQ | TG_FLAG_RETRY | TG_FLAG_ACK_VALID; other bits 0 */
    uint32_t boot_id;  /* sender's boot id (strictly increases across restarts) */
    uint32_t counter;  /* sender's frame counter in this boot (starts at 1, +1 per frame) */
} tg_header_t;

/* A whole frame: the header and the message selected by header.type. */
typedef struct tg_frame {
    tg_header_t header;
    tg_msg_t msg; /* msg.telemetry when header.type == TG_MSG_TELEMETRY, ... */
} tg_frame_t;

/* Zeroes *frame and sets header.type (convenience before filling the message fields). */
void tg_frame_clear(tg_frame_t *frame, uint8_t type);

/* ---- keys ------------------------------------------------------------------------------- */

/* A robot key prepared for frame MACs: BLAKE2s-64's state after the key block. Prepare it once
 * (tg_key_init) and use the *_prepared calls: every MAC then costs one BLAKE2s compression less
 * (about a quarter of a TELEMETRY decode on the SAMD21). The receiver does this by itself. */
typedef struct tg_key {
    tg_blake2s_prekeyed_t mac;
} tg_key_t;

/* Prepares key (TG_KEY_BYTES bytes). TG_ERR_BAD_FIELD when either pointer is NULL. */
TG_WUR tg_status_t tg_key_init(tg_key_t *prepared, const uint8_t key[TG_KEY_BYTES]);

/* ---- encode ------------------------------------------------------------------------------ */

/* Sizing pass: the frame's size on the wire (30 + payload bytes) without writing anything.
 * Errors: TG_ERR_UNKNOWN_TYPE (header.type not in the table), TG_ERR_BAD_FIELD (reserved flag
 * bit set, or a struct / bytes count above its max). */
TG_WUR tg_status_t tg_frame_size(const tg_frame_t *frame, size_t *size_out);

/* Encodes *frame into out[0 .. cap), MAC'd with key (TG_KEY_BYTES bytes) and table_hash
 * (normally TG_TABLE_HASH). On TG_OK *len_out is the frame's length. Errors: those of
 * tg_frame_size, and TG_ERR_BUFFER_TOO_SMALL when cap is less than the frame's size (then
 * nothing is written past cap; out's content is unspecified). */
TG_WUR tg_status_t tg_encode_frame(const tg_frame_t *frame, const uint8_t key[TG_KEY_BYTES],
                                   uint32_t table_hash, uint8_t *out, size_t cap, size_t *len_out);

/* tg_encode_frame with a prepared key. */
TG_WUR tg_status_t tg_encode_frame_prepared(const tg_frame_t *frame, const tg_key_t *key, uint32_t table_hash,
                                            uint8_t *out, size_t cap, size_t *len_out);

/* ---- decode (SPEC section 2, steps 1-8) -------------------------------------------------- */

/* Decodes the datagram buf[0 .. len) received by a node built with table_hash (normally
 * TG_TABLE_HASH), checking in the SPEC's order: TRUNCATED, BAD_MAGIC, BAD_VERSION,
 * TABLE_MISMATCH, TRUNCATED / LENGTH_MISMATCH, BAD_MAC (constant-time compare), UNKNOWN_TYPE,
 * LENGTH_MISMATCH / BAD_FIELD. Returns the first failure. On TG_OK *out holds the frame (unused
 * union bytes and array elements past a count are zero). On failure *out is unspecified and must
 * not be acted on. Step 9 (replay) is tg_replay_check / tg_replay_accept, or use tg_receive. */
TG_WUR tg_status_t tg_decode_frame(const uint8_t *buf, size_t len, const uint8_t key[TG_KEY_BYTES],
                                   uint32_t table_hash, tg_frame_t *out);

/* tg_decode_frame with a prepared key. */
TG_WUR tg_status_t tg_decode_frame_prepared(const uint8_t *buf, size_t len, const tg_key_t *key, uint32_t table_hash,
                                            tg_frame_t *out);

/* ---- replay guard (SPEC section 4, decode step 9) ---------------------------------------- */

/* Per source node, the newest (boot_id, counter) accepted. Nodes 0..TG_REPLAY_NODES-1. */
#define TG_REPLAY_NODES 16u
typedef struct tg_replay_guard {
    uint32_t boot_id[TG_REPLAY_NODES];
    uint32_t counter[TG_REPLAY_NODES];
    uint16_t seen; /* bit n: something was accepted from node n */
} tg_replay_guard_t;

/* A fresh guard: accepts the first frame from every node. */
void tg_replay_init(tg_replay_guard_t *guard);

/* TG_OK when a frame with this header would be accepted: the node's first frame, or boot_id
 * greater than the last accepted, or equal with a greater counter. TG_ERR_REPLAY otherwise, and
 * for a src outside 0..TG_REPLAY_NODES-1. Changes nothing. */
TG_WUR tg_status_t tg_replay_check(const tg_replay_guard_t *guard, const tg_header_t *header);

/* tg_replay_check, and on TG_OK records (boot_id, counter) as the newest from header->src.
 * Call only for a frame tg_decode_frame returned TG_OK for. */
TG_WUR tg_status_t tg_replay_accept(tg_replay_guard_t *guard, const tg_header_t *header);

/* ---- receiver: steps 1-9 in one call, with failure counters ----------------------------- */

typedef struct tg_receiver {
    uint8_t key[TG_KEY_BYTES];
    tg_key_t prepared_key; /* key, prepared by tg_receiver_init */
    uint32_t table_hash;
    tg_replay_guard_t guard;
    uint32_t counts[TG_STATUS_COUNT]; /* counts[TG_OK]: frames accepted; counts[e]: failures e */
} tg_receiver_t;

/* Copies and prepares the key; a fresh replay guard; counters zero. TG_ERR_BAD_FIELD when key is NULL. */
TG_WUR tg_status_t tg_receiver_init(tg_receiver_t *rx, const uint8_t key[TG_KEY_BYTES], uint32_t table_hash);

/* tg_decode_frame (with the prepared key), then tg_replay_accept; counts the outcome.
 * TG_OK: *out may be acted on. */
TG_WUR tg_status_t tg_receive(tg_receiver_t *rx, const uint8_t *buf, size_t len, tg_frame_t *out);

/* ---- sequence numbers (SPEC section 5, RFC 1982 serial arithmetic on 16 bits) ------------ */

/* Signed distance a - b in -32768..32767 (a is newer than b when it is > 0). */
static inline int32_t tg_seq_diff(uint16_t a, uint16_t b)
{
    uint16_t d = (uint16_t)(a - b);
    return d < 0x8000u ? (int32_t)d : (int32_t)d - 65536;
}

/* true when a is newer than b: (int16_t)(a - b) > 0. */
static inline bool tg_seq_newer(uint16_t a, uint16_t b) { return tg_seq_diff(a, b) > 0; }

/* ---- names <-> codes --------------------------------------------------------------------- */

/* "BAD_MAC" for TG_ERR_BAD_MAC, "OK" for TG_OK; NULL for a value outside the table. */
const char *tg_status_name(tg_status_t status);
/* TG_OK and *out set when name is a codec_errors name; TG_ERR_BAD_FIELD otherwise. */
TG_WUR tg_status_t tg_status_from_name(const char *name, tg_status_t *out);
/* "TELEMETRY" for TG_MSG_TELEMETRY; NULL for an id not in the table. */
const char *tg_msg_type_name(uint8_t type);
/* TG_OK and *out set when name is a message name; TG_ERR_UNKNOWN_TYPE otherwise. */
TG_WUR tg_status_t tg_msg_type_from_name(const char *name, uint8_t *out);

#ifdef __cplusplus
}
#endif
#endif /* TG_PROTO_H */
