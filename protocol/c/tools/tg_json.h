/*
 * tg_json.h: a minimal JSON reader (into a fixed node pool) and string writer for the host-only
 * tg-proto CLI. Hand-written rather than a JSON library so that the host CLI stays dependency-
 * free (nothing to install beyond the compiler) and so that number tokens keep their exact text
 * (integers are range-checked from the text; f32 values are rounded the way Python's json does:
 * decimal -> double -> binary32). Never linked into the firmware.
 *
 * Accepts RFC 8259 JSON plus the tokens NaN, Infinity and -Infinity that Python's json module
 * reads and writes. Fixed limits (TJ_MAX_NODES nodes, TJ_ARENA_BYTES of decoded strings) are far
 * above any FRAME_JSON; exceeding them is a parse error, never an overflow.
 */
#ifndef TG_JSON_H
#define TG_JSON_H

#include <stddef.h>
#include <stdio.h>

#define TJ_MAX_NODES 8192
#define TJ_ARENA_BYTES 65536
#define TJ_MAX_DEPTH 64

typedef enum tj_kind { TJ_NULL, TJ_FALSE, TJ_TRUE, TJ_NUMBER, TJ_STRING, TJ_ARRAY, TJ_OBJECT } tj_kind_t;

typedef struct tj_node {
    tj_kind_t kind;
    const char *text; /* NUMBER: the token (not NUL-terminated); STRING: decoded, NUL-terminated */
    size_t len;       /* bytes of text (a STRING may hold NUL bytes from \u0000) */
    const char *key;  /* member name when the node is an object member, else NULL */
    int child;        /* ARRAY / OBJECT: index of the first element, -1 when empty */
    int next;         /* next sibling, -1 at the end */
    int count;        /* ARRAY / OBJECT: number of elements */
} tj_node_t;

typedef struct tj_doc {
    tj_node_t nodes[TJ_MAX_NODES];
    int n_nodes;
    char arena[TJ_ARENA_BYTES];
    size_t arena_used;
    char error[200]; /* why tj_parse failed, with line and column */
} tj_doc_t;

/* Parses text[0 .. len) as one JSON value; returns the root node index, or -1 with doc->error set. */
int tj_parse(tj_doc_t *doc, const char *text, size_t len);

/* The member called key of object node obj (the last one if repeated), or -1. */
int tj_find(const tj_doc_t *doc, int obj, const char *key);

/* A short human name of a node's kind ("a string", "an object", ...), for error messages. */
const char *tj_kind_name(tj_kind_t kind);

/* Writes s[0 .. len) as a JSON string literal (ASCII only, like Python's json.dumps). */
void tj_write_string(FILE *out, const char *s, size_t len);

#endif /* TG_JSON_H */
