/*
 * tg-proto: the C codec's command line (host only), the same contract as the Python
 * `tensegrity-proto` so the two codecs can be checked against each other from a shell:
 *
 *   tg-proto encode [--key-hex HEX | --key-file PATH] [FILE|-]     FRAME_JSON -> hex
 *   tg-proto decode [--key-hex HEX | --key-file PATH] [--table-hash U32] [HEX|-]   hex -> FRAME_JSON
 *
 * The key comes from --key-hex, --key-file (64 hex characters, whitespace ignored, or 32 raw
 * bytes) or the environment variable TG_KEY_HEX. Errors: `error: <CODE_NAME>: <plain words>` on
 * stderr, exit 1; usage errors (`error: USAGE: ...`) exit 2.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tg_frame_json.h"
#include "tg_json.h"
#include "tg_proto.h"

#define MAX_INPUT_BYTES (1u << 20)

static const char usage_text[] =
    "usage: tg-proto encode [--key-hex HEX | --key-file PATH] [FILE|-]\n"
    "       tg-proto decode [--key-hex HEX | --key-file PATH] [--table-hash U32] [HEX|-]\n"
    "\n"
    "Encode and decode frames of the tensegrity strut protocol (protocol/SPEC.md) with the C codec.\n"
    "\n"
    "commands:\n"
    "  encode            read one frame as FRAME_JSON, print its wire bytes as lowercase hex\n"
    "  decode            check and decode one frame (hex) in the order of SPEC section 2 and print it\n"
    "                    as FRAME_JSON on one line (no replay guard: one frame has no history)\n"
    "\n"
    "options:\n"
    "  --key-hex HEX     the 32-byte robot key as 64 hex characters\n"
    "  --key-file PATH   file holding the key: 64 hex characters (whitespace ignored) or 32 raw bytes\n"
    "                    (without either, the key comes from the environment variable TG_KEY_HEX)\n"
    "  --table-hash U32  decode: the receiver's table hash, decimal or 0x hex (default: this build's\n"
    "                    table hash)\n"
    "  FILE|-            encode: FRAME_JSON file, or - (default) for stdin\n"
    "  HEX|-             decode: the frame as hex (whitespace ignored), or - (default) for stdin\n"
    "  -h, --help        show this help and exit\n"
    "\n"
    "Errors print 'error: <CODE_NAME>: <plain words>' on stderr and exit 1; usage errors exit 2.\n";

static int usage_error(const char *fmt, ...)
{
    va_list ap;
    fputs("error: USAGE: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputs(" (try tg-proto --help)\n", stderr);
    return 2;
}

static int codec_error(tg_status_t st, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "error: %s: ", tg_status_name(st) ? tg_status_name(st) : "?");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return 1;
}

/* Reads all of FILE (or stdin for NULL / "-") into a static buffer; NULL on failure. */
static char *read_all(const char *path, size_t *len, const char **why)
{
    static char buf[MAX_INPUT_BYTES + 1];
    FILE *f = stdin;
    size_t n;
    if (path != NULL && strcmp(path, "-") != 0) {
        f = fopen(path, "rb");
        if (f == NULL) {
            *why = strerror(errno);
            return NULL;
        }
    }
    n = fread(buf, 1, MAX_INPUT_BYTES + 1u, f);
    if (f != stdin) {
        fclose(f);
    }
    if (n > MAX_INPUT_BYTES) {
        *why = "larger than 1 MiB";
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

/* Hex text (whitespace anywhere ignored) to bytes. Returns the byte count, or -1 (odd / non-hex)
 * or -2 (more than cap bytes). */
static long parse_hex(const char *s, size_t len, uint8_t *out, size_t cap)
{
    size_t n = 0;
    int hi = -1;
    for (size_t i = 0; i < len; i++) {
        int v;
        if (is_space(s[i])) {
            continue;
        }
        v = hexval(s[i]);
        if (v < 0) {
            return -1;
        }
        if (hi < 0) {
            hi = v;
            continue;
        }
        if (n >= cap) {
            return -2;
        }
        out[n++] = (uint8_t)(hi * 16 + v);
        hi = -1;
    }
    return hi < 0 ? (long)n : -1;
}

static int key_from_hex(const char *text, size_t len, const char *where, uint8_t key[TG_KEY_BYTES])
{
    uint8_t tmp[TG_KEY_BYTES + 1];
    long n = parse_hex(text, len, tmp, sizeof tmp);
    if (n != (long)TG_KEY_BYTES) {
        return usage_error("%s: expected %u hex characters (a 32-byte key)", where, 2u * TG_KEY_BYTES);
    }
    memcpy(key, tmp, TG_KEY_BYTES);
    return 0;
}

static int load_key(const char *key_hex, const char *key_file, uint8_t key[TG_KEY_BYTES])
{
    if (key_hex != NULL) {
        return key_from_hex(key_hex, strlen(key_hex), "--key-hex", key);
    }
    if (key_file != NULL) {
        static char buf[4096];
        size_t n;
        FILE *f = fopen(key_file, "rb");
        if (f == NULL) {
            return usage_error("%s: cannot read the key file (%s)", key_file, strerror(errno));
        }
        n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        if (n == TG_KEY_BYTES) {
            memcpy(key, buf, TG_KEY_BYTES); /* 32 raw bytes */
            return 0;
        }
        return key_from_hex(buf, n, key_file, key);
    }
    {
        const char *env = getenv("TG_KEY_HEX");
        if (env != NULL && env[0] != '\0') {
            return key_from_hex(env, strlen(env), "environment variable TG_KEY_HEX", key);
        }
    }
    return usage_error("no key: give --key-hex HEX or --key-file PATH, or set TG_KEY_HEX");
}

static int cmd_encode(const uint8_t key[TG_KEY_BYTES], const char *input)
{
    static tj_doc_t doc;
    const char *why = "";
    size_t len = 0, out_len = 0;
    char err[400];
    const char *where = (input == NULL || strcmp(input, "-") == 0) ? "stdin" : input;
    char *text = read_all(input, &len, &why);
    tg_frame_t frame;
    uint8_t out[TG_MAX_FRAME_BYTES];
    int root;
    tg_status_t st;
    if (text == NULL) {
        return usage_error("%s: cannot read (%s)", where, why);
    }
    root = tj_parse(&doc, text, len);
    if (root < 0) {
        return codec_error(TG_ERR_BAD_FIELD, "%s: not JSON (%s)", where, doc.error);
    }
    st = tg_frame_from_json(&doc, root, &frame, err, sizeof err);
    if (st != TG_OK) {
        return codec_error(st, "%s", err);
    }
    st = tg_encode_frame(&frame, key, TG_TABLE_HASH, out, sizeof out, &out_len);
    if (st != TG_OK) {
        return codec_error(st, "the frame cannot be encoded");
    }
    for (size_t i = 0; i < out_len; i++) {
        printf("%02x", (unsigned)out[i]);
    }
    putchar('\n');
    return 0;
}

/* Plain words for a decode failure, with the header values that caused it. */
static int decode_error(tg_status_t st, const uint8_t *b, size_t n, uint32_t th)
{
    size_t plen = n > 13u ? b[13] : 0u;
    switch (st) {
    case TG_ERR_TRUNCATED:
        if (n < TG_MIN_FRAME_BYTES) {
            return codec_error(st, "datagram of %zu bytes, a frame has at least %u", n, TG_MIN_FRAME_BYTES);
        }
        return codec_error(st, "payload_len %zu at offset 13 needs a %zu-byte datagram, got %zu", plen,
                           plen + TG_MIN_FRAME_BYTES, n);
    case TG_ERR_BAD_MAGIC:
        return codec_error(st, "magic 0x%04x at offset 0, expected 0x%04x", (unsigned)(b[0] | (b[1] << 8)), TG_MAGIC);
    case TG_ERR_BAD_VERSION:
        return codec_error(st, "version %u at offset 2, this codec speaks %u", (unsigned)b[2], TG_PROTOCOL_VERSION);
    case TG_ERR_TABLE_MISMATCH:
        return codec_error(st, "table_tag 0x%04x at offset 6, ours is 0x%04x: the sender was built from another "
                               "messages.json", (unsigned)(b[6] | (b[7] << 8)), (unsigned)(th & 0xFFFFu));
    case TG_ERR_BAD_MAC:
        return codec_error(st, "MAC at offset %zu does not match (wrong key, corrupted or forged frame)",
                           TG_HEADER_BYTES + plen);
    case TG_ERR_UNKNOWN_TYPE:
        return codec_error(st, "type %u at offset 3 is not in the message table", (unsigned)b[3]);
    case TG_ERR_LENGTH_MISMATCH:
        if (n != plen + TG_MIN_FRAME_BYTES) {
            return codec_error(st, "payload_len %zu at offset 13 gives a %zu-byte frame, the datagram has %zu", plen,
                               plen + TG_MIN_FRAME_BYTES, n);
        }
        return codec_error(st, "payload_len %zu at offset 13 is not the size %s's fields imply", plen,
                           tg_msg_type_name(b[3]) ? tg_msg_type_name(b[3]) : "?");
    case TG_ERR_BAD_FIELD:
        if ((b[12] & (uint8_t)~TG_FLAGS_KNOWN) != 0u) {
            return codec_error(st, "flags 0x%02x at offset 12 set reserved bits", (unsigned)b[12]);
        }
        return codec_error(st, "a count in the %s payload is above its maximum",
                           tg_msg_type_name(b[3]) ? tg_msg_type_name(b[3]) : "?");
    default:
        return codec_error(st, "the frame was refused");
    }
}

static int cmd_decode(const uint8_t key[TG_KEY_BYTES], const char *hex, const char *table_hash)
{
    uint32_t th = TG_TABLE_HASH;
    const char *text = hex;
    size_t len = 0;
    uint8_t bytes[TG_MAX_FRAME_BYTES + 1]; /* one more than a frame may have: longer is refused anyway */
    static uint8_t big[MAX_INPUT_BYTES / 2 + 1];
    long n;
    tg_frame_t frame;
    tg_status_t st;
    if (table_hash != NULL) {
        char *end = NULL;
        unsigned long long v;
        errno = 0;
        v = strtoull(table_hash, &end, 0);
        if (table_hash[0] == '\0' || table_hash[0] == '-' || *end != '\0' || errno == ERANGE) {
            return usage_error("--table-hash: '%s' is not an integer", table_hash);
        }
        if (v > 0xFFFFFFFFull) {
            return usage_error("--table-hash: %llu is outside 0..4294967295", v);
        }
        th = (uint32_t)v;
    }
    if (hex == NULL || strcmp(hex, "-") == 0) {
        const char *why = "";
        text = read_all(NULL, &len, &why);
        if (text == NULL) {
            return usage_error("stdin: cannot read (%s)", why);
        }
    } else {
        len = strlen(hex);
    }
    n = parse_hex(text, len, big, sizeof big);
    if (n < 0) {
        return codec_error(TG_ERR_BAD_FIELD, "input: not an even number of hex digits");
    }
    if ((size_t)n > sizeof bytes) {
        /* longer than any frame: still decoded in the SPEC's order, from the full datagram */
        st = tg_decode_frame(big, (size_t)n, key, th, &frame);
        return decode_error(st == TG_OK ? TG_ERR_LENGTH_MISMATCH : st, big, (size_t)n, th);
    }
    memcpy(bytes, big, (size_t)n);
    st = tg_decode_frame(bytes, (size_t)n, key, th, &frame);
    if (st != TG_OK) {
        return decode_error(st, bytes, (size_t)n, th);
    }
    tg_frame_to_json(stdout, &frame);
    return 0;
}

int main(int argc, char **argv)
{
    const char *cmd = NULL, *key_hex = NULL, *key_file = NULL, *table_hash = NULL, *positional = NULL;
    int only_positional = 0;
    uint8_t key[TG_KEY_BYTES];
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char **slot = NULL;
        const char *name = NULL;
        if (!only_positional && (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0)) {
            fputs(usage_text, stdout);
            return 0;
        }
        if (!only_positional && strcmp(a, "--") == 0) {
            only_positional = 1;
            continue;
        }
        if (!only_positional && strncmp(a, "--", 2) == 0) {
            const char *eq = strchr(a, '=');
            size_t nl = eq ? (size_t)(eq - a) : strlen(a);
            if (nl == 9 && strncmp(a, "--key-hex", nl) == 0) {
                slot = &key_hex;
                name = "--key-hex";
            } else if (nl == 10 && strncmp(a, "--key-file", nl) == 0) {
                slot = &key_file;
                name = "--key-file";
            } else if (nl == 12 && strncmp(a, "--table-hash", nl) == 0) {
                slot = &table_hash;
                name = "--table-hash";
            } else {
                return usage_error("unknown option '%s'", a);
            }
            if (eq) {
                *slot = eq + 1;
            } else if (i + 1 < argc) {
                *slot = argv[++i];
            } else {
                return usage_error("%s needs a value", name);
            }
            continue;
        }
        if (cmd == NULL) {
            cmd = a;
        } else if (positional == NULL) {
            positional = a;
        } else {
            return usage_error("unexpected argument '%s'", a);
        }
    }
    if (cmd == NULL) {
        return usage_error("give a command: encode or decode");
    }
    if (strcmp(cmd, "encode") != 0 && strcmp(cmd, "decode") != 0) {
        return usage_error("unknown command '%s' (commands: encode, decode)", cmd);
    }
    if (key_hex != NULL && key_file != NULL) {
        return usage_error("give only one of --key-hex and --key-file");
    }
    if (table_hash != NULL && strcmp(cmd, "encode") == 0) {
        return usage_error("--table-hash is a decode option");
    }
    if (load_key(key_hex, key_file, key) != 0) {
        return 2;
    }
    return strcmp(cmd, "encode") == 0 ? cmd_encode(key, positional) : cmd_decode(key, positional, table_hash);
}
