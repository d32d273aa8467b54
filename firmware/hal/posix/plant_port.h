// plant_port.h (POSIX, SIL only): where strut-sil's motor commands go and its sensor readings
// come from. Either the built-in motor + tendon model (hal/posix/plant_model.h), stepped along with
// the clock, or an external simulator on a UDP port (the line protocol in firmware/README.md,
// "Plant interface"):
//   simulator -> strut:  "S <time_us> <counts0> <counts1> <counts2>\n"
//   strut -> simulator:  "M <time_us> <cmd0> <cmd1> <standby>\n"   (after each control tick)
// In stepped-clock mode each S line sets the strut's clock to time_us and runs the control ticks
// due by then; the strut answers with one M line. The built-in model can be stepped the same way
// (`--clock stepped --step-port P`): then the S line is "S <time_us>" alone (the model makes the
// counts) and the M line only says the strut is done with that time.
#pragma once
#include <stdint.h>

#include "clock.h"
#include "plant_model.h"

namespace tg {

class PlantPort {
public:
    // Built-in model.
    void use_builtin(const PlantSettings &s, float l0_mm, float l1_mm, const int8_t electrode_motor[3]);
    // External simulator: bind 127.0.0.1:local_port; replies go to the sender of the last S line.
    bool use_udp(uint16_t local_port);
    // Built-in model on a stepped clock: bind 127.0.0.1:local_port for "S <time_us>" lines.
    bool use_step_port(uint16_t local_port);
    // The counts come from an external simulator (not the built-in model).
    bool external() const { return fd_ >= 0 && !step_only_; }
    // S lines arrive on a port (an external simulator, or the built-in model's stepper).
    bool has_port() const { return fd_ >= 0; }
    int fd() const { return fd_; }

    // Motor driver side.
    void set_command(uint8_t m, float cmd) { cmd_[m] = cmd; }
    void set_standby(bool on) { standby_ = on; }
    // Sensor side: latest counts; false when none has arrived yet (external mode).
    bool counts(uint16_t out[3]);

    // Built-in: advances the model to clock time now_us (sub-steps of at most 1 ms).
    void advance_to(uint64_t now_us);
    // With a port: reads pending S lines; returns true when one arrived (time in *t_us).
    bool receive(uint64_t *t_us);
    // With a port: sends the M line for time t_us.
    void send_commands(uint64_t t_us);

    PlantModel &model() { return model_; }

private:
    PlantModel model_;
    int fd_ = -1;
    bool step_only_ = false;  // use_step_port(): the port carries time only
    bool have_peer_ = false;
    unsigned char peer_[32] = {};  // struct sockaddr_in, kept opaque here
    uint64_t model_us_ = 0;
    bool model_started_ = false;
    float cmd_[2] = {0.0f, 0.0f};
    bool standby_ = true;
    uint16_t ext_counts_[3] = {0, 0, 0};
    bool have_counts_ = false;
};

}  // namespace tg
