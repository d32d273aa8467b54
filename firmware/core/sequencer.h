// sequencer.h: stored motion primitives and their synchronised execution.
//
// A primitive is up to kMaxSteps target shapes for this strut's two driven tendons (0.1 mm), each
// with a tolerance and a timeout. EXECUTE starts one at a base-clock time; the strut then holds
// each step's targets, reports STEP_REACHED once when its own two tendons are within tolerance,
// (a slack-held tendon, failsafe.h TendonGuard, counts as within), and moves on only when the base station's STEP_ADVANCE (sent once all three struts reached the
// step) arrives. A step that has not been advanced within its timeout (measured on the local
// clock from the step's start) ends the run: the strut holds where it is and raises STEP_TIMEOUT.
// No traffic from the base station is needed while a step runs.
#pragma once
#include <stdint.h>

namespace tg {

struct PrimitiveStep {
    uint16_t target_dmm[2];  // motor 0 / motor 1 tendon targets, 0.1 mm
    uint16_t tolerance_dmm;
    uint16_t timeout_ms;  // 0: no timeout
};

struct Primitive {
    uint8_t id;  // kNoPrimitive: free slot
    uint8_t nsteps;
    PrimitiveStep steps[16];
};

class Sequencer {
public:
    static constexpr uint8_t kMaxSteps = 16;
    static constexpr uint8_t kSlots = 12;  // the paper's 11 and a spare
    static constexpr uint8_t kNoPrimitive = 255;

    enum Phase : uint8_t { kIdle, kWaitingStart, kStepping, kDone, kTimedOut };

    // What one update() asks the strut to do.
    struct Events {
        bool step_started;  // a step began (step(), started at base time start_base_ms)
        uint32_t start_base_ms;
        bool reached;    // send STEP_REACHED(status 0) for step()
        bool timed_out;  // send STEP_REACHED(status 1) + FAULT STEP_TIMEOUT; the run ended
        bool done;       // the last STEP_ADVANCE arrived: the run ended normally
    };

    void clear();
    // Stores (or replaces) primitive id with nsteps steps. false: bad arguments or no free slot.
    bool load(uint8_t id, uint8_t nsteps, const PrimitiveStep *steps);
    bool has(uint8_t id) const { return find(id) != nullptr; }
    uint8_t loaded_count() const;

    // Arms a run of primitive id at base time start_ms. false when id is unknown.
    bool start(uint8_t id, uint16_t exec_id, uint32_t start_base_ms);
    void stop() { phase_ = kIdle; }
    // STEP_ADVANCE: true when it applied to this run. The step moves to `step` (or the primitive
    // ends, step == nsteps) at base time start_base_ms, or at once when that has passed, so that
    // every strut begins together even when one of them got the frame only on a retry. A repeat
    // (a retried frame) is accepted without change.
    bool advance(uint16_t exec_id, uint8_t id, uint8_t step, uint32_t start_base_ms);

    // One control tick. len_mm: this strut's two driven tendon lengths (valid[]: sensor usable).
    // slack_held (may be null): the tendon is slack-held by the slack rule and counts as within
    // tolerance (its error is still reported). Not on the update that begins a step: a hold
    // belongs to the previous step's target, and the strut releases it when the target changed.
    void update(uint32_t local_ms, uint32_t base_ms, const float len_mm[2], const bool valid[2], Events &ev,
                const bool *slack_held = nullptr);

    bool running() const { return phase_ == kWaitingStart || phase_ == kStepping; }
    Phase phase() const { return phase_; }
    uint8_t primitive_id() const { return phase_ == kIdle ? kNoPrimitive : run_->id; }
    uint16_t exec_id() const { return exec_id_; }
    uint8_t step() const { return step_; }
    uint8_t nsteps() const { return phase_ == kIdle ? 0 : run_->nsteps; }
    // The current step's targets (valid while stepping, or after done: the last step's).
    bool targets_mm(float out[2]) const;
    float tolerance_mm() const;
    // Latest tracking error of the two tendons (target - length), mm.
    float error_mm(uint8_t m) const { return err_[m]; }

private:
    const Primitive *find(uint8_t id) const;
    void begin_step(uint8_t s, uint32_t local_ms, uint32_t base_ms, Events &ev);

    Primitive slots_[kSlots] = {};
    const Primitive *run_ = nullptr;
    Phase phase_ = kIdle;
    uint16_t exec_id_ = 0;
    uint32_t start_base_ms_ = 0;
    uint8_t step_ = 0;
    uint32_t step_start_ms_ = 0;
    bool reported_ = false;
    bool have_next_ = false;  // a STEP_ADVANCE waiting for its start time
    uint8_t next_step_ = 0;
    uint32_t next_start_base_ = 0;
    float err_[2] = {};
};

}  // namespace tg
