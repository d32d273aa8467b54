/* Minimal JSON reader and string writer of the tg-proto CLI (see tg_json.h for why hand-written). */
#include "tg_json.h"

#include <string.h>

typedef struct tj_parser {
    tj_doc_t *doc;
    const char *s;
    size_t len;
    size_t pos;
    int depth;
} tj_parser_t;

static int tj_fail(tj_parser_t *p, const char *what)
{
    size_t line = 1, col = 1;
    for (size_t i = 0; i < p->pos && i < p->len; i++) {
        if (p->s[i] == '\n') {
            line++;
            col = 1;
        } else {
            col++;
        }
    }
    if (p->doc->error[0] == '\0') {
        snprintf(p->doc->error, sizeof p->doc->error, "line %zu column %zu: %s", line, col, what);
    }
    return -1;
}

static void tj_skip_ws(tj_parser_t *p)
{
    while (p->pos < p->len && (p->s[p->pos] == ' ' || p->s[p->pos] == '\t' || p->s[p->pos] == '\n' ||
                               p->s[p->pos] == '\r')) {
        p->pos++;
    }
}

static int tj_new_node(tj_parser_t *p, tj_kind_t kind)
{
    tj_node_t *n;
    if (p->doc->n_nodes >= TJ_MAX_NODES) {
        return tj_fail(p, "document too large (node limit)");
    }
    n = &p->doc->nodes[p->doc->n_nodes];
    memset(n, 0, sizeof(*n));
    n->kind = kind;
    n->child = -1;
    n->next = -1;
    return p->doc->n_nodes++;
}

static int tj_arena_put(tj_parser_t *p, char c)
{
    if (p->doc->arena_used >= TJ_ARENA_BYTES) {
        return tj_fail(p, "document too large (string limit)");
    }
    p->doc->arena[p->doc->arena_used++] = c;
    return 0;
}

static int tj_hex4(tj_parser_t *p, unsigned *out)
{
    unsigned v = 0;
    if (p->len - p->pos < 4u) {
        return tj_fail(p, "truncated \\u escape");
    }
    for (int i = 0; i < 4; i++) {
        char c = p->s[p->pos++];
        v <<= 4;
        if (c >= '0' && c <= '9') {
            v |= (unsigned)(c - '0');
        } else if (c >= 'a' && c <= 'f') {
            v |= (unsigned)(c - 'a' + 10);
        } else if (c >= 'A' && c <= 'F') {
            v |= (unsigned)(c - 'A' + 10);
        } else {
            return tj_fail(p, "bad hex digit in \\u escape");
        }
    }
    *out = v;
    return 0;
}

static int tj_put_utf8(tj_parser_t *p, unsigned cp)
{
    int rc = 0;
    if (cp < 0x80u) {
        rc |= tj_arena_put(p, (char)cp);
    } else if (cp < 0x800u) {
        rc |= tj_arena_put(p, (char)(0xC0u | (cp >> 6)));
        rc |= tj_arena_put(p, (char)(0x80u | (cp & 0x3Fu)));
    } else if (cp < 0x10000u) {
        rc |= tj_arena_put(p, (char)(0xE0u | (cp >> 12)));
        rc |= tj_arena_put(p, (char)(0x80u | ((cp >> 6) & 0x3Fu)));
        rc |= tj_arena_put(p, (char)(0x80u | (cp & 0x3Fu)));
    } else {
        rc |= tj_arena_put(p, (char)(0xF0u | (cp >> 18)));
        rc |= tj_arena_put(p, (char)(0x80u | ((cp >> 12) & 0x3Fu)));
        rc |= tj_arena_put(p, (char)(0x80u | ((cp >> 6) & 0x3Fu)));
        rc |= tj_arena_put(p, (char)(0x80u | (cp & 0x3Fu)));
    }
    return rc;
}

