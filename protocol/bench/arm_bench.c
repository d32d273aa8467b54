/*
 * The same receive path as decode_bench.c, as a bare Cortex-M0+ program for instruction counting
 * under qemu-arm (protocol/bench/decode_cost.py): no C library start-up, no I/O; _start decodes
 * and verifies one TELEMETRY frame TG_BENCH_FRAMES times and exits through the Linux exit call
 * (status 0 when every frame was accepted), which qemu-arm's user mode provides.
 * Built with the flags of scripts/check_arm_budget.py (-mcpu=cortex-m0plus -mthumb -Os).
 */
#include "tg_proto.h"

#ifndef TG_BENCH_FRAMES
#define TG_BENCH_FRAMES 1
#endif

static const uint8_t key[TG_KEY_BYTES] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

__attribute__((noreturn)) static void sys_exit(int status)
{
    register int r0 __asm__("r0") = status;
    register int r7 __asm__("r7") = 1; /* Linux EABI exit */
    __asm__ volatile("svc 0" : : "r"(r0), "r"(r7));
    for (;;) {
    }
}

static tg_frame_t f, out;
static tg_replay_guard_t guard;
static tg_key_t prepared;
static uint8_t buf[TG_MAX_FRAME_BYTES];

__attribute__((noreturn)) void _start(void);
void _start(void)
{
    size_t len = 0;
    unsigned ok = 0;
    tg_frame_clear(&f, TG_MSG_TELEMETRY);
    f.header.src = TG_NODE_STRUT0;
    f.header.boot_id = 7;
    f.header.counter = 1000;
    f.msg.telemetry.time_ms = 123456u;
    f.msg.telemetry.length_dmm[0] = 1500u;
    f.msg.telemetry.motor_cmd[1] = -250;
    if (tg_encode_frame(&f, key, TG_TABLE_HASH, buf, sizeof buf, &len) != TG_OK) {
        sys_exit(2);
    }
    if (tg_key_init(&prepared, key) != TG_OK) {
        sys_exit(3);
    }
    tg_replay_init(&guard);
    __asm__ volatile("nop\n nop\n nop" ::: "memory"); /* marker: the timed loop starts here */
    for (unsigned i = 0; i < TG_BENCH_FRAMES; i++) {
        if (tg_decode_frame_prepared(buf, len, &prepared, TG_TABLE_HASH, &out) == TG_OK &&
            tg_replay_check(&guard, &out.header) == TG_OK) {
            ok++;
        }
    }
    sys_exit(ok == TG_BENCH_FRAMES ? 0 : 1);
}
