/*
 * tg_cursor.h (internal): a byte cursor with buffer, limit and position. Every read and write
 * checks the limit first; the first error sticks (later calls do nothing), so a caller can chain
 * calls and test the status once. A writer with buf == NULL is the sizing pass: it only counts.
 */
#ifndef TG_CURSOR_H
#define TG_CURSOR_H

#include <stddef.h>
#include <stdint.h>

#include "tg_proto.h"

/* Forced inline: at -Os gcc would call these per byte; inlining them makes a TELEMETRY decode
 * about 10 % faster on the M0+ for about 450 B of flash (protocol/bench/decode_cost.py). */
#define TG_CUR_FN static inline __attribute__((always_inline))

typedef struct tg_cursor {
    uint8_t *wbuf;       /* writer: destination (NULL: sizing pass) */
    const uint8_t *rbuf; /* reader: source */
    size_t limit;        /* bytes the cursor may touch */
    size_t pos;          /* bytes written / read so far */
    tg_status_t status;  /* TG_OK until the first error */
    tg_status_t overrun; /* the error a limit overrun sets (BUFFER_TOO_SMALL / LENGTH_MISMATCH) */
} tg_cursor_t;

TG_CUR_FN void tg_cur_writer(tg_cursor_t *c, uint8_t *buf, size_t cap)
{
    c->wbuf = buf;
    c->rbuf = NULL;
    c->limit = buf ? cap : (size_t)-1;
    c->pos = 0;
    c->status = TG_OK;
    c->overrun = TG_ERR_BUFFER_TOO_SMALL;
}

TG_CUR_FN void tg_cur_reader(tg_cursor_t *c, const uint8_t *buf, size_t len, tg_status_t overrun)
{
    c->wbuf = NULL;
    c->rbuf = buf;
    c->limit = len;
    c->pos = 0;
    c->status = TG_OK;
    c->overrun = overrun;
}

TG_CUR_FN void tg_cur_fail(tg_cursor_t *c, tg_status_t e)
{
    if (c->status == TG_OK) {
        c->status = e;
    }
}

/* true when n more bytes fit; sets the overrun error otherwise. */
TG_CUR_FN int tg_cur_room(tg_cursor_t *c, size_t n)
{
    if (c->status != TG_OK) {
        return 0;
    }
    if (c->limit - c->pos < n) {
        c->status = c->overrun;
        return 0;
    }
    return 1;
}

/* Writes the n low bytes of v, little-endian. */
TG_CUR_FN void tg_cur_put(tg_cursor_t *c, uint32_t v, size_t n)
{
    if (!tg_cur_room(c, n)) {
        return;
    }
    if (c->wbuf) {
        for (size_t i = 0; i < n; i++) {
            c->wbuf[c->pos + i] = (uint8_t)(v >> (8u * i));
        }
    }
    c->pos += n;
}

TG_CUR_FN void tg_cur_put_bytes(tg_cursor_t *c, const uint8_t *src, size_t n)
{
    if (!tg_cur_room(c, n)) {
        return;
    }
    if (c->wbuf) {
        for (size_t i = 0; i < n; i++) {
            c->wbuf[c->pos + i] = src[i];
        }
    }
    c->pos += n;
}

/* Reads n bytes little-endian; 0 after an error. */
TG_CUR_FN uint32_t tg_cur_get(tg_cursor_t *c, size_t n)
{
    uint32_t v = 0;
    if (!tg_cur_room(c, n)) {
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        v |= (uint32_t)c->rbuf[c->pos + i] << (8u * i);
    }
    c->pos += n;
    return v;
}

TG_CUR_FN void tg_cur_get_bytes(tg_cursor_t *c, uint8_t *dst, size_t n)
{
    if (!tg_cur_room(c, n)) {
        return;
    }
    for (size_t i = 0; i < n; i++) {
        dst[i] = c->rbuf[c->pos + i];
    }
    c->pos += n;
}

#endif /* TG_CURSOR_H */
