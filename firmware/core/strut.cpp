// strut.cpp: the strut application (see strut.h for the state machine).
#include "strut.h"

#include <string.h>

#include "text.h"

namespace tg {

namespace {
constexpr float kLengthTauS = 0.01f;  // length low-pass (16 Hz corner)
constexpr uint32_t kHelloSilenceMs = 3000;

int16_t to_i16(float v)
{
    if (!(v == v)) return 0;
    if (v > 32767.0f) return 32767;
    if (v < -32768.0f) return -32768;
    return (int16_t)(v >= 0.0f ? v + 0.5f : v - 0.5f);
}

uint16_t to_u16(float v)
{
    if (!(v > 0.0f)) return 0;
    if (v > 65535.0f) return 65535;
    return (uint16_t)(v + 0.5f);
}

uint8_t lowest_bit(uint16_t mask)
{
    for (uint8_t b = 0; b < 16; ++b) {
        if (mask & (1u << b)) return b;
    }
    return 0;
}
}  // namespace

void Strut::begin()
{
    Config c;
    if (!(hal_.storage->load(&c, sizeof c) && config_intact(c))) config_defaults(c);
    c.boot_count++;
    cfg_ = c;
    // Boot ids strictly increase across restarts only if the count is stored: when the write
    // fails, a later boot would reuse this id and the base station would reject the strut as a
    // replay, so the link stays off for this boot (the strut cannot arm; the console says why).
    boot_stored_ = save_config();
    if (!boot_stored_) hal_.console->write("error: storage write failed: boot counter not stored, link off\n");
    wiring_ = wiring_for(cfg_.strut_id);
    configure_from(cfg_);
    seq_.clear();
    hal_.motors->standby();
    state_ = TG_STATE_DISARMED;
    if (wiring_ != nullptr && cfg_.key_set && boot_stored_) {
        link_.begin(hal_.net, cfg_.key, (uint8_t)(TG_NODE_STRUT0 + cfg_.strut_id), cfg_.boot_count);
    }
}

void Strut::provision(uint8_t strut_id, const uint8_t key[kKeyBytes])
{
    if (armed() || strut_id > 2 || key == nullptr || !boot_stored_) return;
    cfg_.strut_id = strut_id;
    memcpy(cfg_.key, key, kKeyBytes);
    cfg_.key_set = 1;
    wiring_ = wiring_for(strut_id);
    configure_from(cfg_);
    link_.begin(hal_.net, cfg_.key, (uint8_t)(TG_NODE_STRUT0 + strut_id), cfg_.boot_count);
}

void Strut::configure_from(const Config &c)
{
    float hz = c.loop_hz >= 50.0f ? c.loop_hz : 200.0f;
    float dt = 1.0f / hz;
    period_us_ = (uint32_t)(1.0e6f / hz);
    for (uint8_t m = 0; m < 2; ++m) {
        PidSettings s{c.kp[m], c.ki[m], c.kd[m], c.max_pwm[m], c.min_pwm[m], c.deadband_mm[m], kPidDerivTauS};
        pid_[m].configure(s, dt);
        guard_[m].configure((uint32_t)c.stall_ms, c.max_pwm[m]);
    }
    SensingSettings ss{};
    for (uint8_t i = 0; i < 3; ++i) {
        ss.cal_m[i] = c.cal_m[i];
        ss.cal_b[i] = c.cal_b[i];
        ss.min_mm[i] = c.sensor_min_mm[i];
        ss.max_mm[i] = c.sensor_max_mm[i];
    }
    StrainSensor::Charge q = hal_.strain->charge();  // what the board wrote into the front end
    ss.charge_ua = q.current_ua;
    ss.charge_us = q.time_us;
    ss.vdd = q.vdd;
    ss.lpf_tau_s = kLengthTauS;
    sense_.configure(ss, dt);
    hb_.configure((uint32_t)c.heartbeat_timeout_ms);
}

bool Strut::apply_config(const Config &c)
{
    if (state_ == TG_STATE_RUNNING) return false;
    cfg_ = c;
    configure_from(cfg_);
    // The wiring and node id are fixed for a boot once the link runs; a new strut id takes effect
    // at the next boot. A first provisioning (no link yet) starts the link now.
    if (!link_.ready() && cfg_.key_set && cfg_.strut_id <= 2 && boot_stored_) {
        wiring_ = wiring_for(cfg_.strut_id);
        link_.begin(hal_.net, cfg_.key, (uint8_t)(TG_NODE_STRUT0 + cfg_.strut_id), cfg_.boot_count);
    }
    return true;
}

bool Strut::save_config()
{
    config_seal(cfg_);
    return hal_.storage->save(&cfg_, sizeof cfg_);
}

bool Strut::armed() const
{
    return state_ == TG_STATE_ARMED_IDLE || state_ == TG_STATE_HOLDING || state_ == TG_STATE_RUNNING ||
           state_ == TG_STATE_FAULT;
}

uint16_t Strut::faults() const
{
    uint16_t f = (uint16_t)(latched_ | sense_.all_faults());
    if (clamped_) f |= TG_FAULT_LIMIT_CLAMPED;
    if (!config_ready(cfg_, nullptr)) f |= TG_FAULT_CONFIG_INVALID;
    if (!link_was_up_) f |= TG_FAULT_LINK_DOWN;
    if (battery_.low()) f |= TG_FAULT_BATTERY_LOW;
    return f;
}

float Strut::motor_length_mm(uint8_t m) const
{
    if (wiring_ == nullptr || m > 1) return 0.0f;
    return sense_.length_mm(wiring_->motor_sensor[m]);
}

// ------------------------------------------------------------------------------------ loop

void Strut::poll()
{
    uint32_t now_us = hal_.clock->now_us();
    uint32_t now_ms = hal_.clock->now_ms();
    hal_.net->service(now_ms);
    bool up = hal_.net->up();
    if (link_was_up_ && !up && armed()) stop_all(TG_STATE_DISARMED, TG_FAULT_LINK_DOWN_BIT, kNoTendon, 0);
    link_was_up_ = up;

    uint8_t buf[Datagram::kMaxDatagram];
    for (uint8_t i = 0; i < 8; ++i) {  // bounded: at most 8 datagrams per pass
        size_t n = hal_.net->recv(buf, sizeof buf);
        if (n == 0) break;
        handle_datagram(buf, n);
    }
    // The heartbeat is judged as of this receive pass (failsafe.h). Marked even after a full pass of
    // 8, so that a flood of datagrams can only make the watchdog fire early, never hold it off.
    hb_.drained(hal_.clock->now_ms());
    // The heartbeat stop is judged on every pass, not only in control ticks: a late tick (a loaded
    // host descheduling strut-sil, LOOP_OVERRUN) must not delay the brake (issue 20 item 4).
    check_heartbeat(hal_.clock->now_ms());
    service_console();

    if (!tick_started_) {
        next_tick_us_ = now_us;
        tick_started_ = true;
    }
    int32_t late = time_diff(now_us, next_tick_us_);
    if (late >= 0) {
        if (late > (int32_t)(2u * period_us_)) {
            latched_ |= TG_FAULT_LOOP_OVERRUN;  // a warning: the schedule restarts from now
            ++loop_overruns_;
            next_tick_us_ = now_us;
        }
        next_tick_us_ += period_us_;
        tick();
    }
    // Frames received above were stamped with later clock readings than now_ms: judge what to send
    // at a fresh reading (the heartbeat age below must not compare a newer stamp with an older now).
    now_ms = hal_.clock->now_ms();
    if (flush_one(now_ms)) {
        // one event frame per pass; telemetry and HELLO wait for the next pass
    } else if (time_diff(now_ms, next_telemetry_ms_) >= 0) {
        next_telemetry_ms_ = now_ms + (state_ == TG_STATE_RUNNING ? kTelemetryRunMs : kTelemetryIdleMs);
        send_telemetry();
    } else if ((!hb_.seen() || hb_.age_ms(now_ms) > kHelloSilenceMs) && time_diff(now_ms, next_hello_ms_) >= 0) {
        next_hello_ms_ = now_ms + kHelloMs;
        send_hello();
    } else if (time_diff(now_ms, next_health_ms_) >= 0) {
        next_health_ms_ = now_ms + kHealthMs;
        send_health();
    }
    link_.service(now_ms);
}

void Strut::tick()
{
    uint32_t t0 = hal_.clock->now_us();
    uint32_t now_ms = hal_.clock->now_ms();
    ++ticks_;

    uint16_t counts[3] = {0, 0, 0};
    bool ok = hal_.strain->read(counts);
    bool driven[3] = {false, false, false};
    if (wiring_ != nullptr) {
        for (uint8_t m = 0; m < 2; ++m) driven[wiring_->motor_sensor[m]] = cmd_[m] != 0.0f;
    }
    sense_.update(counts, ok, now_ms, driven);
    battery_.update(hal_.battery, now_ms);
    run_failsafes(now_ms);

    if (state_ == TG_STATE_RUNNING && wiring_ != nullptr) {
        float len[2] = {motor_length_mm(0), motor_length_mm(1)};
        bool valid[2] = {sense_.valid(wiring_->motor_sensor[0]), sense_.valid(wiring_->motor_sensor[1])};
        bool slack[2] = {guard_[0].held(), guard_[1].held()};  // slack-held: arrived (failsafe.h)
        Sequencer::Events ev;
        uint32_t base_ms = sync_.base_now(now_ms);
        seq_.update(now_ms, base_ms, len, valid, ev, slack);
        float t[2];
        if (seq_.targets_mm(t)) {
            for (uint8_t m = 0; m < 2; ++m) {
                bool c = false;
                target_[m] = limit_target(t[m], cfg_.len_min_mm[m], cfg_.len_max_mm[m], &c);
                clamped_ = clamped_ || c;
                tol_mm_[m] = seq_.tolerance_mm();
            }
        }
        char text[64];
        TextBuf tb(text, sizeof text);
        if (ev.step_started) {
            tb.str("step_start exec=").u32(seq_.exec_id()).str(" prim=").u32(seq_.primitive_id());
            tb.str(" step=").u32(seq_.step()).str(" t_ms=").u32(ev.start_base_ms);
            send_log(1, kLogStepStart, text);
        }
        if (ev.reached || ev.timed_out) {
            tg_frame_t f;
            tg_frame_clear(&f, TG_MSG_STEP_REACHED);
            f.msg.step_reached.exec_id = seq_.exec_id();
            f.msg.step_reached.primitive_id = seq_.primitive_id();
            f.msg.step_reached.step = seq_.step();
            f.msg.step_reached.status = ev.timed_out ? 1 : 0;
            f.msg.step_reached.error_dmm[0] = to_i16(seq_.error_mm(0) * 10.0f);
            f.msg.step_reached.error_dmm[1] = to_i16(seq_.error_mm(1) * 10.0f);
            post(f, true);
        }
        if (ev.timed_out) {
            latched_ |= TG_FAULT_STEP_TIMEOUT;
            hold_here();
            send_fault(TG_FAULT_STEP_TIMEOUT_BIT, kNoTendon, (int16_t)seq_.step());
            seq_.stop();
            state_ = TG_STATE_HOLDING;
        } else if (ev.done) {
            tb.clear();
            tb.str("primitive_done exec=").u32(seq_.exec_id()).str(" prim=").u32(seq_.primitive_id());
            tb.str(" t_ms=").u32(base_ms);
            send_log(1, kLogPrimitiveDone, text);
            seq_.stop();
            state_ = TG_STATE_HOLDING;
        }
    }

    // Tendon control: only while armed; a stopped motor or an invalid sensor brakes the motor.
    bool control = wiring_ != nullptr && (state_ == TG_STATE_HOLDING || state_ == TG_STATE_RUNNING ||
                                          state_ == TG_STATE_FAULT);
    for (uint8_t m = 0; m < 2; ++m) {
        uint8_t e = wiring_ != nullptr ? wiring_->motor_sensor[m] : 0;
        if (!control || !servo_[m] || motor_stopped_[m] || !sense_.valid(e)) {
            if (cmd_[m] != 0.0f || (!hal_.motors->in_standby() && hal_.motors->command(m) != 0.0f)) {
                hal_.motors->brake(m);
            }
            cmd_[m] = 0.0f;
            guard_[m].reset();
            continue;
        }
        float len = sense_.length_mm(e);
        // limits may have changed (CONFIG) since the target was set: clamp again, every tick
        target_[m] = limit_target(target_[m], cfg_.len_min_mm[m], cfg_.len_max_mm[m], nullptr);
        float u = pid_[m].update(target_[m], len);
        u = limit_output(u, len, cfg_.len_min_mm[m], cfg_.len_max_mm[m]);
        // The slack rule and the stall check (failsafe.h TendonGuard; firmware/tools/slack_trace.cpp
        // runs the same code on recorded traces).
        TendonGuard::State gs = guard_[m].update(u, len, target_[m], tol_mm_[m], now_ms, &u);
        if (gs == TendonGuard::kStall) {
            cmd_[m] = 0.0f;
            fault_motor(m, (uint8_t)(TG_FAULT_MOTOR_STALL_0_BIT + m), to_i16(len * 10.0f));
            continue;
        }
        if (gs == TendonGuard::kSlack) {
            // slack-held: braked, the PID restarts fresh (no wind-up) when the hold ends; no fault
            pid_[m].reset(len);
            if (cmd_[m] != 0.0f || hal_.motors->command(m) != 0.0f) hal_.motors->brake(m);
            cmd_[m] = 0.0f;
            if (guard_[m].newly_held()) {
                char text[64];
                TextBuf tb(text, sizeof text);
                tb.str("slack tendon=").u32(wiring_->motor_tendon[m]).str(" len_mm=").f32(len, 1);
                tb.str(" target_mm=").f32(target_[m], 1);
                send_log(1, kLogSlack, text);
            }
            continue;
        }
        cmd_[m] = u;
        hal_.motors->drive(m, u * cfg_.dir_flip[m]);
    }

    // FAULT whenever a fault bit becomes set (SPEC section 6); stops already sent theirs.
    // LINK_DOWN and CONFIG_INVALID are states, not events: telemetry carries them and ARM is refused
    // with CONFIG_INVALID as its NACK detail. Sending CONFIG_INVALID as a FAULT at boot raced the
    // base station's provisioning: retried, it could arrive after ARM and abort the first primitive.
    uint16_t now_faults = (uint16_t)(faults() & ~(TG_FAULT_LINK_DOWN | TG_FAULT_CONFIG_INVALID));
    reported_faults_ &= now_faults;
    uint16_t newly = (uint16_t)(now_faults & ~reported_faults_);
    if (newly != 0 && link_.ready()) send_fault(lowest_bit(newly), kNoTendon, 0);

    uint32_t dt = hal_.clock->now_us() - t0;
    if (dt > loop_max_us_) loop_max_us_ = dt;
    if (dt > loop_max_all_us_) loop_max_all_us_ = dt;
    loop_sum_us_ += dt;
    ++loop_n_;
}

void Strut::check_heartbeat(uint32_t now_ms)
{
    if (armed() && hb_.expired(now_ms)) {
        uint32_t age = hb_.age_ms(now_ms);
        stop_all(TG_STATE_DISARMED, TG_FAULT_HEARTBEAT_LOST_BIT, kNoTendon, (int16_t)(age > 32767u ? 32767 : age));
    }
    if (standby_pending_ && (uint32_t)(now_ms - brake_ms_) >= HeartbeatWatch::kStandbyAfterMs) {
        hal_.motors->standby();
        standby_pending_ = false;
    }
}

void Strut::run_failsafes(uint32_t now_ms)
{
    check_heartbeat(now_ms);
    if (armed() && wiring_ != nullptr) {
        for (uint8_t m = 0; m < 2; ++m) {
            uint16_t f = sense_.faults(wiring_->motor_sensor[m]);
            if (f != 0 && servo_[m] && !motor_stopped_[m]) {
                fault_motor(m, lowest_bit(f), to_i16(sense_.length_mm(wiring_->motor_sensor[m]) * 10.0f));
            }
        }
    }
    // Low pack (battery.h): both motors brake, FAULT BATTERY_LOW once per low spell.
    if (armed() && battery_.low() && !(latched_ & TG_FAULT_BATTERY_LOW)) {
        stop_all(TG_STATE_FAULT, TG_FAULT_BATTERY_LOW_BIT, kNoTendon, (int16_t)(battery_.decivolts() * 10));
    }
}

void Strut::stop_all(uint8_t new_state, uint8_t cause_bit, uint8_t tendon, int16_t value)
{
    for (uint8_t m = 0; m < 2; ++m) {
        hal_.motors->brake(m);
        cmd_[m] = 0.0f;
        servo_[m] = false;
        guard_[m].reset();
    }
    standby_pending_ = true;
    brake_ms_ = hal_.clock->now_ms();
    seq_.stop();
    state_ = new_state;
    latched_ |= (uint16_t)(1u << cause_bit);
    send_fault(cause_bit, tendon, value);
}

void Strut::fault_motor(uint8_t m, uint8_t cause_bit, int16_t value)
{
    motor_stopped_[m] = true;
    hal_.motors->brake(m);
    cmd_[m] = 0.0f;
    guard_[m].reset();
    latched_ |= (uint16_t)(1u << cause_bit);
    if (state_ == TG_STATE_RUNNING) seq_.stop();
    state_ = TG_STATE_FAULT;
    send_fault(cause_bit, wiring_ != nullptr ? wiring_->motor_tendon[m] : kNoTendon, value);
}

void Strut::hold_here()
{
    for (uint8_t m = 0; m < 2; ++m) {
        if (wiring_ != nullptr && sense_.valid(wiring_->motor_sensor[m])) {
            target_[m] = limit_target(motor_length_mm(m), cfg_.len_min_mm[m], cfg_.len_max_mm[m], nullptr);
        }
    }
}

// ------------------------------------------------------------------------------- messages

void Strut::send_fault(uint8_t cause_bit, uint8_t tendon, int16_t value)
{
    if (!link_.ready()) return;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_FAULT);
    f.msg.fault.fault_flags = faults();
    f.msg.fault.cause = cause_bit;
    f.msg.fault.tendon = tendon;
    f.msg.fault.value = value;
    uint32_t now_ms = hal_.clock->now_ms();
    f.msg.fault.time_ms = sync_.base_now(now_ms);
    post(f, true);
    reported_faults_ = f.msg.fault.fault_flags;
}