/* Parses a string literal at p->pos (the opening quote); decoded text goes to the arena. */
static int tj_string(tj_parser_t *p, const char **text, size_t *len)
{
    size_t start = p->doc->arena_used;
    p->pos++; /* opening quote */
    for (;;) {
        char c;
        if (p->pos >= p->len) {
            return tj_fail(p, "unterminated string");
        }
        c = p->s[p->pos++];
        if (c == '"') {
            break;
        }
        if ((unsigned char)c < 0x20u) {
            return tj_fail(p, "control character in string");
        }
        if (c != '\\') {
            if (tj_arena_put(p, c)) {
                return -1;
            }
            continue;
        }
        if (p->pos >= p->len) {
            return tj_fail(p, "unterminated escape");
        }
        c = p->s[p->pos++];
        switch (c) {
        case '"': case '\\': case '/': if (tj_arena_put(p, c)) return -1; break;
        case 'b': if (tj_arena_put(p, '\b')) return -1; break;
        case 'f': if (tj_arena_put(p, '\f')) return -1; break;
        case 'n': if (tj_arena_put(p, '\n')) return -1; break;
        case 'r': if (tj_arena_put(p, '\r')) return -1; break;
        case 't': if (tj_arena_put(p, '\t')) return -1; break;
        case 'u': {
            unsigned cp, lo;
            if (tj_hex4(p, &cp)) {
                return -1;
            }
            if (cp >= 0xD800u && cp < 0xDC00u && p->len - p->pos >= 6u && p->s[p->pos] == '\\' &&
                p->s[p->pos + 1] == 'u') {
                size_t save = p->pos;
                p->pos += 2;
                if (tj_hex4(p, &lo)) {
                    return -1;
                }
                if (lo >= 0xDC00u && lo < 0xE000u) {
                    cp = 0x10000u + ((cp - 0xD800u) << 10) + (lo - 0xDC00u);
                } else {
                    p->pos = save; /* lone high surrogate; the next escape stands alone */
                }
            }
            if (tj_put_utf8(p, cp)) {
                return -1;
            }
            break;
        }
        default:
            return tj_fail(p, "bad escape in string");
        }
    }
    *len = p->doc->arena_used - start;
    if (tj_arena_put(p, '\0')) {
        return -1;
    }
    *text = p->doc->arena + start;
    return 0;
}

static int tj_match(tj_parser_t *p, const char *word)
{
    size_t n = strlen(word);
    if (p->len - p->pos >= n && memcmp(p->s + p->pos, word, n) == 0) {
        p->pos += n;
        return 1;
    }
    return 0;
}

static int tj_is_digit(char c) { return c >= '0' && c <= '9'; }

/* A number token per RFC 8259 (or NaN / Infinity / -Infinity); the node keeps its text. */
static int tj_number(tj_parser_t *p)
{
    size_t start = p->pos;
    int idx;
    if (!(tj_match(p, "NaN") || tj_match(p, "Infinity") || tj_match(p, "-Infinity"))) {
        if (p->pos < p->len && p->s[p->pos] == '-') {
            p->pos++;
        }
        if (p->pos >= p->len || !tj_is_digit(p->s[p->pos])) {
            return tj_fail(p, "expected a value");
        }
        if (p->s[p->pos] == '0') {
            p->pos++;
        } else {
            while (p->pos < p->len && tj_is_digit(p->s[p->pos])) {
                p->pos++;
            }
        }
        if (p->pos < p->len && p->s[p->pos] == '.') {
            p->pos++;
            if (p->pos >= p->len || !tj_is_digit(p->s[p->pos])) {
                return tj_fail(p, "expected a digit after '.'");
            }
            while (p->pos < p->len && tj_is_digit(p->s[p->pos])) {
                p->pos++;
            }
        }
        if (p->pos < p->len && (p->s[p->pos] == 'e' || p->s[p->pos] == 'E')) {
            p->pos++;
            if (p->pos < p->len && (p->s[p->pos] == '+' || p->s[p->pos] == '-')) {
                p->pos++;
            }
            if (p->pos >= p->len || !tj_is_digit(p->s[p->pos])) {
                return tj_fail(p, "expected a digit in the exponent");
            }
            while (p->pos < p->len && tj_is_digit(p->s[p->pos])) {
                p->pos++;
            }
        }
    }
    idx = tj_new_node(p, TJ_NUMBER);
    if (idx < 0) {
        return -1;
    }
    p->doc->nodes[idx].text = p->s + start;
    p->doc->nodes[idx].len = p->pos - start;
    return idx;
}

static int tj_value(tj_parser_t *p);

