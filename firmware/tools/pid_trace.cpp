// pid_trace (host only, CMake target tg-pid-trace): runs the strut's own TendonPid (core/pid.cpp)
// on a trace read from stdin, so the simulator's firmware mirror (sim/tensegrity_sim/controller.py)
// can be checked against the real code (tests/python/sim/test_pid_mirror.py).
//   usage: tg-pid-trace --defaults     print the strut's PID defaults (config_defaults) as JSON
//          tg-pid-trace < trace        first line: kp ki kd max_pwm min_pwm deadband_mm d_tau_s dt_s
//                                      (or "defaults DT_S"); then one "target_mm meas_mm" per line;
//                                      prints one output u (PWM fraction, u > 0 lengthens) per line
// Errors name the line and exit 2. Not part of the board build.
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "pid.h"

using namespace tg;

namespace {

int print_defaults()
{
    Config c;
    config_defaults(c);
    // One motor's values: config_defaults sets both motors alike.
    printf("{\"kp_per_mm\": %.9g, \"ki_per_mm_s\": %.9g, \"kd_per_mm_per_s\": %.9g, \"max_pwm\": %.9g, "
           "\"min_pwm\": %.9g, \"deadband_mm\": %.9g, \"d_tau_s\": %.9g, \"loop_hz\": %.9g, \"stall_ms\": %.9g, "
           "\"len_min_mm\": %.9g, \"len_max_mm\": %.9g}\n",
           (double)c.kp[0], (double)c.ki[0], (double)c.kd[0], (double)c.max_pwm[0], (double)c.min_pwm[0],
           (double)c.deadband_mm[0], (double)kPidDerivTauS, (double)c.loop_hz, (double)c.stall_ms,
           (double)c.len_min_mm[0], (double)c.len_max_mm[0]);
    return 0;
}

bool read_settings(const char *line, PidSettings *s, float *dt)
{
    char word[16] = {};
    if (sscanf(line, "%15s %f", word, dt) == 2 && strcmp(word, "defaults") == 0) {
        Config c;
        config_defaults(c);
        *s = PidSettings{c.kp[0], c.ki[0], c.kd[0], c.max_pwm[0], c.min_pwm[0], c.deadband_mm[0], kPidDerivTauS};
        return *dt > 0.0f;
    }
    return sscanf(line, "%f %f %f %f %f %f %f %f", &s->kp, &s->ki, &s->kd, &s->max_pwm, &s->min_pwm,
                  &s->deadband_mm, &s->d_tau_s, dt) == 8 &&
           *dt > 0.0f;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--defaults") == 0) return print_defaults();
    if (argc > 1) {
        fprintf(stderr, "usage: tg-pid-trace [--defaults] < trace (see firmware/tools/pid_trace.cpp)\n");
        return 2;
    }
    char line[256];
    if (fgets(line, sizeof line, stdin) == nullptr) {
        fprintf(stderr, "tg-pid-trace: line 1: missing the settings line\n");
        return 2;
    }
    PidSettings s{};
    float dt = 0.0f;
    if (!read_settings(line, &s, &dt)) {
        fprintf(stderr, "tg-pid-trace: line 1: expected 'kp ki kd max_pwm min_pwm deadband_mm d_tau_s dt_s' "
                        "or 'defaults DT_S', got: %s", line);
        return 2;
    }
    TendonPid pid;
    pid.configure(s, dt);
    for (unsigned n = 2; fgets(line, sizeof line, stdin) != nullptr; ++n) {
        float target = 0.0f, meas = 0.0f;
        if (sscanf(line, "%f %f", &target, &meas) != 2) {
            fprintf(stderr, "tg-pid-trace: line %u: expected 'target_mm meas_mm', got: %s", n, line);
            return 2;
        }
        printf("%.9g\n", (double)pid.update(target, meas));
    }
    return 0;
}