void Strut::post(const tg_frame_t &f, bool command)
{
    // The control tick never encodes or MACs a frame itself: events wait here and poll() sends
    // one per pass, so a tick's duration is the control work alone.
    if (outbox_n_ >= kOutbox) {
        // Full (a burst of events while the link stalls). A FAULT is never dropped for a LOG: it
        // takes the newest queued LOG's slot; anything else is dropped. Either way the drop is
        // counted (outbox_dropped()) and reported by a LOG once there is room (flush_one).
        ++outbox_dropped_;
        if (f.header.type != TG_MSG_FAULT) return;
        uint8_t victim = kOutbox;
        for (uint8_t k = 0; k < kOutbox; ++k) {
            uint8_t j = (uint8_t)((outbox_head_ + k) % kOutbox);
            if (outbox_[j].header.type == TG_MSG_LOG) victim = j;
        }
        if (victim == kOutbox) return;  // four FAULTs queued: the newest is dropped
        outbox_[victim] = f;
        outbox_cmd_[victim] = command;
        return;
    }
    uint8_t i = (uint8_t)((outbox_head_ + outbox_n_) % kOutbox);
    outbox_[i] = f;
    outbox_cmd_[i] = command;
    ++outbox_n_;
}

bool Strut::flush_one(uint32_t now_ms)
{
    if (outbox_n_ == 0) return false;
    tg_frame_t &f = outbox_[outbox_head_];
    if (outbox_cmd_[outbox_head_]) (void)link_.send_command(&f, now_ms);
    else (void)link_.send(&f);
    outbox_head_ = (uint8_t)((outbox_head_ + 1) % kOutbox);
    --outbox_n_;
    if (outbox_dropped_ != outbox_reported_ && outbox_n_ == 0) {
        char text[40];
        TextBuf t(text, sizeof text);
        t.str("outbox_overflow dropped=").u32(outbox_dropped_);
        outbox_reported_ = outbox_dropped_;
        send_log(2, kLogOutboxOverflow, text);
    }
    return true;
}

