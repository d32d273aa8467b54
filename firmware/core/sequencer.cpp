// sequencer.cpp: see sequencer.h.
#include "sequencer.h"

#include <string.h>

namespace tg {

void Sequencer::clear()
{
    for (Primitive &p : slots_) p.id = kNoPrimitive;
    phase_ = kIdle;
    run_ = nullptr;
}

const Primitive *Sequencer::find(uint8_t id) const
{
    if (id == kNoPrimitive) return nullptr;
    for (const Primitive &p : slots_) {
        if (p.id == id && p.nsteps > 0) return &p;
    }
    return nullptr;
}

uint8_t Sequencer::loaded_count() const
{
    uint8_t n = 0;
    for (const Primitive &p : slots_) n = (uint8_t)(n + (p.id != kNoPrimitive && p.nsteps > 0));
    return n;
}

bool Sequencer::load(uint8_t id, uint8_t nsteps, const PrimitiveStep *steps)
{
    if (id == kNoPrimitive || nsteps == 0 || nsteps > kMaxSteps || steps == nullptr) return false;
    for (uint8_t i = 0; i < nsteps; ++i) {
        if (steps[i].tolerance_dmm == 0) return false;
    }
    Primitive *slot = const_cast<Primitive *>(find(id));
    if (slot != nullptr && running() && slot == run_) return false;  // never rewrite a running primitive
    if (slot == nullptr) {
        for (Primitive &p : slots_) {
            if (p.id == kNoPrimitive || p.nsteps == 0) {
                slot = &p;
                break;
            }
        }
    }
    if (slot == nullptr) return false;
    slot->id = id;
    slot->nsteps = nsteps;
    memcpy(slot->steps, steps, nsteps * sizeof(PrimitiveStep));
    return true;
}

bool Sequencer::start(uint8_t id, uint16_t exec_id, uint32_t start_base_ms)
{
    const Primitive *p = find(id);
    if (p == nullptr) return false;
    run_ = p;
    exec_id_ = exec_id;
    start_base_ms_ = start_base_ms;
    phase_ = kWaitingStart;
    step_ = 0;
    reported_ = false;
    have_next_ = false;
    err_[0] = err_[1] = 0.0f;
    return true;
}

void Sequencer::begin_step(uint8_t s, uint32_t local_ms, uint32_t base_ms, Events &ev)
{
    step_ = s;
    step_start_ms_ = local_ms;
    reported_ = false;
    ev.step_started = true;
    ev.start_base_ms = base_ms;
}

bool Sequencer::advance(uint16_t exec_id, uint8_t id, uint8_t step, uint32_t start_base_ms)
{
    if (phase_ != kStepping || exec_id != exec_id_ || id != run_->id) return false;
    if (have_next_ && step == next_step_) return true;  // a retry of the advance still waiting
    if (step == step_) return true;                     // repeat of the current step
    if (have_next_ || step != step_ + 1 || step > run_->nsteps) return false;
    // Applied by update() once the base clock reaches start_base_ms.
    have_next_ = true;
    next_step_ = step;
    next_start_base_ = start_base_ms;
    return true;
}

void Sequencer::update(uint32_t local_ms, uint32_t base_ms, const float len_mm[2], const bool valid[2],
                       Events &ev, const bool *slack_held)
{
    ev = Events{};
    if (phase_ == kDone) {
        if (run_ != nullptr && !reported_) {
            ev.done = true;
            reported_ = true;
        }
        return;
    }
    if (phase_ == kWaitingStart) {
        if ((int32_t)(base_ms - start_base_ms_) < 0) return;
        phase_ = kStepping;
        begin_step(0, local_ms, base_ms, ev);
    } else if (phase_ != kStepping) {
        return;
    } else if (have_next_ && (int32_t)(base_ms - next_start_base_) >= 0) {
        have_next_ = false;
        if (next_step_ >= run_->nsteps) {
            phase_ = kDone;
            ev.done = true;
            reported_ = true;
            return;
        }
        begin_step(next_step_, local_ms, base_ms, ev);
    }
    const PrimitiveStep &st = run_->steps[step_];
    float tol = (float)st.tolerance_dmm * 0.1f;
    bool within = true;
    for (uint8_t m = 0; m < 2; ++m) {
        err_[m] = (float)st.target_dmm[m] * 0.1f - len_mm[m];
        bool arrived = slack_held != nullptr && slack_held[m] && !ev.step_started;  // slack rule
        if (!valid[m] || (!arrived && (err_[m] > tol || err_[m] < -tol))) within = false;
    }
    if (within && !reported_) {
        reported_ = true;
        ev.reached = true;
    }
    if (st.timeout_ms != 0 && (uint32_t)(local_ms - step_start_ms_) > st.timeout_ms) {
        phase_ = kTimedOut;
        ev.timed_out = true;
    }
}

bool Sequencer::targets_mm(float out[2]) const
{
    if (run_ == nullptr || phase_ == kIdle || phase_ == kWaitingStart) return false;
    const PrimitiveStep &st = run_->steps[step_ < run_->nsteps ? step_ : run_->nsteps - 1];
    out[0] = (float)st.target_dmm[0] * 0.1f;
    out[1] = (float)st.target_dmm[1] * 0.1f;
    return true;
}

float Sequencer::tolerance_mm() const
{
    if (run_ == nullptr || phase_ == kIdle) return 0.0f;
    return (float)run_->steps[step_ < run_->nsteps ? step_ : run_->nsteps - 1].tolerance_dmm * 0.1f;
}

}  // namespace tg
