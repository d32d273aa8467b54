/*
 * The receive path's cost per telemetry frame, for protocol/bench/decode_cost.py: encodes one
 * TELEMETRY frame, prepares the key once (as tg_receiver_init does), then N times decodes and verifies it (steps 1-8 including the BLAKE2s MAC)
 * and runs the replay check (step 9), as a strut or the base station does per datagram.
 * Usage: decode_bench N    (prints a checksum so the work cannot be optimised away)
 */
#include <stdio.h>
#include <stdlib.h>

#include "tg_proto.h"

int main(int argc, char **argv)
{
    static const uint8_t key[TG_KEY_BYTES] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                              16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
    tg_frame_t f, out;
    tg_replay_guard_t guard;
    tg_key_t prepared;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t len = 0;
    unsigned long n = argc > 1 ? strtoul(argv[1], NULL, 10) : 1000ul, ok = 0, sum = 0;
    tg_frame_clear(&f, TG_MSG_TELEMETRY);
    f.header.src = TG_NODE_STRUT0;
    f.header.boot_id = 7;
    f.header.counter = 1000;
    f.msg.telemetry.time_ms = 123456u;
    f.msg.telemetry.length_dmm[0] = 1500u;
    f.msg.telemetry.motor_cmd[1] = -250;
    if (tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len) != TG_OK) {
        fputs("decode_bench: encode failed\n", stderr);
        return 1;
    }
    if (tg_key_init(&prepared, key) != TG_OK) {
        return 1;
    }
    tg_replay_init(&guard);
    for (unsigned long i = 0; i < n; i++) {
        if (tg_decode_frame_prepared(buf, len, &prepared, TG_TABLE_HASH, &out) == TG_OK && tg_replay_check(&guard, &out.header) == TG_OK) {
            ok++;
            sum += out.msg.telemetry.time_ms;
        }
    }
    printf("decode_bench: %lu of %lu frames (%zu bytes) accepted, checksum %lu\n", ok, n, len, sum);
    return ok == n ? 0 : 1;
}
