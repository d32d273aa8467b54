/* FRAME_JSON <-> tg_frame_t for the tg-proto CLI (host only; uses double to round decimal text to
 * binary32 the way Python does: decimal -> double -> float). */
#include "tg_frame_json.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tg_proto_desc.h"

static const char *const header_keys[] = {"type", "src", "dst", "seq", "ack_seq", "flags", "boot_id", "counter"};

static tg_status_t bad(char *err, size_t n, tg_status_t st, const char *where, const char *what)
{
    snprintf(err, n, "%s: %s", where, what);
    return st;
}

/* An integer node within lo..hi (JSON integers only, like Python's isinstance(v, int)). */
static tg_status_t get_int(const tj_doc_t *doc, int node, int64_t lo, int64_t hi, int64_t *out, const char *where,
                           char *err, size_t n)
{
    char tok[64], msg[160];
    const tj_node_t *v = &doc->nodes[node];
    char *end = NULL;
    long long x;
    if (v->kind != TJ_NUMBER || v->len >= sizeof tok || memchr(v->text, '.', v->len) || memchr(v->text, 'e', v->len) ||
        memchr(v->text, 'E', v->len) || memchr(v->text, 'N', v->len) || memchr(v->text, 'I', v->len)) {
        snprintf(msg, sizeof msg, "expected an integer, got %s", v->kind == TJ_NUMBER ? "a non-integer number"
                                                                                       : tj_kind_name(v->kind));
        return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
    }
    memcpy(tok, v->text, v->len);
    tok[v->len] = '\0';
    errno = 0;
    x = strtoll(tok, &end, 10);
    if (errno == ERANGE || *end != '\0' || x < lo || x > hi) {
        snprintf(msg, sizeof msg, "%.60s is outside %lld..%lld", tok, (long long)lo, (long long)hi);
        return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
    }
    *out = x;
    return TG_OK;
}

static tg_status_t get_f32(const tj_doc_t *doc, int node, float *out, const char *where, char *err, size_t n)
{
    char tok[400], msg[160];
    const tj_node_t *v = &doc->nodes[node];
    double d;
    float f;
    if (v->kind != TJ_NUMBER || v->len >= sizeof tok) {
        snprintf(msg, sizeof msg, "expected a number, got %s", tj_kind_name(v->kind));
        return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
    }
    memcpy(tok, v->text, v->len);
    tok[v->len] = '\0';
    if (strcmp(tok, "NaN") == 0) {
        d = (double)NAN;
    } else if (strcmp(tok, "Infinity") == 0) {
        d = (double)INFINITY;
    } else if (strcmp(tok, "-Infinity") == 0) {
        d = -(double)INFINITY;
    } else {
        d = strtod(tok, NULL); /* JSON number syntax was checked by the parser */
    }
    f = (float)d;
    if (isinf(f) && !isinf(d)) {
        snprintf(msg, sizeof msg, "%.60s does not fit in a binary32", tok);
        return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
    }
    *out = f;
    return TG_OK;
}

static void type_range(uint8_t type, int64_t *lo, int64_t *hi)
{
    switch (type) {
    case TG_FT_U8: *lo = 0; *hi = UINT8_MAX; break;
    case TG_FT_I8: *lo = INT8_MIN; *hi = INT8_MAX; break;
    case TG_FT_U16: *lo = 0; *hi = UINT16_MAX; break;
    case TG_FT_I16: *lo = INT16_MIN; *hi = INT16_MAX; break;
    case TG_FT_U32: *lo = 0; *hi = UINT32_MAX; break;
    default: *lo = INT32_MIN; *hi = INT32_MAX; break;
    }
}

/* One scalar into its C struct member at p. */
static tg_status_t get_scalar(const tj_doc_t *doc, int node, uint8_t type, uint8_t *p, const char *where, char *err,
                              size_t n)
{
    int64_t lo, hi, x = 0;
    tg_status_t st;
    if (type == TG_FT_F32) {
        float f = 0.0f;
        st = get_f32(doc, node, &f, where, err, n);
        if (st == TG_OK) {
            memcpy(p, &f, sizeof f);
        }
        return st;
    }
    type_range(type, &lo, &hi);
    st = get_int(doc, node, lo, hi, &x, where, err, n);
    if (st != TG_OK) {
        return st;
    }
    switch (type) {
    case TG_FT_U8: { uint8_t v = (uint8_t)x; memcpy(p, &v, 1); break; }
    case TG_FT_I8: { int8_t v = (int8_t)x; memcpy(p, &v, 1); break; }
    case TG_FT_U16: { uint16_t v = (uint16_t)x; memcpy(p, &v, 2); break; }
    case TG_FT_I16: { int16_t v = (int16_t)x; memcpy(p, &v, 2); break; }
    case TG_FT_U32: { uint32_t v = (uint32_t)x; memcpy(p, &v, 4); break; }
    default: { int32_t v = (int32_t)x; memcpy(p, &v, 4); break; }
    }
    return TG_OK;
}

