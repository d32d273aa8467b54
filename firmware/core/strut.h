// strut.h: the strut application: ties sensing, the two tendon controllers, the primitive
// sequencer, the failsafes, clock sync, the provisioning console and the protocol link together
// over the HAL interfaces. The same class runs on the board (hal/arduino) and as strut-sil
// (hal/posix); tests drive it with the POSIX HAL's stepped clock and built-in plant.
//
// States (messages.json strut_states): boot DISARMED (driver in standby). ARM -> ARMED_IDLE
// (motors braked) when provisioned, heartbeats flowing and no fault latched. SET_TARGETS ->
// HOLDING (servoing to targets). EXECUTE -> RUNNING (sequencer) -> HOLDING at the end, or HOLDING
// at the current lengths with STEP_TIMEOUT. A stall (winding in) or sensor fault on a driven
// tendon -> FAULT (that motor braked, the other holds). A tendon paid out at full command whose
// length stops growing is slack-held (failsafe.h TendonGuard): braked, no fault, arrived for
// STEP_REACHED, one LOG line (kLogSlack), until its target changes or it is stretched past target
// + tolerance. ESTOP -> ESTOP (standby), latched until ARM. Heartbeat
// loss or link loss -> DISARMED (brake, then standby 30 ms later). Every stop sends FAULT with
// the cause.
#pragma once
#include <stdint.h>

#include "battery.h"
#include "clock_sync.h"
#include "config.h"
#include "console.h"
#include "failsafe.h"
#include "hal_battery.h"
#include "hal_clock.h"
#include "hal_console.h"
#include "hal_datagram.h"
#include "hal_motor.h"
#include "hal_storage.h"
#include "hal_strain.h"
#include "link.h"
#include "pid.h"
#include "sensing.h"
#include "sequencer.h"
#include "wiring.h"

namespace tg {

constexpr uint8_t kFwMajor = 1, kFwMinor = 0, kFwPatch = 0;
constexpr uint16_t kLogStepStart = 100;      // LOG code: "step_start exec=E prim=P step=S t_ms=T"
constexpr uint16_t kLogPrimitiveDone = 101;  // LOG code: "primitive_done exec=E prim=P t_ms=T"
constexpr uint16_t kLogSlack = 102;          // LOG code: "slack tendon=T len_mm=L target_mm=X"
constexpr uint16_t kLogOutboxOverflow = 110; // LOG code (warning): "outbox_overflow dropped=N" (total)
constexpr uint32_t kTelemetryIdleMs = 50;    // 20 Hz while not running a primitive (SPEC section 6)
constexpr uint32_t kTelemetryRunMs = 50;     // 20 Hz while running
constexpr uint32_t kHelloMs = 1000;
constexpr uint32_t kHealthMs = 1000;       // HEALTH (link and loop counters) once a second
constexpr uint32_t kAdvanceMaxLeadMs = 1000;  // a STEP_ADVANCE start time further ahead is refused

struct StrutHal {
    Clock *clock;
    MotorDriver *motors;
    StrainSensor *strain;
    Datagram *net;
    Storage *storage;
    ConsolePort *console;  // may be a no-op port
    BatterySense *battery = nullptr;  // nullptr: the pack voltage is not measured
};

class Strut {
public:
    explicit Strut(const StrutHal &hal) : hal_(hal) {}

    // Loads the configuration (defaults when none is stored), counts the boot, comes up DISARMED.
    void begin();
    // Provisioning shortcut for SIL / tests: the same effect as the console's id / key commands.
    void provision(uint8_t strut_id, const uint8_t key[kKeyBytes]);
    // Call as often as possible: receives datagrams, runs the console, runs a control tick when one
    // is due, sends telemetry / HELLO and command retries. Never blocks.
    void poll();
    // One control tick (normally run by poll() at the configured rate).
    void tick();
    // Handles one received datagram (poll() calls this; tests feed protocol vectors through it).
    void handle_datagram(const uint8_t *buf, size_t len);
    // Applies a configuration change (re-derives controller settings). Not while armed.
    bool apply_config(const Config &c);
    bool save_config();

