// pid.cpp: see pid.h.
#include "pid.h"

namespace tg {

static float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

void TendonPid::configure(const PidSettings &s, float dt_s)
{
    s_ = s;
    dt_ = dt_s > 0.0f ? dt_s : 0.005f;
    d_alpha_ = s.d_tau_s > 0.0f ? dt_ / (s.d_tau_s + dt_) : 1.0f;
    integ_ = clampf(integ_, -s_.max_pwm, s_.max_pwm);
}

void TendonPid::reset(float meas_mm)
{
    integ_ = 0.0f;
    prev_meas_ = meas_mm;
    d_filt_ = 0.0f;
    have_prev_ = true;
    saturated_ = false;
}

float TendonPid::update(float target_mm, float meas_mm)
{
    if (!have_prev_) reset(meas_mm);
    float e = target_mm - meas_mm;
    float d_meas = (meas_mm - prev_meas_) / dt_;
    prev_meas_ = meas_mm;
    d_filt_ += d_alpha_ * (d_meas - d_filt_);

    if (e <= s_.deadband_mm && e >= -s_.deadband_mm) {
        saturated_ = false;
        return 0.0f;
    }
    float p = s_.kp * e;
    float d = -s_.kd * d_filt_;
    float u_try = p + integ_ + s_.ki * e * dt_ + d;
    bool sat_hi = u_try > s_.max_pwm, sat_lo = u_try < -s_.max_pwm;
    // Conditional integration: integrate unless that would push further into saturation.
    if (!((sat_hi && e > 0.0f) || (sat_lo && e < 0.0f))) {
        integ_ = clampf(integ_ + s_.ki * e * dt_, -s_.max_pwm, s_.max_pwm);
    }
    float u = clampf(p + integ_ + d, -s_.max_pwm, s_.max_pwm);
    saturated_ = (u >= s_.max_pwm || u <= -s_.max_pwm);
    if (u > 0.0f && u < s_.min_pwm) u = s_.min_pwm;
    if (u < 0.0f && u > -s_.min_pwm) u = -s_.min_pwm;
    return u;
}

}  // namespace tg
