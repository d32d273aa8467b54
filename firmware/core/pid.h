// pid.h: the per-tendon length controller (fixed sample time, Brett Beauregard's habits).
//
// u = kp*e + I - kd*d(meas)/dt with e = target - meas in mm and u a signed PWM fraction
// (positive lengthens the tendon). Derivative on measurement (no kick on a target step), low-pass
// filtered; integral clamped to the output range and only integrated when the output is not
// saturated in the direction of the error (conditional integration); output limited to
// [-max_pwm, max_pwm]; inside the deadband the output is 0; a non-zero output is raised to at
// least min_pwm so the motor overcomes stiction.
#pragma once

namespace tg {

// The derivative's low-pass time constant the strut uses (not a CONFIG parameter); the simulator's
// firmware mirror reads it through `tg-pid-trace --defaults`.
constexpr float kPidDerivTauS = 0.02f;

struct PidSettings {
    float kp;           // PWM fraction per mm
    float ki;           // PWM fraction per (mm * s)
    float kd;           // PWM fraction per (mm / s)
    float max_pwm;      // output limit, 0..1
    float min_pwm;      // stiction floor for a non-zero output, 0..max_pwm
    float deadband_mm;  // |e| at or below this gives output 0
    float d_tau_s;      // derivative low-pass time constant, s
};

class TendonPid {
public:
    // dt_s: the fixed sample time (1 / loop rate).
    void configure(const PidSettings &s, float dt_s);
    // Bumpless restart at the current measurement (integral 0, derivative 0).
    void reset(float meas_mm);
    // One sample: returns the output in [-max_pwm, max_pwm].
    float update(float target_mm, float meas_mm);
    float integral() const { return integ_; }
    bool saturated() const { return saturated_; }

private:
    PidSettings s_{};
    float dt_ = 0.005f;
    float d_alpha_ = 1.0f;
    float integ_ = 0.0f;
    float prev_meas_ = 0.0f;
    float d_filt_ = 0.0f;
    bool have_prev_ = false;
    bool saturated_ = false;
};

}  // namespace tg
