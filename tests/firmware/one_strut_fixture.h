// one_strut_fixture.h: one strut (id 1) on the built-in plant, calibrated, heartbeating and armed,
// for the Unity tests that drive a strut through the real protocol (test_core_failsafe,
// test_core_slack). Header only: PlatformIO puts the test folder's root on every suite's include
// path (and compiles .c/.cpp files there into every suite), cmake/UnityTests.cmake does the same.
#pragma once
#include <stdint.h>

#include "sil_rig.h"

struct OneStrut {
    tg::SilRig rig;
    tg::SilRig *rigs[1] = {&rig};
    tg::BaseSim base;
    const tg::StrutWiring *w = tg::wiring_for(1);
    explicit OneStrut(const uint8_t *key) : rig{1, key, 200.0f, 200.0f}, base{key, rigs, 1}
    {
        rig.calibrate();
        base.link_and_arm(TG_NODE_STRUT1);
    }
    // SET_TARGETS for the strut's two tendons (0.1 mm); every other tendon "leave unchanged".
    void targets(uint16_t a, uint16_t b)
    {
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_SET_TARGETS);
        for (int i = 0; i < 6; ++i) f.msg.set_targets.targets_dmm[i] = 0xFFFF;
        f.msg.set_targets.targets_dmm[w->motor_tendon[0]] = a;
        f.msg.set_targets.targets_dmm[w->motor_tendon[1]] = b;
        base.send(&f, TG_NODE_STRUT1);
    }
};