void Strut::send_log(uint8_t level, uint16_t code, const char *text)
{
    if (!link_.ready()) return;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_LOG);
    f.msg.log.level = level;
    f.msg.log.code = code;
    size_t n = strlen(text);
    if (n > TG_LOG_TEXT_MAX) n = TG_LOG_TEXT_MAX;
    memcpy(f.msg.log.text, text, n);
    f.msg.log.text_len = (uint8_t)n;
    post(f, false);
}

void Strut::send_telemetry()
{
    if (!link_.ready()) return;
    uint32_t now_ms = hal_.clock->now_ms();
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_TELEMETRY);
    tg_msg_telemetry_t &t = f.msg.telemetry;
    t.time_ms = sync_.base_now(now_ms);
    t.state = state_;
    if (seq_.running()) {
        last_prim_ = seq_.primitive_id();
        last_step_ = seq_.step();
    }
    t.primitive_id = last_prim_;  // running or last run, 255 none
    t.step = last_step_;
    for (uint8_t i = 0; i < 3; ++i) {
        t.length_dmm[i] = to_u16(sense_.length_mm(i) * 10.0f);
        t.raw_counts[i] = sense_.counts(i);
    }
    for (uint8_t m = 0; m < 2; ++m) {
        t.motor_cmd[m] = to_i16(cmd_[m] * 1000.0f);
        t.error_dmm[m] = servo_[m] ? to_i16((target_[m] - motor_length_mm(m)) * 10.0f) : 0;
    }
    t.fault_flags = faults();
    t.loop_max_us = (uint16_t)(loop_max_us_ > 65535u ? 65535u : loop_max_us_);
    uint32_t mean = loop_n_ ? loop_sum_us_ / loop_n_ : 0;
    t.loop_mean_us = (uint16_t)(mean > 65535u ? 65535u : mean);
    t.battery_dv = battery_.decivolts();
    loop_max_us_ = loop_sum_us_ = loop_n_ = 0;
    (void)link_.send(&f);
}

