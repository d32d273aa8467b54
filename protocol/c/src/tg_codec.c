/*
 * The generic, table-driven frame codec (SPEC sections 1, 2 and 4): one encoder and one decoder
 * walk the descriptors generated from messages.json (tg_proto_tables.c); no message has its own
 * packing code. All I/O goes through a tg_cursor (limit checked before every byte, first error
 * sticks). Integers are assembled byte by byte, so the host's byte order does not matter.
 */
#include <string.h>

#include "tg_blake2s.h"
#include "tg_cursor.h"
#include "tg_proto.h"
#include "tg_proto_desc.h"

#define TG_OFF_MAGIC 0u
#define TG_OFF_VERSION 2u
#define TG_OFF_TYPE 3u
#define TG_OFF_TABLE_TAG 6u
#define TG_OFF_FLAGS 12u
#define TG_OFF_PAYLOAD_LEN 13u

uint8_t tg_field_scalar_bytes(uint8_t type)
{
    switch (type) {
    case TG_FT_U8:
    case TG_FT_I8:
        return 1u;
    case TG_FT_U16:
    case TG_FT_I16:
        return 2u;
    case TG_FT_U32:
    case TG_FT_I32:
    case TG_FT_F32:
        return 4u;
    default:
        return 0u;
    }
}

void tg_frame_clear(tg_frame_t *frame, uint8_t type)
{
    memset(frame, 0, sizeof(*frame));
    frame->header.type = type;
}

/* ---- scalars between the wire and C struct members ---------------------------------------
 * p always points at a member of the scalar's own C type (descriptor offsets come from offsetof
 * and records are sizeof apart), so typed access is aligned and alias-correct; it avoids a
 * memcpy call per field on the M0+. */

static uint32_t tg_scalar_load(const uint8_t *p, uint8_t type)
{
    const void *q = p;
    switch (type) {
    case TG_FT_U8: return *(const uint8_t *)q;
    case TG_FT_I8: return (uint32_t)(uint8_t) * (const int8_t *)q;
    case TG_FT_U16: return *(const uint16_t *)q;
    case TG_FT_I16: return (uint32_t)(uint16_t) * (const int16_t *)q;
    case TG_FT_U32: return *(const uint32_t *)q;
    case TG_FT_I32: return (uint32_t) * (const int32_t *)q;
    case TG_FT_F32: { uint32_t v; memcpy(&v, q, 4); return v; } /* the float's bits */
    default: return 0u;
    }
}

/* Two's complement from the low bits, without implementation-defined conversions. */
static int32_t tg_sign(uint32_t v, unsigned bits)
{
    uint32_t sign = 1u << (bits - 1u);
    uint32_t mag = v & (sign - 1u);
    return (v & sign) ? (int32_t)mag - (int32_t)(sign - 1u) - 1 : (int32_t)mag;
}

static void tg_scalar_store(uint8_t *p, uint8_t type, uint32_t v)
{
    void *q = p;
    switch (type) {
    case TG_FT_U8: *(uint8_t *)q = (uint8_t)v; break;
    case TG_FT_I8: *(int8_t *)q = (int8_t)tg_sign(v, 8); break;
    case TG_FT_U16: *(uint16_t *)q = (uint16_t)v; break;
    case TG_FT_I16: *(int16_t *)q = (int16_t)tg_sign(v, 16); break;
    case TG_FT_U32: *(uint32_t *)q = v; break;
    case TG_FT_I32: *(int32_t *)q = tg_sign(v, 32); break;
    case TG_FT_F32: memcpy(q, &v, 4); break; /* the float's bits */
    default: break;
    }
}

/* ---- the field walker: one function per direction, driven by the descriptors ------------ */

