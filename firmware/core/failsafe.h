// failsafe.h: the pieces that stop motors whatever the rest of the firmware wants.
//   HeartbeatWatch  motors brake when no valid heartbeat came for timeout_ms (judged when the receive
//                   queue has just been read), and the driver goes to standby kStandbyAfterMs later
//                   (both within 250 ms with timeout <= 200 ms)
//   StillAtFull     one direction of a motor's command held at (nearly) full while the tendon
//                   length moves less than kMinMoveMm for hold_ms, on kConfirmSamples samples in
//                   a row (a late tick otherwise judges a length that is still stale)
//   StallDetector   winding in (shortening) at full command without motion for stall_ms: a jam
//   SlackDetector   paying out (lengthening) at full command without motion for kSlackMs: slack
//   TendonGuard     the slack rule around both (protocol/SPEC.md section 6, "Slack tendons"):
//                   a tendon paid out at full command whose length stops growing is SLACK-HELD
//                   (braked, no fault, counts as arrived) until its target changes or its length
//                   rises past target + tolerance; winding in against a jam is a STALL (fault)
//   limit_target / limit_output  tendon lengths stay inside the configured hard limits: targets
//                   are clamped, and an output that would drive a tendon further past a limit is 0
#pragma once
#include <stdint.h>

namespace tg {

class HeartbeatWatch {
public:
    static constexpr uint32_t kStandbyAfterMs = 30;
    void configure(uint32_t timeout_ms) { timeout_ms_ = timeout_ms; }
    void feed(uint32_t now_ms)
    {
        last_ms_ = now_ms;
        seen_ = true;
    }
    void forget() { seen_ = false; }
    bool seen() const { return seen_; }
    // The receive queue has been read up to now_ms: every datagram that had arrived by then is
    // handled. The loop calls this after its receive pass.
    void drained(uint32_t now_ms)
    {
        drained_ms_ = now_ms;
        drained_seen_ = true;
    }
    // Time since the last heartbeat (a large value when none was seen). A heartbeat stamped after
    // now_ms (now_ms read earlier in the same pass) is 0 ms old, not 49 days: the unsigned
    // difference wrapped and made an armed strut send HELLO while receiving heartbeats.
    uint32_t age_ms(uint32_t now_ms) const
    {
        if (!seen_) return 0xFFFFFFFFu;
        int32_t d = (int32_t)(now_ms - last_ms_);
        return d > 0 ? (uint32_t)d : 0u;
    }
    // No heartbeat for timeout_ms, judged at the last drain of the receive queue (at now_ms before the
    // first): a strut that was itself stalled (a host that descheduled the SIL process, a long
    // blocking call on the board) first reads the heartbeats that queued up meanwhile, instead of
    // faulting on a gap that was its own. Detection waits at most for the next receive pass.
    bool expired(uint32_t now_ms) const
    {
        if (!seen_) return true;
        uint32_t at = drained_seen_ ? drained_ms_ : now_ms;
        return (int32_t)(at - last_ms_) > (int32_t)timeout_ms_;
    }

private:
    uint32_t timeout_ms_ = 200;
    uint32_t last_ms_ = 0;
    uint32_t drained_ms_ = 0;
    bool seen_ = false;
    bool drained_seen_ = false;
};

// Watches one direction of a motor's command. Anchors (length, time) when watching starts and
// whenever the length has moved more than kMinMoveMm from the anchor; fires once hold_ms have
// passed since the anchor on kConfirmSamples consecutive samples. Any sample below full command
// in the watched direction resets the watch.
class StillAtFull {
public:
    static constexpr float kMinMoveMm = 2.0f;
    static constexpr float kFullFraction = 0.9f;
    // The lengths come through a median of three, so after a late tick (a busy host in SIL) the
    // first sample or two still show the length from before the gap; three in a row are fresh.
    static constexpr uint8_t kConfirmSamples = 3;
    // direction: +1 watches lengthening commands (cmd >= 0.9 max_pwm), -1 shortening ones.
    void configure(int8_t direction, uint32_t hold_ms, float max_pwm)
    {
        dir_ = direction >= 0 ? 1.0f : -1.0f;
        hold_ms_ = hold_ms;
        full_ = max_pwm * kFullFraction;
    }
    void reset()
    {
        active_ = false;
        over_ = 0;
    }
    // One sample (cmd: signed PWM fraction, positive lengthens); true when the motor is at full
    // command in the watched direction and the length has not moved for hold_ms (confirmed).
    bool update(float cmd, float length_mm, uint32_t now_ms);

private:
    float dir_ = 1.0f;
    uint32_t hold_ms_ = 600;
    float full_ = 0.63f;
    bool active_ = false;
    float anchor_mm_ = 0.0f;
    uint32_t anchor_ms_ = 0;
    uint8_t over_ = 0;  // consecutive samples past hold_ms
};

// Winding in at full command with the length still for stall_ms (STALL_MS, 600 ms by default): the
// winch is jammed or the tendon is caught; MOTOR_STALL. Lengthening is the SlackDetector's: a
// strut without a winch encoder cannot tell a jammed winch from a slack tendon while paying out.
class StallDetector {
public:
    static constexpr float kStallMinMm = StillAtFull::kMinMoveMm;
    static constexpr float kFullFraction = StillAtFull::kFullFraction;
    static constexpr uint8_t kConfirmSamples = StillAtFull::kConfirmSamples;
    void configure(uint32_t stall_ms, float max_pwm) { w_.configure(-1, stall_ms, max_pwm); }
    void reset() { w_.reset(); }
    // One sample; returns true when the motor is stalled (only ever while winding in).
    bool update(float cmd, float length_mm, uint32_t now_ms) { return w_.update(cmd, length_mm, now_ms); }

private:
    StillAtFull w_;
};

// Paying out at full command with the length still for kSlackMs: the tendon is slack (the robot's
// shape does not let it lengthen) or the winch is jammed; either way paying out more only winds
// slack off the winch that the next shape must wind back in first (sim/README.md, "What is
// validated": the firmware-style cycle paid slack tendons out to 240 mm and collapsed the robot;
// the authors' simulator never pays out a slack tendon). kSlackMs is half the default STALL_MS so
// that a lengthening tendon is held well before any stall check could judge it, and long enough
// that a tendon that is lengthening (at least 2 mm per 300 ms, 6.7 mm/s, against 50-80 mm/s at
// full command on the robot's 220 rpm, 3.5 mm winches) is never judged slack.
class SlackDetector {
public:
    static constexpr uint32_t kSlackMs = 300;
    static constexpr float kSlackMinMm = StillAtFull::kMinMoveMm;
    void configure(float max_pwm) { w_.configure(+1, kSlackMs, max_pwm); }
    void reset() { w_.reset(); }
    // One sample; returns true when the tendon is slack (only ever while lengthening).
    bool update(float cmd, float length_mm, uint32_t now_ms) { return w_.update(cmd, length_mm, now_ms); }

private:
    StillAtFull w_;
};

// The slack rule for one driven tendon, run every control tick after the controller (the strut,
// firmware/tools/slack_trace.cpp and the simulator's mirror all run exactly this):
//   held:     the output is 0 (the caller brakes the motor and resets its PID) until the target
//             differs from the one it was held at, or the length exceeds target + tol_mm; then
//             the detectors start afresh and this tick's u is judged as below
//   stall:    StallDetector fired (winding in): the output is 0, latched until reset()
//   slack:    SlackDetector fired (paying out): held from this tick on (newly_held() this tick)
//   run:      otherwise the output is u
class TendonGuard {
public:
    enum State : uint8_t { kRun = 0, kSlack = 1, kStall = 2 };
    void configure(uint32_t stall_ms, float max_pwm)
    {
        stall_.configure(stall_ms, max_pwm);
        slack_.configure(max_pwm);
    }
    // Fresh detectors, not held, no stall latched.
    void reset();
    // One tick. u: the controller's output (signed PWM fraction, positive lengthens, after the
    // hard-limit check); length_mm: the filtered measured length; target_mm, tol_mm: the current
    // target and the step tolerance. *u_out: the command to apply (0 when held or stalled).
    State update(float u, float length_mm, float target_mm, float tol_mm, uint32_t now_ms, float *u_out);
    bool held() const { return held_; }
    // True on the tick that made the tendon slack-held (for the strut's one LOG line).
    bool newly_held() const { return newly_; }
    float held_target_mm() const { return held_target_mm_; }

private:
    StallDetector stall_;
    SlackDetector slack_;
    bool held_ = false;
    bool newly_ = false;
    bool stalled_ = false;
    float held_target_mm_ = 0.0f;
};

// Clamps target into [lo, hi]; sets *clamped when it had to.
float limit_target(float target_mm, float lo, float hi, bool *clamped);
// 0 when out would drive a tendon at length_mm further beyond [lo, hi] (positive lengthens).
float limit_output(float out, float length_mm, float lo, float hi);

}  // namespace tg