void Strut::send_hello()
{
    if (!link_.ready()) return;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_HELLO);
    f.msg.hello.strut_id = cfg_.strut_id;
    f.msg.hello.fw_major = kFwMajor;
    f.msg.hello.fw_minor = kFwMinor;
    f.msg.hello.fw_patch = kFwPatch;
    f.msg.hello.proto_version = TG_PROTOCOL_VERSION;
    f.msg.hello.table_hash = TG_TABLE_HASH;
    f.msg.hello.boot_id = cfg_.boot_count;
    f.msg.hello.capabilities = 0x5;  // strain sensing, persistent config; no encoders
    (void)link_.send(&f);
}

static uint16_t sat16(uint32_t v) { return (uint16_t)(v > 65535u ? 65535u : v); }

void Strut::fill_health(tg_msg_health_t &m) const
{
    const Link::Stats &st = link_.stats();
    m.rx_ok = st.rx_status[TG_OK];
    for (uint8_t i = 0; i < TG_STATUS_COUNT && i < 11; ++i) m.rx_errors[i] = i == TG_OK ? 0 : sat16(st.rx_status[i]);
    m.rx_oversized = hal_.net != nullptr ? sat16(hal_.net->oversized()) : 0;
    m.rx_not_for_us = sat16(st.rx_not_for_us);
    m.tx_failed = sat16(st.tx_failed);
    m.retries = sat16(st.retries);
    m.gave_up = sat16(st.gave_up);
    m.outbox_dropped = sat16(outbox_dropped_);
    m.loop_overruns = sat16(loop_overruns_);
    m.heartbeat_max_gap_ms = sat16(hb_max_gap_ms_);
}

