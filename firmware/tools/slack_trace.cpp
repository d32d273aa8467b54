// tg-slack-trace (host only, CMake target tg-slack-trace): runs the strut's slack rule and stall
// check (firmware/core/failsafe.h TendonGuard, the very code the strut runs every control tick) on
// a trace of one tendon, so that the simulator's Python mirror can be checked against it line by
// line (firmware/README.md, "tg-slack-trace").
//
//   stdin, one tick per line:  t_ms u_cmd length_mm target_mm tol_mm max_pwm
//   stdout, one line per tick: t_ms state u_out      (state: run | slack | stall)
//
// t_ms: the strut's millisecond clock (unsigned 32-bit); u_cmd: the controller's output, a signed
// fraction of full PWM, positive lengthens (after the hard-limit check); length_mm: the filtered
// measured length; target_mm, tol_mm: the tendon's target and the step tolerance; max_pwm: the
// motor's MAX_PWM (0 < max_pwm <= 1). u_out: the command applied, 0 when slack-held or stalled.
// A target_mm that differs from the one the tendon was held at releases it (a new target), as
// does a length above target_mm + tol_mm. A stall latches: every later line is `stall 0`.
// Blank lines and lines starting with '#' are skipped (no output). Bad input: a message naming
// the line and field on stderr, exit status 2.
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "failsafe.h"

using tg::TendonGuard;

namespace {

constexpr int kFields = 6;
const char *const kFieldNames[kFields] = {"t_ms", "u_cmd", "length_mm", "target_mm", "tol_mm", "max_pwm"};

void usage(FILE *to)
{
    fprintf(to,
            "usage: tg-slack-trace [--stall-ms MS] < trace.txt\n"
            "Runs the strut firmware's slack rule and stall check (failsafe.h TendonGuard) on one\n"
            "tendon's trace.\n"
            "  stdin:  one line per control tick: t_ms u_cmd length_mm target_mm tol_mm max_pwm\n"
            "  stdout: one line per input line:   t_ms state u_out   (state: run, slack or stall;\n"
            "          u_out: the command applied, 0 when slack-held or stalled)\n"
            "options:\n"
            "  --stall-ms MS  the stall time STALL_MS in ms, 100..10000 (default 600, the firmware's\n"
            "                 default); the slack time is fixed at %u ms\n"
            "  -h, --help     this text\n",
            (unsigned)tg::SlackDetector::kSlackMs);
}

bool parse_u32(const char *s, unsigned long max, unsigned long *out)
{
    if (*s == '\0' || *s == '-' || *s == '+') return false;
    char *end = nullptr;
    errno = 0;
    unsigned long v = strtoul(s, &end, 10);
    if (errno != 0 || *end != '\0' || v > max) return false;
    *out = v;
    return true;
}

bool parse_finite(const char *s, float *out)
{
    char *end = nullptr;
    errno = 0;
    float v = strtof(s, &end);
    if (end == s || *end != '\0' || errno != 0 || !isfinite(v)) return false;
    *out = v;
    return true;
}

// The shortest decimal (6 to 9 significant digits) that reads back as the same float32: "0.7",
// not "0.699999988", so the output reads as the input was written.
void print_float(float v)
{
    char text[32];
    for (int digits = 6; digits <= 9; ++digits) {
        snprintf(text, sizeof text, "%.*g", digits, (double)v);
        if (strtof(text, nullptr) == v) break;
    }
    fputs(text, stdout);
}

int bad(unsigned long line, const char *field, const char *value, const char *why)
{
    fprintf(stderr, "tg-slack-trace: stdin line %lu: field %s: '%s' %s\n", line, field, value, why);
    return 2;
}

}  // namespace

int main(int argc, char **argv)
{
    unsigned long stall_ms = 600;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(argv[i], "--stall-ms") == 0 && i + 1 < argc) {
            if (!parse_u32(argv[++i], 10000, &stall_ms) || stall_ms < 100) {
                fprintf(stderr, "tg-slack-trace: --stall-ms: '%s' is not a whole number of ms in 100..10000\n",
                        argv[i]);
                return 2;
            }
            continue;
        }
        if (strcmp(argv[i], "--stall-ms") == 0) {
            fprintf(stderr, "tg-slack-trace: --stall-ms needs a value in ms (see --help)\n");
            return 2;
        }
        fprintf(stderr, "tg-slack-trace: unknown argument '%s' (see --help)\n", argv[i]);
        return 2;
    }

    TendonGuard guard;
    char buf[512];
    unsigned long line = 0;
    while (fgets(buf, sizeof buf, stdin) != nullptr) {
        ++line;
        size_t n = strlen(buf);
        if (n == sizeof buf - 1 && buf[n - 1] != '\n') {
            fprintf(stderr, "tg-slack-trace: stdin line %lu: longer than %zu characters\n", line, sizeof buf - 2);
            return 2;
        }
        char *tok[kFields + 1] = {};
        int nf = 0;
        for (char *p = strtok(buf, " \t\r\n"); p != nullptr; p = strtok(nullptr, " \t\r\n")) {
            if (nf <= kFields) tok[nf] = p;
            ++nf;
        }
        if (nf == 0 || tok[0][0] == '#') continue;
        if (nf != kFields) {
            fprintf(stderr,
                    "tg-slack-trace: stdin line %lu: %d fields, expected %d (t_ms u_cmd length_mm target_mm "
                    "tol_mm max_pwm)\n",
                    line, nf, kFields);
            return 2;
        }
        unsigned long t_ms = 0;
        if (!parse_u32(tok[0], 0xFFFFFFFFul, &t_ms)) {
            return bad(line, kFieldNames[0], tok[0], "is not a whole number of ms in 0..4294967295");
        }
        float v[kFields] = {};
        for (int k = 1; k < kFields; ++k) {
            if (!parse_finite(tok[k], &v[k])) return bad(line, kFieldNames[k], tok[k], "is not a finite number");
        }
        if (v[4] < 0.0f) return bad(line, kFieldNames[4], tok[4], "is negative");
        if (!(v[5] > 0.0f && v[5] <= 1.0f)) return bad(line, kFieldNames[5], tok[5], "is not in (0, 1]");
        guard.configure((uint32_t)stall_ms, v[5]);
        float u_out = 0.0f;
        TendonGuard::State s = guard.update(v[1], v[2], v[3], v[4], (uint32_t)t_ms, &u_out);
        const char *name = s == TendonGuard::kSlack ? "slack" : s == TendonGuard::kStall ? "stall" : "run";
        printf("%lu %s ", t_ms, name);
        print_float(u_out == 0.0f ? 0.0f : u_out);  // never "-0"
        fputc('\n', stdout);
    }
    if (ferror(stdin)) {
        fprintf(stderr, "tg-slack-trace: reading stdin failed\n");
        return 2;
    }
    return 0;
}
