// sil_rig.h (POSIX): a strut and a minimal base station wired together in one process, on the
// built-in plant, a stepped clock and in-memory datagrams. The firmware tests use it; real bytes
// still go through the codec both ways (the base side encodes and MACs every frame it sends and
// decodes, with a replay guard, every frame it receives).
#pragma once
#include <stdint.h>

#include "battery_sense.h"
#include "clock.h"
#include "console_port.h"
#include "datagram_link.h"
#include "motor_driver.h"
#include "plant_port.h"
#include "storage.h"
#include "strain_sensor.h"
#include "strut.h"
#include "tg_proto.h"

namespace tg {

// One strut on the built-in plant. local_start_ms: the strut's clock at construction (struts boot
// at different times, so their clocks differ).
class SilRig {
public:
    SilRig(uint8_t strut_id, const uint8_t key[32], float l0_mm = 200.0f, float l1_mm = 200.0f,
           uint32_t local_start_ms = 1000);
    // Writes the reference calibration of this strut's sensors (as a provisioning step would).
    void calibrate();
    // Advances the strut's clock by us, stepping plant and firmware every 1 ms (or less).
    void advance_us(uint64_t us);
    uint32_t local_ms() { return clock.now_ms(); }

    PosixClock clock;
    PlantPort plant;
    PosixMotorDriver motors;
    PosixStrainSensor strain;
    MemoryDatagram net;
    PosixStorage storage;
    PosixConsolePort console;
    PosixBattery battery;  // not measured until a test sets it
    Strut strut;
    uint8_t id;
};

// A base station of one robot: encodes commands to the rigs, heartbeats, and decodes what they
// send. Time is its own clock (base_ms), stepped with the rigs by run_ms().
class BaseSim {
public:
    static constexpr int kInbox = 256;
    BaseSim(const uint8_t key[32], SilRig *const *rigs, int nrigs, uint32_t base_start_ms = 500000);

    // Sends frame f (type and msg set) to dst (a strut node or TG_NODE_ALL_STRUTS) with ACK_REQ.
    void send(tg_frame_t *f, uint8_t dst, bool ack_req = true);
    // Sends the same datagram again with the RETRY flag (new counter, same seq).
    void resend_last_as_retry();
    void send_raw(int rig, const uint8_t *buf, size_t len);
    void heartbeat();
    // Runs all rigs for ms (1 ms steps), heartbeats every hb_period_ms (0: none), collecting frames.
    void run_ms(uint32_t ms);
    // The start of most protocol tests: 300 ms of heartbeats (the struts see a live link), then ARM
    // to dst and 20 ms for it to act. Arming succeeds only on calibrated struts (SilRig::calibrate).
    void link_and_arm(uint8_t dst);
    // Frames received so far from the struts (decoded, MAC-checked); clear() forgets them.
    int count() const { return n_; }
    const tg_frame_t &frame(int i) const { return inbox_[i]; }
    uint32_t frame_time_ms(int i) const { return inbox_ms_[i]; }
    int count_type(uint8_t type, uint8_t src = 0xFF) const;
    // Index of the last frame of type from src (0xFF: any), -1 when none.
    int last(uint8_t type, uint8_t src = 0xFF) const;
    void clear() { n_ = 0; }
    // Answers every STEP_REACHED with an ACK, and STEP_ADVANCE once all rigs reached a step
    // (the base station's rule). Off: the test decides.
    bool auto_advance = false;
    bool auto_ack = true;
    uint32_t hb_period_ms = 100;
    uint32_t base_ms;
    uint32_t rx_errors = 0;
    // TELEMETRY is counted and its newest per strut kept, but stored in the inbox only when asked.
    bool keep_telemetry = false;
    uint32_t telemetry_count = 0;
    tg_msg_telemetry_t last_telemetry[4] = {};

private:
    void collect();
    void on_step_reached(const tg_frame_t &f);
    uint8_t key_[32];
    SilRig *rigs_[3];
    int nrigs_;
    uint32_t boot_id_ = 7;
    uint32_t counter_ = 0;
    uint16_t seq_ = 0;
    tg_frame_t last_sent_{};
    uint8_t last_dst_ = 0;
    tg_receiver_t rx_{};
    tg_frame_t inbox_[kInbox];
    uint32_t inbox_ms_[kInbox] = {};
    int n_ = 0;
    uint32_t next_hb_ms_ = 0;
    // auto-advance bookkeeping: which rigs reached which step of which exec
    uint16_t adv_exec_ = 0;
    uint8_t adv_step_ = 0;
    uint8_t adv_mask_ = 0;
    uint8_t adv_prim_ = 0;
    uint8_t adv_nsteps_ = 0;

public:
    // Number of steps of the primitive being auto-advanced (to send "done" = nsteps).
    void expect_steps(uint8_t n) { adv_nsteps_ = n; }
};

}  // namespace tg