void Strut::send_health()
{
    if (!link_.ready()) return;
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_HEALTH);
    fill_health(f.msg.health);
    (void)link_.send(&f);
}

void Strut::handle_datagram(const uint8_t *buf, size_t len)
{
    if (!link_.ready()) return;
    tg_frame_t f;
    if (link_.receive(buf, len, &f) != TG_OK) return;  // nothing of a rejected frame is acted on
    if (f.header.src != TG_NODE_BASE) return;
    on_frame(f);
}

void Strut::on_frame(const tg_frame_t &f)
{
    const tg_header_t &h = f.header;
    uint32_t now_ms = hal_.clock->now_ms();
    if (base_boot_seen_ && h.boot_id != base_boot_) on_base_restart();
    base_boot_seen_ = true;
    base_boot_ = h.boot_id;
    switch (h.type) {
    case TG_MSG_HEARTBEAT:
        if (armed() && hb_.seen()) {
            uint32_t gap = hb_.age_ms(now_ms);
            if (gap > hb_max_gap_ms_) hb_max_gap_ms_ = gap;
        }
        hb_.feed(now_ms);
        sync_.on_heartbeat(f.msg.heartbeat.base_time_ms, now_ms);
        return;
    case TG_MSG_ACK:
    case TG_MSG_NACK:
    case TG_MSG_LOG:
        return;  // ACK / NACK consumed by the link
    default:
        break;
    }
    // Commands. A duplicate (same seq and type as the last command to this destination kind: a
    // retry after a lost ACK, SPEC section 8) is answered again without acting twice.
    uint8_t k = h.dst == TG_NODE_ALL_STRUTS ? 1 : 0;
    if (dup_valid_[k] && dup_seq_[k] == h.seq && dup_type_[k] == h.type) {
        if (dup_error_[k] == 0) (void)link_.ack(h);
        else (void)link_.nack(h, dup_error_[k], dup_detail_[k]);
        return;
    }
    reply_error_ = 0;
    reply_detail_ = 0;
    switch (h.type) {
    case TG_MSG_ARM: cmd_arm(h); break;
    case TG_MSG_DISARM:
        if (state_ != TG_STATE_ESTOP && state_ != TG_STATE_DISARMED) disarm(now_ms);
        break;
    case TG_MSG_ESTOP:
        stop_all(TG_STATE_ESTOP, TG_FAULT_ESTOP_BIT, kNoTendon, f.msg.estop.reason);
        hal_.motors->standby();  // ESTOP: driver standby at once (SPEC section 6)
        standby_pending_ = false;
        break;
    case TG_MSG_SET_TARGETS: cmd_set_targets(h, f.msg.set_targets); break;
    case TG_MSG_LOAD_PRIMITIVE: cmd_load(h, f.msg.load_primitive); break;
    case TG_MSG_EXECUTE: cmd_execute(h, f.msg.execute); break;
    case TG_MSG_STEP_ADVANCE: cmd_advance(h, f.msg.step_advance); break;
    case TG_MSG_CONFIG: cmd_config(h, f.msg.config); break;
    default:
        reply_error_ = TG_NACK_BAD_ARGUMENT;  // a strut-to-base message sent to a strut
        break;
    }
    dup_valid_[k] = true;
    dup_seq_[k] = h.seq;
    dup_type_[k] = h.type;
    dup_error_[k] = reply_error_;
    dup_detail_[k] = reply_detail_;
    if (h.flags & TG_FLAG_ACK_REQ) {
        if (reply_error_ == 0) (void)link_.ack(h);
        else (void)link_.nack(h, reply_error_, reply_detail_);
    }
}

