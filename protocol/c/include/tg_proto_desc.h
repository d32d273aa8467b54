/*
 * tg_proto_desc.h: the descriptor tables that drive the codec (one generic encoder and decoder
 * walk them; there is no per-message packing code). Generated into src/tg_proto_tables.c by
 * protocol/tools/gen_c.py from messages.json. Public so that host tools (the tg-proto CLI's
 * JSON reader and writer) can walk a message's fields by name.
 */
#ifndef TG_PROTO_DESC_H
#define TG_PROTO_DESC_H

#include <stddef.h>
#include <stdint.h>

#include "tg_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tg_field_type {
    TG_FT_U8 = 0,
    TG_FT_I8,
    TG_FT_U16,
    TG_FT_I16,
    TG_FT_U32,
    TG_FT_I32,
    TG_FT_F32,
    TG_FT_STRUCT, /* u8 record count (<= max), then the records */
    TG_FT_BYTES   /* u8 length (<= max), then the bytes */
} tg_field_type_t;

typedef struct tg_field_desc {
    const char *name;                 /* field name in messages.json */
    uint8_t type;                     /* tg_field_type_t */
    uint8_t count;                    /* scalars back to back (1 for a plain scalar); max for STRUCT / BYTES */
    uint8_t is_array;                 /* 1 when the table gives a "count" (a JSON list, even of one) */
    uint16_t offset;                  /* offsetof the field (array) in the C struct */
    uint16_t len_offset;              /* STRUCT / BYTES: offsetof the uint8_t count in the C struct */
    uint16_t elem_size;               /* STRUCT: sizeof one record in C */
    const struct tg_field_desc *sub;  /* STRUCT: the record's fields */
    uint8_t nsub;                     /* STRUCT: number of record fields */
} tg_field_desc_t;

typedef struct tg_msg_desc_s {
    const char *name;             /* "TELEMETRY" */
    uint8_t id;                   /* TG_MSG_TELEMETRY */
    uint8_t nfields;
    uint8_t fixed_bytes;          /* wire bytes of the fixed fields (+1 for a variable field's count) */
    uint8_t var_elem_bytes;       /* wire bytes per record / byte of the variable field; 0 when none */
    const tg_field_desc_t *fields;
} tg_msg_desc_t;

/* Wire size of one scalar of a scalar field type (1, 2 or 4); 0 for STRUCT / BYTES. */
uint8_t tg_field_scalar_bytes(uint8_t type);

/* The descriptor of message id type; NULL when the table has no such message. */
const tg_msg_desc_t *tg_msg_desc(uint8_t type);

/* All message descriptors, in table order (TG_MSG_COUNT of them). */
extern const tg_msg_desc_t tg_msg_descs[TG_MSG_COUNT];

#ifdef __cplusplus
}
#endif
#endif /* TG_PROTO_DESC_H */
