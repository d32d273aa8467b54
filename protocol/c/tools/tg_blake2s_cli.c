/*
 * tg-blake2s: host-only test driver of the C BLAKE2s, for the pytest cross-check against Python's
 * hashlib (tests/python/protocol_c/test_blake2s_hashlib.py). Reads lines
 *     DIGEST_LEN KEY_HEX MSG_HEX        ("-" for an empty key or message)
 * from stdin and prints one lowercase hex digest per line; a bad line prints "error: ..." on
 * stderr and exits 1. -h / --help prints this usage.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tg_blake2s.h"

static long unhex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = strlen(s);
    if (strcmp(s, "-") == 0) {
        return 0;
    }
    if (n % 2u != 0u || n / 2u > cap) {
        return -1;
    }
    for (size_t i = 0; i < n / 2u; i++) {
        unsigned v;
        if (sscanf(s + 2u * i, "%2x", &v) != 1) {
            return -1;
        }
        out[i] = (uint8_t)v;
    }
    return (long)(n / 2u);
}

int main(int argc, char **argv)
{
    static char line[8192];
    static char key_hex[8192], msg_hex[8192];
    static uint8_t key[64], msg[4096], out[32];
    unsigned long lineno = 0;
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        puts("usage: tg-blake2s < lines of 'DIGEST_LEN KEY_HEX MSG_HEX' ('-' = empty); prints one hex digest per line");
        return 0;
    }
    while (fgets(line, sizeof line, stdin) != NULL) {
        unsigned dlen = 0;
        long kl, ml;
        lineno++;
        if (sscanf(line, "%u %8191s %8191s", &dlen, key_hex, msg_hex) != 3) {
            fprintf(stderr, "error: line %lu: expected DIGEST_LEN KEY_HEX MSG_HEX\n", lineno);
            return 1;
        }
        kl = unhex(key_hex, key, sizeof key);
        ml = unhex(msg_hex, msg, sizeof msg);
        if (kl < 0 || ml < 0) {
            fprintf(stderr, "error: line %lu: bad hex\n", lineno);
            return 1;
        }
        if (tg_blake2s(out, dlen, kl ? key : NULL, (size_t)kl, msg, (size_t)ml) != TG_OK) {
            fprintf(stderr, "error: line %lu: digest length %u or key length %ld out of range\n", lineno, dlen, kl);
            return 1;
        }
        for (unsigned i = 0; i < dlen; i++) {
            printf("%02x", (unsigned)out[i]);
        }
        putchar('\n');
    }
    return 0;
}