void Strut::disarm(uint32_t now_ms)
{
    for (uint8_t m = 0; m < 2; ++m) {
        hal_.motors->brake(m);
        cmd_[m] = 0.0f;
        servo_[m] = false;
    }
    seq_.stop();
    standby_pending_ = true;
    brake_ms_ = now_ms;
    state_ = TG_STATE_DISARMED;
}

void Strut::on_base_restart()
{
    // SPEC section 9: a new base station boot: disarm (motors stop), forget duplicate state and
    // the heartbeat (HELLO resumes), wait for ARM. An ESTOP stays latched.
    if (armed()) disarm(hal_.clock->now_ms());
    dup_valid_[0] = dup_valid_[1] = false;
    hb_.forget();
    sync_.reset();
}

uint8_t Strut::refuse_unless_armed() const
{
    switch (state_) {
    case TG_STATE_DISARMED: return TG_NACK_NOT_ARMED;
    case TG_STATE_ESTOP: return TG_NACK_ESTOP_LATCHED;
    case TG_STATE_FAULT: return TG_NACK_FAULT_ACTIVE;
    case TG_STATE_RUNNING: return TG_NACK_BUSY;
    default: return 0;
    }
}

void Strut::cmd_arm(const tg_header_t &h)
{
    (void)h;
    if (state_ == TG_STATE_ARMED_IDLE || state_ == TG_STATE_HOLDING || state_ == TG_STATE_RUNNING) return;
    uint32_t now_ms = hal_.clock->now_ms();
    if (!config_ready(cfg_, nullptr) || wiring_ == nullptr) {
        reply_error_ = TG_NACK_FAULT_ACTIVE;
        reply_detail_ = TG_FAULT_CONFIG_INVALID;
        return;
    }
    if (battery_.low()) {  // arming would only brake again: charge the pack
        reply_error_ = TG_NACK_FAULT_ACTIVE;
        reply_detail_ = TG_FAULT_BATTERY_LOW;
        return;
    }
    if (hb_.expired(now_ms) || !link_was_up_) {
        reply_error_ = TG_NACK_NOT_ARMED;
        reply_detail_ = TG_FAULT_HEARTBEAT_LOST;
        return;
    }
    latched_ = 0;
    clamped_ = false;
    sense_.clear_faults();
    for (uint8_t m = 0; m < 2; ++m) {
        motor_stopped_[m] = false;
        servo_[m] = false;
        guard_[m].reset();
    }
    standby_pending_ = false;
    state_ = TG_STATE_ARMED_IDLE;
}