static int tj_container(tj_parser_t *p, int is_object)
{
    int idx = tj_new_node(p, is_object ? TJ_OBJECT : TJ_ARRAY);
    int last = -1;
    char close = is_object ? '}' : ']';
    if (idx < 0) {
        return -1;
    }
    if (++p->depth > TJ_MAX_DEPTH) {
        return tj_fail(p, "nested too deeply");
    }
    p->pos++; /* [ or { */
    tj_skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == close) {
        p->pos++;
        p->depth--;
        return idx;
    }
    for (;;) {
        const char *key = NULL;
        size_t key_len = 0;
        int child;
        tj_skip_ws(p);
        if (is_object) {
            if (p->pos >= p->len || p->s[p->pos] != '"') {
                return tj_fail(p, "expected a member name in double quotes");
            }
            if (tj_string(p, &key, &key_len)) {
                return -1;
            }
            tj_skip_ws(p);
            if (p->pos >= p->len || p->s[p->pos] != ':') {
                return tj_fail(p, "expected ':' after the member name");
            }
            p->pos++;
        }
        child = tj_value(p);
        if (child < 0) {
            return -1;
        }
        p->doc->nodes[child].key = key;
        if (last < 0) {
            p->doc->nodes[idx].child = child;
        } else {
            p->doc->nodes[last].next = child;
        }
        last = child;
        p->doc->nodes[idx].count++;
        tj_skip_ws(p);
        if (p->pos < p->len && p->s[p->pos] == ',') {
            p->pos++;
            continue;
        }
        if (p->pos < p->len && p->s[p->pos] == close) {
            p->pos++;
            break;
        }
        return tj_fail(p, is_object ? "expected ',' or '}'" : "expected ',' or ']'");
    }
    p->depth--;
    return idx;
}

static int tj_value(tj_parser_t *p)
{
    int idx;
    tj_skip_ws(p);
    if (p->pos >= p->len) {
        return tj_fail(p, "expected a value, found the end of the input");
    }
    switch (p->s[p->pos]) {
    case '{': return tj_container(p, 1);
    case '[': return tj_container(p, 0);
    case '"': {
        const char *text;
        size_t len;
        idx = tj_new_node(p, TJ_STRING);
        if (idx < 0 || tj_string(p, &text, &len)) {
            return -1;
        }
        p->doc->nodes[idx].text = text;
        p->doc->nodes[idx].len = len;
        return idx;
    }
    default:
        if (tj_match(p, "null")) {
            return tj_new_node(p, TJ_NULL);
        }
        if (tj_match(p, "true")) {
            return tj_new_node(p, TJ_TRUE);
        }
        if (tj_match(p, "false")) {
            return tj_new_node(p, TJ_FALSE);
        }
        return tj_number(p);
    }
}

int tj_parse(tj_doc_t *doc, const char *text, size_t len)
{
    tj_parser_t p = {doc, text, len, 0, 0};
    int root;
    doc->n_nodes = 0;
    doc->arena_used = 0;
    doc->error[0] = '\0';
    root = tj_value(&p);
    if (root < 0) {
        return -1;
    }
    tj_skip_ws(&p);
    if (p.pos != len) {
        return tj_fail(&p, "extra data after the JSON value");
    }
    return root;
}

int tj_find(const tj_doc_t *doc, int obj, const char *key)
{
    int found = -1;
    if (obj < 0 || doc->nodes[obj].kind != TJ_OBJECT) {
        return -1;
    }
    for (int c = doc->nodes[obj].child; c >= 0; c = doc->nodes[c].next) {
        if (strcmp(doc->nodes[c].key, key) == 0) {
            found = c;
        }
    }
    return found;
}

const char *tj_kind_name(tj_kind_t kind)
{
    switch (kind) {
    case TJ_NULL: return "null";
    case TJ_FALSE: case TJ_TRUE: return "a boolean";
    case TJ_NUMBER: return "a number";
    case TJ_STRING: return "a string";
    case TJ_ARRAY: return "a list";
    case TJ_OBJECT: return "an object";
    }
    return "?";
}

void tj_write_string(FILE *out, const char *s, size_t len)
{
    fputc('"', out);
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)s[i];
        switch (c) {
        case '"': fputs("\\\"", out); break;
        case '\\': fputs("\\\\", out); break;
        case '\n': fputs("\\n", out); break;
        case '\r': fputs("\\r", out); break;
        case '\t': fputs("\\t", out); break;
        case '\b': fputs("\\b", out); break;
        case '\f': fputs("\\f", out); break;
        default:
            if (c < 0x20u || c >= 0x7Fu) {
                fprintf(out, "\\u%04x", c);
            } else {
                fputc((int)c, out);
            }
        }
    }
    fputc('"', out);
}