    uint8_t state() const { return state_; }
    uint16_t faults() const;
    const Config &config() const { return cfg_; }
    // Events (FAULT, LOG, STEP_REACHED) the full outbox could not take since boot.
    uint32_t outbox_dropped() const { return outbox_dropped_; }
    const BatteryMonitor &battery() const { return battery_; }
    // false when this boot's count could not be stored: the link stays off (no boot id reuse).
    bool boot_stored() const { return boot_stored_; }
    const Link &link() const { return link_; }
    const Sequencer &sequencer() const { return seq_; }
    const ClockSync &clock_sync() const { return sync_; }
    float length_mm(uint8_t electrode) const { return sense_.length_mm(electrode); }
    float motor_length_mm(uint8_t m) const;
    float target_mm(uint8_t m) const { return target_[m]; }
    float motor_command(uint8_t m) const { return cmd_[m]; }
    // Motor m's tendon is slack-held (the slack rule, failsafe.h TendonGuard).
    bool slack_held(uint8_t m) const { return m < 2 && guard_[m].held(); }
    uint32_t loop_max_us_total() const { return loop_max_all_us_; }
    uint32_t ticks() const { return ticks_; }
    // Counters the HEALTH message reports (SPEC section 6): see fill_health.
    uint32_t loop_overruns() const { return loop_overruns_; }
    uint32_t heartbeat_max_gap_ms() const { return hb_max_gap_ms_; }
    void fill_health(tg_msg_health_t &m) const;
    uint32_t tick_period_us() const { return period_us_; }
    const StrutWiring *wiring() const { return wiring_; }

private:
    void configure_from(const Config &c);
    void on_frame(const tg_frame_t &f);
    void cmd_arm(const tg_header_t &h);
    void cmd_set_targets(const tg_header_t &h, const tg_msg_set_targets_t &m);
    void cmd_load(const tg_header_t &h, const tg_msg_load_primitive_t &m);
    void cmd_execute(const tg_header_t &h, const tg_msg_execute_t &m);
    void cmd_advance(const tg_header_t &h, const tg_msg_step_advance_t &m);
    void cmd_config(const tg_header_t &h, const tg_msg_config_t &m);
    uint8_t refuse_unless_armed() const;
    void stop_all(uint8_t new_state, uint8_t cause_bit, uint8_t tendon, int16_t value);
    // Brake both motors, stop the sequencer, standby after the brake time, state DISARMED.
    void disarm(uint32_t now_ms);
    void fault_motor(uint8_t m, uint8_t cause_bit, int16_t value);
    void send_fault(uint8_t cause_bit, uint8_t tendon, int16_t value);
    void send_log(uint8_t level, uint16_t code, const char *text);
    void send_telemetry();
    void post(const tg_frame_t &f, bool command);
    bool flush_one(uint32_t now_ms);
    void send_hello();
    void send_health();
    void service_console();
    void run_failsafes(uint32_t now_ms);
    // Heartbeat loss: brake now, standby kStandbyAfterMs later (every poll() pass and every tick).
    void check_heartbeat(uint32_t now_ms);
    void hold_here();
    void on_base_restart();
    bool armed() const;

    StrutHal hal_;
    Config cfg_{};
    const StrutWiring *wiring_ = nullptr;
    Link link_;
    Sensing sense_;
    BatteryMonitor battery_;
    TendonPid pid_[2];
    TendonGuard guard_[2];  // stall + slack rule per driven tendon
    HeartbeatWatch hb_;
    ClockSync sync_;
    Sequencer seq_;
    Console console_;

    uint8_t state_ = TG_STATE_DISARMED;
    uint16_t latched_ = 0;  // latched fault bits (cleared by a successful ARM)
    bool motor_stopped_[2] = {false, false};
    bool servo_[2] = {false, false};
    float target_[2] = {0.0f, 0.0f};
    float tol_mm_[2] = {1.5f, 1.5f};  // the slack rule's release tolerance: the step's, else the deadband
    float cmd_[2] = {0.0f, 0.0f};
    bool clamped_ = false;
    bool standby_pending_ = false;
    uint32_t brake_ms_ = 0;

    uint32_t period_us_ = 5000;
    uint32_t next_tick_us_ = 0;
    bool tick_started_ = false;
    uint32_t ticks_ = 0;
    uint32_t loop_max_us_ = 0, loop_sum_us_ = 0, loop_n_ = 0, loop_max_all_us_ = 0;
    uint32_t next_telemetry_ms_ = 0;
    uint32_t next_hello_ms_ = 0;
    uint32_t next_health_ms_ = 0;
    uint32_t loop_overruns_ = 0;
    uint32_t hb_max_gap_ms_ = 0;  // longest gap between valid heartbeats while armed
    bool link_was_up_ = false;
    // the last command per destination kind (0: this strut, 1: all struts), for retries
    bool dup_valid_[2] = {false, false};
    uint16_t dup_seq_[2] = {0, 0};
    uint8_t dup_type_[2] = {0, 0};
    uint8_t dup_error_[2] = {0, 0};
    uint16_t dup_detail_[2] = {0, 0};
    static constexpr uint8_t kOutbox = 4;
    tg_frame_t outbox_[kOutbox];
    bool outbox_cmd_[kOutbox] = {};
    uint8_t outbox_head_ = 0, outbox_n_ = 0;
    uint32_t outbox_dropped_ = 0;    // events the full outbox could not take
    uint32_t outbox_reported_ = 0;   // outbox_dropped_ as of the last outbox_overflow LOG
    bool boot_stored_ = true;        // this boot's count reached storage (else: no link)
    bool base_boot_seen_ = false;
    uint32_t base_boot_ = 0;
    uint16_t reported_faults_ = 0;
    uint8_t last_prim_ = Sequencer::kNoPrimitive;
    uint8_t last_step_ = 0;
    uint8_t reply_error_ = 0;
    uint16_t reply_detail_ = 0;
};

}  // namespace tg