static void tg_put_fields(tg_cursor_t *c, const tg_field_desc_t *fields, uint8_t n, const uint8_t *base)
{
    for (uint8_t i = 0; i < n && c->status == TG_OK; i++) {
        const tg_field_desc_t *f = &fields[i];
        if (f->type == TG_FT_STRUCT || f->type == TG_FT_BYTES) {
            uint8_t count = base[f->len_offset];
            if (count > f->count) {
                tg_cur_fail(c, TG_ERR_BAD_FIELD);
                return;
            }
            tg_cur_put(c, count, 1u);
            if (f->type == TG_FT_BYTES) {
                tg_cur_put_bytes(c, base + f->offset, count);
            } else {
                for (uint8_t r = 0; r < count; r++) {
                    tg_put_fields(c, f->sub, f->nsub, base + f->offset + (size_t)r * f->elem_size);
                }
            }
        } else {
            uint8_t sz = tg_field_scalar_bytes(f->type);
            for (uint8_t k = 0; k < f->count; k++) {
                tg_cur_put(c, tg_scalar_load(base + f->offset + (size_t)k * sz, f->type), sz);
            }
        }
    }
}

static void tg_get_fields(tg_cursor_t *c, const tg_field_desc_t *fields, uint8_t n, uint8_t *base)
{
    for (uint8_t i = 0; i < n && c->status == TG_OK; i++) {
        const tg_field_desc_t *f = &fields[i];
        if (f->type == TG_FT_STRUCT || f->type == TG_FT_BYTES) {
            uint8_t count = (uint8_t)tg_cur_get(c, 1u);
            if (c->status != TG_OK) {
                return;
            }
            if (count > f->count) {
                tg_cur_fail(c, TG_ERR_BAD_FIELD);
                return;
            }
            base[f->len_offset] = count;
            if (f->type == TG_FT_BYTES) {
                tg_cur_get_bytes(c, base + f->offset, count);
            } else {
                for (uint8_t r = 0; r < count; r++) {
                    tg_get_fields(c, f->sub, f->nsub, base + f->offset + (size_t)r * f->elem_size);
                }
            }
        } else {
            uint8_t sz = tg_field_scalar_bytes(f->type);
            for (uint8_t k = 0; k < f->count; k++) {
                tg_scalar_store(base + f->offset + (size_t)k * sz, f->type, tg_cur_get(c, sz));
            }
        }
    }
}

/* ---- MAC (SPEC section 4) ---------------------------------------------------------------- */

/* mac = BLAKE2s(digest 8, key) over table_hash (LE u32) || frame[0 .. n), n >= 22 (never empty). */
static tg_status_t tg_mac(const tg_key_t *key, uint32_t table_hash, const uint8_t *frame, size_t n,
                          uint8_t mac[TG_MAC_BYTES])
{
    tg_blake2s_t s;
    uint8_t th[4] = {(uint8_t)table_hash, (uint8_t)(table_hash >> 8), (uint8_t)(table_hash >> 16),
                     (uint8_t)(table_hash >> 24)};
    tg_status_t st = tg_blake2s_init_prekeyed(&s, &key->mac);
    if (st == TG_OK) {
        st = tg_blake2s_update(&s, th, sizeof th);
    }
    if (st == TG_OK) {
        st = tg_blake2s_update(&s, frame, n);
    }
    if (st == TG_OK) {
        st = tg_blake2s_final(&s, mac, TG_MAC_BYTES);
    }
    return st;
}