void Strut::cmd_set_targets(const tg_header_t &h, const tg_msg_set_targets_t &m)
{
    (void)h;
    reply_error_ = refuse_unless_armed();
    if (reply_error_ != 0) return;
    bool any_clamped = false;
    for (uint8_t i = 0; i < 2; ++i) {
        uint16_t v = m.targets_dmm[wiring_->motor_tendon[i]];
        if (v == 0xFFFFu) {
            if (!servo_[i]) {
                if (!sense_.valid(wiring_->motor_sensor[i])) continue;
                target_[i] = limit_target(motor_length_mm(i), cfg_.len_min_mm[i], cfg_.len_max_mm[i], nullptr);
            }
        } else {
            bool c = false;
            target_[i] = limit_target((float)v * 0.1f, cfg_.len_min_mm[i], cfg_.len_max_mm[i], &c);
            any_clamped = any_clamped || c;
        }
        if (!servo_[i]) pid_[i].reset(motor_length_mm(i));
        servo_[i] = true;
        tol_mm_[i] = cfg_.deadband_mm[i];  // no step: held slack is released where the PID would wind in
    }
    clamped_ = any_clamped;
    state_ = TG_STATE_HOLDING;
}

void Strut::cmd_load(const tg_header_t &h, const tg_msg_load_primitive_t &m)
{
    (void)h;
    if (m.flags != 0 || m.steps_count == 0 || m.steps_count > Sequencer::kMaxSteps) {
        reply_error_ = TG_NACK_BAD_ARGUMENT;
        reply_detail_ = 0xFFFFu;
        return;
    }
    PrimitiveStep steps[Sequencer::kMaxSteps];
    for (uint8_t i = 0; i < m.steps_count; ++i) {
        const tg_load_primitive_steps_t &s = m.steps[i];
        for (uint8_t k = 0; k < 2; ++k) {
            float t = (float)s.target_dmm[k] * 0.1f;
            if (t < cfg_.len_min_mm[k] || t > cfg_.len_max_mm[k]) {
                reply_error_ = TG_NACK_BAD_ARGUMENT;
                reply_detail_ = i;
                return;
            }
            steps[i].target_dmm[k] = s.target_dmm[k];
        }
        if (s.tolerance_dmm == 0) {
            reply_error_ = TG_NACK_BAD_ARGUMENT;
            reply_detail_ = i;
            return;
        }
        steps[i].tolerance_dmm = s.tolerance_dmm;
        steps[i].timeout_ms = s.timeout_ms;
    }
    if (!seq_.load(m.primitive_id, m.steps_count, steps)) reply_error_ = TG_NACK_BUSY;
}