static int hex_val(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static tg_status_t get_fields(const tj_doc_t *doc, int obj, const tg_field_desc_t *fields, uint8_t nf, uint8_t *base,
                              const char *where, char *err, size_t n)
{
    char sub[200], msg[200];
    if (obj < 0 || doc->nodes[obj].kind != TJ_OBJECT) {
        snprintf(msg, sizeof msg, "expected an object of fields, got %s", obj < 0 ? "nothing" : tj_kind_name(doc->nodes[obj].kind));
        return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
    }
    for (int c = doc->nodes[obj].child; c >= 0; c = doc->nodes[c].next) {
        int known = 0;
        for (uint8_t i = 0; i < nf; i++) {
            known |= strcmp(fields[i].name, doc->nodes[c].key) == 0;
        }
        if (!known) {
            snprintf(msg, sizeof msg, "unknown field '%s'", doc->nodes[c].key);
            return bad(err, n, TG_ERR_BAD_FIELD, where, msg);
        }
    }
    for (uint8_t i = 0; i < nf; i++) {
        const tg_field_desc_t *f = &fields[i];
        int v = tj_find(doc, obj, f->name);
        tg_status_t st;
        snprintf(sub, sizeof sub, "%s.%s", where, f->name);
        if (v < 0) {
            return bad(err, n, TG_ERR_BAD_FIELD, sub, "missing");
        }
        if (f->type == TG_FT_BYTES) {
            const tj_node_t *s = &doc->nodes[v];
            if (s->kind != TJ_STRING) {
                snprintf(msg, sizeof msg, "expected a hex string, got %s", tj_kind_name(s->kind));
                return bad(err, n, TG_ERR_BAD_FIELD, sub, msg);
            }
            if (s->len % 2u != 0u) {
                return bad(err, n, TG_ERR_BAD_FIELD, sub, "not hex (odd number of digits)");
            }
            if (s->len / 2u > f->count) {
                snprintf(msg, sizeof msg, "%zu bytes, at most %u allowed", s->len / 2u, (unsigned)f->count);
                return bad(err, n, TG_ERR_BAD_FIELD, sub, msg);
            }
            for (size_t k = 0; k < s->len / 2u; k++) {
                int hi = hex_val(s->text[2 * k]), lo = hex_val(s->text[2 * k + 1]);
                if (hi < 0 || lo < 0) {
                    return bad(err, n, TG_ERR_BAD_FIELD, sub, "not hex");
                }
                base[f->offset + k] = (uint8_t)(hi * 16 + lo);
            }
            base[f->len_offset] = (uint8_t)(s->len / 2u);
        } else if (f->type == TG_FT_STRUCT) {
            const tj_node_t *a = &doc->nodes[v];
            int r = 0;
            if (a->kind != TJ_ARRAY) {
                snprintf(msg, sizeof msg, "expected a list of records, got %s", tj_kind_name(a->kind));
                return bad(err, n, TG_ERR_BAD_FIELD, sub, msg);
            }
            if (a->count > f->count) {
                snprintf(msg, sizeof msg, "%d records, at most %u allowed", a->count, (unsigned)f->count);
                return bad(err, n, TG_ERR_BAD_FIELD, sub, msg);
            }
            for (int e = a->child; e >= 0; e = doc->nodes[e].next, r++) {
                char rw[220];
                snprintf(rw, sizeof rw, "%s[%d]", sub, r);
                st = get_fields(doc, e, f->sub, f->nsub, base + f->offset + (size_t)r * f->elem_size, rw, err, n);
                if (st != TG_OK) {
                    return st;
                }
            }
            base[f->len_offset] = (uint8_t)a->count;
        } else if (f->is_array) {
            const tj_node_t *a = &doc->nodes[v];
            uint8_t sz = tg_field_scalar_bytes(f->type);
            int k = 0;
            if (a->kind != TJ_ARRAY || a->count != f->count) {
                snprintf(msg, sizeof msg, "expected a list of %u values", (unsigned)f->count);
                return bad(err, n, TG_ERR_BAD_FIELD, sub, msg);
            }
            for (int e = a->child; e >= 0; e = doc->nodes[e].next, k++) {
                char ew[220];
                snprintf(ew, sizeof ew, "%s[%d]", sub, k);
                st = get_scalar(doc, e, f->type, base + f->offset + (size_t)k * sz, ew, err, n);
                if (st != TG_OK) {
                    return st;
                }
            }
        } else {
            st = get_scalar(doc, v, f->type, base + f->offset, sub, err, n);
            if (st != TG_OK) {
                return st;
            }
        }
    }
    return TG_OK;
}

tg_status_t tg_frame_from_json(const tj_doc_t *doc, int root, tg_frame_t *out, char *err, size_t n)
{
    int h, t, m;
    const tg_msg_desc_t *d;
    uint8_t type = 0;
    int64_t v[8] = {0};
    char msg[200];
    static const int64_t hi[8] = {0, UINT8_MAX, UINT8_MAX, UINT16_MAX, UINT16_MAX, UINT8_MAX, UINT32_MAX, UINT32_MAX};
    h = tj_find(doc, root, "header");
    if (root < 0 || doc->nodes[root].kind != TJ_OBJECT || h < 0 || doc->nodes[h].kind != TJ_OBJECT) {
        return bad(err, n, TG_ERR_BAD_FIELD, "frame", "expected an object with 'header' and 'message'");
    }
    for (int c = doc->nodes[root].child; c >= 0; c = doc->nodes[c].next) {
        if (strcmp(doc->nodes[c].key, "header") != 0 && strcmp(doc->nodes[c].key, "message") != 0) {
            snprintf(msg, sizeof msg, "unknown key '%s'", doc->nodes[c].key);
            return bad(err, n, TG_ERR_BAD_FIELD, "frame", msg);
        }
    }
    for (int c = doc->nodes[h].child; c >= 0; c = doc->nodes[c].next) {
        int known = 0;
        for (size_t i = 0; i < 8u; i++) {
            known |= strcmp(header_keys[i], doc->nodes[c].key) == 0;
        }
        if (!known) {
            snprintf(msg, sizeof msg, "unknown key '%s' (keys: type, src, dst, seq, ack_seq, flags, boot_id, counter)",
                     doc->nodes[c].key);
            return bad(err, n, TG_ERR_BAD_FIELD, "header", msg);
        }
    }
    t = tj_find(doc, h, "type");
    if (t < 0 || doc->nodes[t].kind != TJ_STRING) {
        return bad(err, n, TG_ERR_BAD_FIELD, "header.type", "expected a message name");
    }
    if (tg_msg_type_from_name(doc->nodes[t].text, &type) != TG_OK) {
        snprintf(msg, sizeof msg, "no message named '%s' in protocol/messages.json", doc->nodes[t].text);
        return bad(err, n, TG_ERR_UNKNOWN_TYPE, "header.type", msg);
    }
    for (size_t i = 1; i < 8u; i++) {
        int k = tj_find(doc, h, header_keys[i]);
        char where[40];
        snprintf(where, sizeof where, "header.%s", header_keys[i]);
        if (k >= 0) {
            tg_status_t st = get_int(doc, k, 0, hi[i], &v[i], where, err, n);
            if (st != TG_OK) {
                return st;
            }
        }
    }
    if (((uint64_t)v[5] & ~(uint64_t)TG_FLAGS_KNOWN) != 0u) {
        snprintf(msg, sizeof msg, "0x%02x sets a reserved bit", (unsigned)v[5]);
        return bad(err, n, TG_ERR_BAD_FIELD, "header.flags", msg);
    }
    tg_frame_clear(out, type);
    out->header.src = (uint8_t)v[1];
    out->header.dst = (uint8_t)v[2];
    out->header.seq = (uint16_t)v[3];
    out->header.ack_seq = (uint16_t)v[4];
    out->header.flags = (uint8_t)v[5];
    out->header.boot_id = (uint32_t)v[6];
    out->header.counter = (uint32_t)v[7];
    d = tg_msg_desc(type);
    m = tj_find(doc, root, "message");
    if (m < 0 && d->nfields == 0u) {
        return TG_OK; /* "message" may be left out of a message with no fields */
    }
    snprintf(msg, sizeof msg, "message (%s)", d->name);
    return get_fields(doc, m, d->fields, d->nfields, (uint8_t *)&out->msg, msg, err, n);
}

/* ---- writer ------------------------------------------------------------------------------ */

static void put_scalar(FILE *out, uint8_t type, const uint8_t *p)
{
    switch (type) {
    case TG_FT_U8: fprintf(out, "%u", (unsigned)*p); break;
    case TG_FT_I8: { int8_t v; memcpy(&v, p, 1); fprintf(out, "%d", (int)v); break; }
    case TG_FT_U16: { uint16_t v; memcpy(&v, p, 2); fprintf(out, "%u", (unsigned)v); break; }
    case TG_FT_I16: { int16_t v; memcpy(&v, p, 2); fprintf(out, "%d", (int)v); break; }
    case TG_FT_U32: { uint32_t v; memcpy(&v, p, 4); fprintf(out, "%lu", (unsigned long)v); break; }
    case TG_FT_I32: { int32_t v; memcpy(&v, p, 4); fprintf(out, "%ld", (long)v); break; }
    case TG_FT_F32: {
        float f;
        memcpy(&f, p, 4);
        if (isnan(f)) {
            fputs("NaN", out); /* what Python's json writes for non-finite floats */
        } else if (isinf(f)) {
            fputs(f > 0.0f ? "Infinity" : "-Infinity", out);
        } else {
            /* "%.9g" round-trips every binary32; ".0" keeps a whole value a JSON float, so that
             * -0.0 keeps its sign (a reader takes "-0" for the integer 0) and 5.0 reads as 5.0 */
            char num[32];
            snprintf(num, sizeof num, "%.9g", (double)f);
            fputs(num, out);
            if (strpbrk(num, ".e") == NULL) {
                fputs(".0", out);
            }
        }
        break;
    }
    default: break;
    }
}

static void put_fields(FILE *out, const tg_field_desc_t *fields, uint8_t nf, const uint8_t *base)
{
    fputc('{', out);
    for (uint8_t i = 0; i < nf; i++) {
        const tg_field_desc_t *f = &fields[i];
        if (i) {
            fputs(", ", out);
        }
        tj_write_string(out, f->name, strlen(f->name));
        fputs(": ", out);
        if (f->type == TG_FT_BYTES) {
            fputc('"', out);
            for (uint8_t k = 0; k < base[f->len_offset]; k++) {
                fprintf(out, "%02x", (unsigned)base[f->offset + k]);
            }
            fputc('"', out);
        } else if (f->type == TG_FT_STRUCT) {
            fputc('[', out);
            for (uint8_t r = 0; r < base[f->len_offset]; r++) {
                if (r) {
                    fputs(", ", out);
                }
                put_fields(out, f->sub, f->nsub, base + f->offset + (size_t)r * f->elem_size);
            }
            fputc(']', out);
        } else if (f->is_array) {
            uint8_t sz = tg_field_scalar_bytes(f->type);
            fputc('[', out);
            for (uint8_t k = 0; k < f->count; k++) {
                if (k) {
                    fputs(", ", out);
                }
                put_scalar(out, f->type, base + f->offset + (size_t)k * sz);
            }
            fputc(']', out);
        } else {
            put_scalar(out, f->type, base + f->offset);
        }
    }
    fputc('}', out);
}

void tg_frame_to_json(FILE *out, const tg_frame_t *frame)
{
    const tg_header_t *h = &frame->header;
    const tg_msg_desc_t *d = tg_msg_desc(h->type);
    fputs("{\"header\": {\"type\": ", out);
    tj_write_string(out, d ? d->name : "?", strlen(d ? d->name : "?"));
    fprintf(out, ", \"src\": %u, \"dst\": %u, \"seq\": %u, \"ack_seq\": %u, \"flags\": %u, \"boot_id\": %lu, "
                 "\"counter\": %lu}, \"message\": ",
            (unsigned)h->src, (unsigned)h->dst, (unsigned)h->seq, (unsigned)h->ack_seq, (unsigned)h->flags,
            (unsigned long)h->boot_id, (unsigned long)h->counter);
    if (d) {
        put_fields(out, d->fields, d->nfields, (const uint8_t *)&frame->msg);
    } else {
        fputs("{}", out);
    }
    fputs("}\n", out);
}
