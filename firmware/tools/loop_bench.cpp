// loop_bench (host only, CMake target strut-loop-bench): runs three struts (the real core on the built-in plant, stepped clock, encoded
// frames both ways) through the published forward roll `cycles` times and prints the tick count,
// so that firmware/tools/loop_cost.py can divide callgrind's / lackey's counts by it.
// Not a test (no assertions beyond a sanity exit code): a benchmark program.
//   usage: strut-loop-bench [cycles]
#include <stdio.h>
#include <stdlib.h>

#include "sil_rig.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7,
                          7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7};
// robot_3bar.json gaits_normalised.roll at RANGE 100 mm: 100 + 100 * g, for each strut's two
// tendons (strut_of_motor: 0 -> [2, 4], 1 -> [1, 3], 2 -> [0, 5]), in 0.1 mm.
const uint16_t kRoll[3][3][2] = {
    {{1100, 2000}, {2000, 2000}, {2000, 2000}},
    {{2000, 2000}, {2000, 1000}, {2000, 2000}},
    {{2000, 1100}, {1000, 1100}, {2000, 2000}},
};
}  // namespace

int main(int argc, char **argv)
{
    int cycles = argc > 1 ? atoi(argv[1]) : 2;
    SilRig r0{0, kKey}, r1{1, kKey}, r2{2, kKey};
    SilRig *rigs[3] = {&r0, &r1, &r2};
    BaseSim base{kKey, rigs, 3};
    base.hb_period_ms = 20;  // 50 Hz heartbeats, as the base station sends them
    for (SilRig *r : rigs) r->calibrate();
    base.run_ms(300);
    for (uint8_t s = 0; s < 3; ++s) {
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_LOAD_PRIMITIVE);
        f.msg.load_primitive.primitive_id = 0;
        f.msg.load_primitive.steps_count = 3;
        for (int k = 0; k < 3; ++k) {
            f.msg.load_primitive.steps[k].target_dmm[0] = kRoll[s][k][0];
            f.msg.load_primitive.steps[k].target_dmm[1] = kRoll[s][k][1];
            f.msg.load_primitive.steps[k].tolerance_dmm = 50;
            f.msg.load_primitive.steps[k].timeout_ms = 6000;
        }
        base.send(&f, (uint8_t)(TG_NODE_STRUT0 + s));
    }
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ARM);
    base.send(&f, TG_NODE_ALL_STRUTS);
    base.run_ms(50);
    base.auto_advance = true;
    int done = 0;
    for (int c = 0; c < cycles; ++c) {
        tg_frame_clear(&f, TG_MSG_EXECUTE);
        f.msg.execute.primitive_id = 0;
        f.msg.execute.exec_id = (uint16_t)(c + 1);
        f.msg.execute.start_time_ms = base.base_ms + 50;
        base.send(&f, TG_NODE_ALL_STRUTS);
        for (int t = 0; t < 12000 && !(r0.strut.state() == TG_STATE_HOLDING && t > 100); t += 10) base.run_ms(10);
        done += r0.strut.state() == TG_STATE_HOLDING;
        base.run_ms(200);
    }
    uint32_t ticks = r0.strut.ticks() + r1.strut.ticks() + r2.strut.ticks();
    printf("cycles %d completed %d ticks %u telemetry %u\n", cycles, done, (unsigned)ticks,
           (unsigned)base.telemetry_count);
    return done == cycles ? 0 : 1;
}