void Strut::cmd_execute(const tg_header_t &h, const tg_msg_execute_t &m)
{
    (void)h;
    reply_error_ = refuse_unless_armed();
    if (reply_error_ != 0) return;
    if (!seq_.has(m.primitive_id)) {
        reply_error_ = TG_NACK_UNKNOWN_PRIMITIVE;
        reply_detail_ = m.primitive_id;
        return;
    }
    if (!sync_.synced()) {
        reply_error_ = TG_NACK_NOT_ARMED;
        reply_detail_ = TG_FAULT_HEARTBEAT_LOST;
        return;
    }
    for (uint8_t i = 0; i < 2; ++i) {
        if (!servo_[i]) {
            target_[i] = limit_target(motor_length_mm(i), cfg_.len_min_mm[i], cfg_.len_max_mm[i], nullptr);
            pid_[i].reset(motor_length_mm(i));
            servo_[i] = true;
        }
        tol_mm_[i] = cfg_.deadband_mm[i];  // until step 0 begins (then the step's tolerance)
    }
    (void)seq_.start(m.primitive_id, m.exec_id, m.start_time_ms);
    state_ = TG_STATE_RUNNING;
}

void Strut::cmd_advance(const tg_header_t &h, const tg_msg_step_advance_t &m)
{
    (void)h;
    uint32_t now_ms = hal_.clock->now_ms();
    // SPEC section 7: the step begins at start_time_ms (base clock) on every strut; one that got the
    // frame late (a retry) begins at once. A start time far ahead is a bad frame, not a wait.
    int32_t lead = time_diff(m.start_time_ms, sync_.base_now(now_ms));
    if (lead > (int32_t)kAdvanceMaxLeadMs || !seq_.advance(m.exec_id, m.primitive_id, m.step, m.start_time_ms)) {
        reply_error_ = TG_NACK_BAD_ARGUMENT;
        reply_detail_ = m.step;
    }
}

void Strut::cmd_config(const tg_header_t &h, const tg_msg_config_t &m)
{
    if (m.op == 0) {  // set, all entries or none
        if (state_ == TG_STATE_RUNNING) {
            reply_error_ = TG_NACK_BUSY;
            return;
        }
        Config c = cfg_;
        for (uint8_t i = 0; i < m.entries_count; ++i) {
            const tg_config_entries_t &e = m.entries[i];
            if (config_set(c, e.param, e.index, e.value) != kConfigOk) {
                reply_error_ = TG_NACK_BAD_ARGUMENT;
                reply_detail_ = i;
                return;
            }
        }
        (void)apply_config(c);
    } else if (m.op == 1) {  // get: answered with a CONFIG report
        tg_frame_t f;
        tg_frame_clear(&f, TG_MSG_CONFIG);
        f.msg.config.op = 3;
        for (uint8_t i = 0; i < m.entries_count; ++i) {
            tg_config_entries_t &e = f.msg.config.entries[i];
            e.param = m.entries[i].param;
            e.index = m.entries[i].index;
            if (!config_get(cfg_, e.param, e.index, &e.value)) {
                reply_error_ = TG_NACK_BAD_ARGUMENT;
                reply_detail_ = i;
                return;
            }
        }
        f.msg.config.entries_count = m.entries_count;
        (void)link_.send(&f, h.src);
    } else if (m.op == 2) {
        if (!save_config()) reply_error_ = TG_NACK_STORAGE;
    } else {
        reply_error_ = TG_NACK_BAD_ARGUMENT;
        reply_detail_ = m.op;
    }
}

// -------------------------------------------------------------------------------- console

void Strut::service_console()
{
    for (uint8_t i = 0; i < 64; ++i) {  // bounded per pass
        int b = hal_.console->read_byte();
        if (b < 0) return;
        if (!console_.feed((char)b)) continue;
        char reply[Console::kReplyMax];
        bool more = true;
        Config c = cfg_;
        bool changed = false;
        for (uint8_t row = 0; more && row < 24; ++row) {
            Console::Action a = console_.execute(console_.line(), c, armed(), reply, sizeof reply, &more);
            hal_.console->write(reply);
            if (a == Console::kChanged) changed = true;
            if (a == Console::kSave) {
                hal_.console->write(save_config() ? "ok saved\n" : "error: storage write failed\n");
            }
        }
        if (changed) (void)apply_config(c);
        memset(&c, 0, sizeof c);  // do not leave a copy of the secrets on the stack
    }
}

}  // namespace tg