tg_status_t tg_key_init(tg_key_t *prepared, const uint8_t key[TG_KEY_BYTES])
{
    if (prepared == NULL || key == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    return tg_blake2s_prekey(&prepared->mac, TG_MAC_BYTES, key, TG_KEY_BYTES);
}

/* ---- encode ------------------------------------------------------------------------------ */

/* Writes header + payload (not the MAC) through c; the sizing pass when c has no buffer. */
static void tg_put_frame(tg_cursor_t *c, const tg_frame_t *frame, const tg_msg_desc_t *d, uint32_t table_hash,
                         size_t payload_len)
{
    const tg_header_t *h = &frame->header;
    tg_cur_put(c, TG_MAGIC, 2u);
    tg_cur_put(c, TG_PROTOCOL_VERSION, 1u);
    tg_cur_put(c, h->type, 1u);
    tg_cur_put(c, h->src, 1u);
    tg_cur_put(c, h->dst, 1u);
    tg_cur_put(c, table_hash & 0xFFFFu, 2u);
    tg_cur_put(c, h->seq, 2u);
    tg_cur_put(c, h->ack_seq, 2u);
    tg_cur_put(c, h->flags, 1u);
    tg_cur_put(c, (uint32_t)payload_len, 1u);
    tg_cur_put(c, h->boot_id, 4u);
    tg_cur_put(c, h->counter, 4u);
    tg_put_fields(c, d->fields, d->nfields, (const uint8_t *)&frame->msg);
}

tg_status_t tg_frame_size(const tg_frame_t *frame, size_t *size_out)
{
    tg_cursor_t c;
    const tg_msg_desc_t *d;
    if (frame == NULL || size_out == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    d = tg_msg_desc(frame->header.type);
    if (d == NULL) {
        return TG_ERR_UNKNOWN_TYPE;
    }
    if ((frame->header.flags & (uint8_t)~TG_FLAGS_KNOWN) != 0u) {
        return TG_ERR_BAD_FIELD;
    }
    tg_cur_writer(&c, NULL, 0);
    tg_put_frame(&c, frame, d, 0u, 0u);
    if (c.status != TG_OK) {
        return c.status;
    }
    if (c.pos - TG_HEADER_BYTES > TG_MAX_PAYLOAD_BYTES) {
        return TG_ERR_BAD_FIELD; /* cannot happen with a table gen_c.py accepted */
    }
    *size_out = c.pos + TG_MAC_BYTES;
    return TG_OK;
}

tg_status_t tg_encode_frame(const tg_frame_t *frame, const uint8_t key[TG_KEY_BYTES], uint32_t table_hash,
                            uint8_t *out, size_t cap, size_t *len_out)
{
    tg_key_t k;
    tg_status_t st = tg_key_init(&k, key);
    if (st == TG_OK) {
        st = tg_encode_frame_prepared(frame, &k, table_hash, out, cap, len_out);
    }
    return st;
}

tg_status_t tg_encode_frame_prepared(const tg_frame_t *frame, const tg_key_t *key, uint32_t table_hash,
                                     uint8_t *out, size_t cap, size_t *len_out)
{
    tg_cursor_t c;
    size_t size = 0;
    uint8_t mac[TG_MAC_BYTES];
    tg_status_t st;
    if (key == NULL || out == NULL || len_out == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    st = tg_frame_size(frame, &size);
    if (st != TG_OK) {
        return st;
    }
    if (cap < size) {
        return TG_ERR_BUFFER_TOO_SMALL;
    }
    tg_cur_writer(&c, out, cap);
    tg_put_frame(&c, frame, tg_msg_desc(frame->header.type), table_hash, size - TG_MIN_FRAME_BYTES);
    if (c.status != TG_OK) {
        return c.status;
    }
    st = tg_mac(key, table_hash, out, c.pos, mac);
    if (st != TG_OK) {
        return st;
    }
    tg_cur_put_bytes(&c, mac, TG_MAC_BYTES);
    if (c.status != TG_OK) {
        return c.status;
    }
    *len_out = c.pos;
    return TG_OK;
}

/* ---- decode (SPEC section 2) ------------------------------------------------------------- */

static uint16_t tg_rd16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

tg_status_t tg_decode_frame(const uint8_t *buf, size_t len, const uint8_t key[TG_KEY_BYTES], uint32_t table_hash,
                            tg_frame_t *out)
{
    tg_key_t k;
    tg_status_t st = tg_key_init(&k, key);
    if (st == TG_OK) {
        st = tg_decode_frame_prepared(buf, len, &k, table_hash, out);
    }
    return st;
}

tg_status_t tg_decode_frame_prepared(const uint8_t *buf, size_t len, const tg_key_t *key, uint32_t table_hash,
                                     tg_frame_t *out)
{
    tg_cursor_t c;
    const tg_msg_desc_t *d;
    uint8_t mac[TG_MAC_BYTES];
    uint8_t diff = 0;
    size_t payload_len;
    tg_status_t st;
    if (key == NULL || out == NULL || (buf == NULL && len > 0u)) {
        return TG_ERR_BAD_FIELD;
    }
    /* 1-4: fixed header checks */
    if (len < TG_MIN_FRAME_BYTES) {
        return TG_ERR_TRUNCATED;
    }
    if (tg_rd16(buf + TG_OFF_MAGIC) != TG_MAGIC) {
        return TG_ERR_BAD_MAGIC;
    }
    if (buf[TG_OFF_VERSION] != TG_PROTOCOL_VERSION) {
        return TG_ERR_BAD_VERSION;
    }
    if (tg_rd16(buf + TG_OFF_TABLE_TAG) != (uint16_t)(table_hash & 0xFFFFu)) {
        return TG_ERR_TABLE_MISMATCH;
    }
    /* 5: the datagram is exactly header + declared payload + MAC */
    payload_len = buf[TG_OFF_PAYLOAD_LEN];
    if (len < TG_MIN_FRAME_BYTES + payload_len) {
        return TG_ERR_TRUNCATED;
    }
    if (len > TG_MIN_FRAME_BYTES + payload_len) {
        return TG_ERR_LENGTH_MISMATCH;
    }
    /* 6: MAC, compared in constant time; nothing below runs for an unauthenticated frame */
    st = tg_mac(key, table_hash, buf, TG_HEADER_BYTES + payload_len, mac);
    if (st != TG_OK) {
        return st;
    }
    for (size_t i = 0; i < TG_MAC_BYTES; i++) {
        diff |= (uint8_t)(mac[i] ^ buf[TG_HEADER_BYTES + payload_len + i]);
    }
    if (diff != 0u) {
        return TG_ERR_BAD_MAC;
    }
    /* 7: type */
    d = tg_msg_desc(buf[TG_OFF_TYPE]);
    if (d == NULL) {
        return TG_ERR_UNKNOWN_TYPE;
    }
    /* 8: header fields, then the payload must parse exactly */
    memset(out, 0, sizeof(*out));
    tg_cur_reader(&c, buf, TG_HEADER_BYTES, TG_ERR_TRUNCATED);
    c.pos = 3u;
    out->header.type = (uint8_t)tg_cur_get(&c, 1u);
    out->header.src = (uint8_t)tg_cur_get(&c, 1u);
    out->header.dst = (uint8_t)tg_cur_get(&c, 1u);
    c.pos += 2u; /* table_tag, checked above */
    out->header.seq = (uint16_t)tg_cur_get(&c, 2u);
    out->header.ack_seq = (uint16_t)tg_cur_get(&c, 2u);
    out->header.flags = (uint8_t)tg_cur_get(&c, 1u);
    c.pos += 1u; /* payload_len, checked above */
    out->header.boot_id = tg_cur_get(&c, 4u);
    out->header.counter = tg_cur_get(&c, 4u);
    if (c.status != TG_OK) {
        return c.status;
    }
    if ((out->header.flags & (uint8_t)~TG_FLAGS_KNOWN) != 0u) {
        return TG_ERR_BAD_FIELD;
    }
    /* the payload size the message (and its variable field's count) implies, before any count check */
    if (d->var_elem_bytes == 0u) {
        if (payload_len != d->fixed_bytes) {
            return TG_ERR_LENGTH_MISMATCH;
        }
    } else {
        size_t count;
        if (payload_len < d->fixed_bytes) {
            return TG_ERR_LENGTH_MISMATCH; /* no room for the variable field's count */
        }
        count = buf[TG_HEADER_BYTES + d->fixed_bytes - 1u];
        if (payload_len != d->fixed_bytes + count * d->var_elem_bytes) {
            return TG_ERR_LENGTH_MISMATCH;
        }
    }
    /* the walk checks count <= max (BAD_FIELD) and, again, every byte against payload_len */
    tg_cur_reader(&c, buf + TG_HEADER_BYTES, payload_len, TG_ERR_LENGTH_MISMATCH);
    tg_get_fields(&c, d->fields, d->nfields, (uint8_t *)&out->msg);
    if (c.status != TG_OK) {
        return c.status;
    }
    if (c.pos != payload_len) {
        return TG_ERR_LENGTH_MISMATCH; /* bytes left over */
    }
    return TG_OK;
}
