// main.cpp (POSIX): `strut-sil`, one strut's firmware as a host process (SIL).
//
// The same core (firmware/core) as the board, with real UDP datagrams on 127.0.0.1, a real-time
// or simulator-stepped clock, and the built-in motor + tendon model or an external plant on a UDP
// port (plant_port.h; firmware/README.md documents the line protocol). Run `strut-sil --help`.
#ifndef PIO_UNIT_TESTING  // `pio test -e native` builds the HAL with the tests, which bring main()

#include <errno.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "battery_sense.h"
#include "clock.h"
#include "console_port.h"
#include "datagram_link.h"
#include "motor_driver.h"
#include "parent_watch.h"
#include "plant_port.h"
#include "reference_calibration.h"
#include "storage.h"
#include "strain_sensor.h"
#include "strut.h"
#include "text.h"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

const char kUsage[] =
    "usage: strut-sil --strut-id N --port P --base HOST:PORT --key-file FILE [options]\n"
    "\n"
    "One strut's firmware (the portable core) as a host process for software-in-the-loop runs.\n"
    "\n"
    "  --strut-id N         strut (board) id 0..2 (node id N+1); provisions the stored config\n"
    "  --port P             this strut's UDP port on 127.0.0.1 (0: any free port, printed)\n"
    "  --base HOST:PORT     the base station's UDP address (default 127.0.0.1:9750)\n"
    "  --key-file FILE      the robot's 32-byte protocol key as 64 hex digits\n"
    "  --state-dir DIR      where the persisted configuration lives (default: in memory only;\n"
    "                       boot ids then restart at 1, which a base station rejects as replays)\n"
    "  --clock real|stepped real time, or stepped by S lines: the external plant's (--plant udp:PORT)\n"
    "                       or, with the built-in plant, a stepper's on --step-port (default real)\n"
    "  --step-port P        built-in plant on a stepped clock: \"S <time_us>\" lines on 127.0.0.1:P set\n"
    "                       the clock and run the ticks due; the strut answers an M line each\n"
    "  --plant builtin|udp:PORT  built-in motor+tendon model (default) or an external simulator\n"
    "                       on 127.0.0.1:PORT (line protocol in firmware/README.md)\n"
    "  --plant-init-mm A,B  built-in plant: initial lengths of motor 0 / motor 1 tendons (200,200)\n"
    "  --plant-noise        built-in plant: +-1 count sensor noise\n"
    "  --plant-speed F      built-in plant: motor speed x F (default 1; the SIL demo runs faster)\n"
    "  --plant-polarity A,B built-in plant: motor wiring polarity, +1 or -1 each (1,1)\n"
    "  --plant-jam M@T_S    built-in plant: motor M's winch (0 or 1) jams T_S seconds of strut time\n"
    "                       after start, its tendon held still whatever the command (a fault test)\n"
    "  --battery PROFILE    pack voltage: V, or steps V@T_S,... (volts from T_S seconds after start,\n"
    "                       e.g. 7.8,6.2@5); below 6.6 V for 1 s the strut brakes, FAULT BATTERY_LOW\n"
    "                       (default: not measured, TELEMETRY battery_dv 0)\n"
    "  --loss P             drop each datagram with probability P (both directions, default 0)\n"
    "  --delay-ms D         add D ms one-way delay (both directions, default 0)\n"
    "  --jitter-ms J        add a uniform 0..J ms to the delay (default 0; reorders datagrams)\n"
    "  --duplicate P        deliver each datagram twice with probability P (both directions, default 0)\n"
    "  --seed S             seed of the loss / delay generator (default 1)\n"
    "  --console            read provisioning console commands from stdin (see firmware/README.md)\n"
    "  --duration-s T       exit after T seconds of strut time (default: run until SIGINT/SIGTERM)\n"
    "  --status-file FILE   write a final status line (ticks, worst loop time, link counters) at exit\n"
    "\n"
    "It also stops (motors to standby, status line written) when the process that started it ends,\n"
    "however it ends (kill -9 included), so no strut-sil outlives its test runner or daemon.\n"
    "  -h, --help           this text\n";

int fail(const char *msg, const char *value)
{
    fprintf(stderr, "strut-sil: %s%s%s%s\n(try --help)\n", msg, value ? " '" : "", value ? value : "",
            value ? "'" : "");
    return 2;
}

bool parse_pair(const char *s, float *a, float *b)
{
    char buf[64];
    if (strlen(s) >= sizeof buf) return false;
    strcpy(buf, s);
    char *comma = strchr(buf, ',');
    if (comma == nullptr) return false;
    *comma = '\0';
    return tg::parse_float(buf, a) && tg::parse_float(comma + 1, b);
}

bool read_key(const char *path, uint8_t key[32], char *err, size_t errcap)
{
    FILE *f = fopen(path, "r");
    if (f == nullptr) {
        snprintf(err, errcap, "cannot open key file '%s': %s", path, strerror(errno));
        return false;
    }
    char buf[200];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r' || buf[n - 1] == ' ')) buf[--n] = '\0';
    if (n != 64 || !tg::parse_hex(buf, key, 32)) {
        snprintf(err, errcap, "key file '%s': expected exactly 64 hex digits (32 bytes), got %zu characters",
                 path, n);
        return false;
    }
    return true;
}

}  // namespace

int main(int argc, char **argv)
{
    const tg::ParentWatch parent;  // first, so that the parent it records is the one that started us
    int strut_id = -1;
    long port = -1;
    char base_host[64] = "127.0.0.1";
    long base_port = 9750;
    const char *key_file = nullptr, *state_dir = nullptr, *status_file = nullptr;
    bool stepped = false, console = false, noise = false;
    long plant_port = -1, step_port = -1;
    int jam_motor = -1;  // --plant-jam
    float jam_after_s = 0.0f;
    float init0 = 200.0f, init1 = 200.0f, pol0 = 1.0f, pol1 = 1.0f, duration = -1.0f;
    tg::LinkImpairment imp;

    static const option opts[] = {
        {"strut-id", required_argument, nullptr, 'i'}, {"port", required_argument, nullptr, 'p'},
        {"base", required_argument, nullptr, 'b'},     {"key-file", required_argument, nullptr, 'k'},
        {"state-dir", required_argument, nullptr, 's'}, {"clock", required_argument, nullptr, 'c'},
        {"plant", required_argument, nullptr, 'P'},    {"plant-init-mm", required_argument, nullptr, 'I'},
        {"plant-noise", no_argument, nullptr, 'N'},    {"plant-polarity", required_argument, nullptr, 'Q'},
        {"loss", required_argument, nullptr, 'l'},     {"delay-ms", required_argument, nullptr, 'd'},
        {"jitter-ms", required_argument, nullptr, 'j'}, {"seed", required_argument, nullptr, 'S'},
        {"console", no_argument, nullptr, 'C'},        {"duration-s", required_argument, nullptr, 'D'},
        {"status-file", required_argument, nullptr, 'F'}, {"plant-speed", required_argument, nullptr, 'V'}, {"help", no_argument, nullptr, 'h'},
        {"battery", required_argument, nullptr, 'B'},
        {"duplicate", required_argument, nullptr, 'U'},
        {"step-port", required_argument, nullptr, 'T'},
        {"plant-jam", required_argument, nullptr, 'J'},
        {nullptr, 0, nullptr, 0}};
    float plant_speed = 1.0f;  // built-in plant motor speed multiplier (--plant-speed)
    const char *battery_profile = nullptr;  // --battery
    int o;
    while ((o = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        uint32_t u = 0;
        float f = 0.0f;
        switch (o) {
        case 'B': battery_profile = optarg; break;
        case 'V':
            if (!tg::parse_float(optarg, &f) || f <= 0.0f || f > 20.0f) return fail("--plant-speed must be in (0, 20], got", optarg);
            plant_speed = f;
            break;
        case 'i':
            if (!tg::parse_uint(optarg, &u) || u > 2) return fail("--strut-id must be 0, 1 or 2, got", optarg);
            strut_id = (int)u;
            break;
        case 'p':
            if (!tg::parse_uint(optarg, &u) || u > 65535) return fail("--port must be 0..65535, got", optarg);
            port = (long)u;
            break;
        case 'b': {
            const char *colon = strrchr(optarg, ':');
            if (colon == nullptr || (size_t)(colon - optarg) >= sizeof base_host || !tg::parse_uint(colon + 1, &u) ||
                u == 0 || u > 65535)
                return fail("--base must be HOST:PORT (e.g. 127.0.0.1:9750), got", optarg);
            memcpy(base_host, optarg, (size_t)(colon - optarg));
            base_host[colon - optarg] = '\0';
            base_port = (long)u;
            break;
        }
        case 'k': key_file = optarg; break;
        case 's': state_dir = optarg; break;
        case 'c':
            if (strcmp(optarg, "real") == 0) stepped = false;
            else if (strcmp(optarg, "stepped") == 0) stepped = true;
            else return fail("--clock must be 'real' or 'stepped', got", optarg);
            break;
        case 'P':
            if (strcmp(optarg, "builtin") == 0) plant_port = -1;
            else if (strncmp(optarg, "udp:", 4) == 0 && tg::parse_uint(optarg + 4, &u) && u > 0 && u <= 65535)
                plant_port = (long)u;
            else return fail("--plant must be 'builtin' or 'udp:PORT', got", optarg);
            break;
        case 'I':
            if (!parse_pair(optarg, &init0, &init1) || init0 < 80.0f || init1 < 80.0f || init0 > 260.0f ||
                init1 > 260.0f)
                return fail("--plant-init-mm must be two lengths 80..260 mm like 200,200, got", optarg);
            break;
        case 'N': noise = true; break;
        case 'J': {
            const char *at = strchr(optarg, '@');
            if (at == nullptr || at - optarg != 1 || (optarg[0] != '0' && optarg[0] != '1') ||
                !tg::parse_float(at + 1, &f) || f < 0.0f)
                return fail("--plant-jam must be MOTOR@SECONDS with motor 0 or 1, like 0@2.5, got", optarg);
            jam_motor = optarg[0] - '0';
            jam_after_s = f;
            break;
        }
        case 'T':
            if (!tg::parse_uint(optarg, &u) || u == 0 || u > 65535) return fail("--step-port must be 1..65535, got", optarg);
            step_port = (long)u;
            break;
        case 'Q':
            if (!parse_pair(optarg, &pol0, &pol1) || (pol0 != 1.0f && pol0 != -1.0f) || (pol1 != 1.0f && pol1 != -1.0f))
                return fail("--plant-polarity must be two of +1/-1 like 1,-1, got", optarg);
            break;
        case 'l':
            if (!tg::parse_float(optarg, &f) || f < 0.0f || f > 1.0f) return fail("--loss must be 0..1, got", optarg);
            imp.loss = f;
            break;
        case 'U':
            if (!tg::parse_float(optarg, &f) || f < 0.0f || f > 1.0f) return fail("--duplicate must be 0..1, got", optarg);
            imp.duplicate = f;
            break;
        case 'd':
            if (!tg::parse_uint(optarg, &u) || u > 10000) return fail("--delay-ms must be 0..10000, got", optarg);
            imp.delay_ms = u;
            break;
        case 'j':
            if (!tg::parse_uint(optarg, &u) || u > 10000) return fail("--jitter-ms must be 0..10000, got", optarg);
            imp.jitter_ms = u;
            break;
        case 'S':
            if (!tg::parse_uint(optarg, &u)) return fail("--seed must be an unsigned integer, got", optarg);
            imp.seed = u;
            break;
        case 'C': console = true; break;
        case 'D':
            if (!tg::parse_float(optarg, &f) || f <= 0.0f) return fail("--duration-s must be > 0, got", optarg);
            duration = f;
            break;
        case 'F': status_file = optarg; break;
        case 'h': fputs(kUsage, stdout); return 0;
        default: return fail("unknown option", nullptr);
        }
    }
    if (optind < argc) return fail("unexpected argument", argv[optind]);
    if (strut_id < 0) return fail("--strut-id is required", nullptr);
    if (port < 0) return fail("--port is required", nullptr);
    if (key_file == nullptr) return fail("--key-file is required", nullptr);
    if (stepped && plant_port < 0 && step_port < 0)
        return fail("--clock stepped needs --plant udp:PORT (a simulator steps it) or --step-port P (the built-in plant, stepped)",
                    nullptr);
    if (jam_motor >= 0 && plant_port >= 0)
        return fail("--plant-jam is for the built-in plant (an external simulator jams its own winches)", nullptr);
    if (step_port >= 0 && (!stepped || plant_port >= 0))
        return fail("--step-port is for the built-in plant on a stepped clock (--clock stepped, no --plant udp:PORT)", nullptr);
    uint8_t key[32];
    char err[300];
    if (!read_key(key_file, key, err, sizeof err)) return fail(err, nullptr);

    tg::PosixClock clock(stepped ? tg::PosixClock::kStepped : tg::PosixClock::kReal);
    if (stepped) clock.set_us(1000000u);
    tg::PlantPort plant;
    const tg::StrutWiring *w = tg::wiring_for((uint8_t)strut_id);
    if (plant_port >= 0) {
        if (!plant.use_udp((uint16_t)plant_port)) return fail("cannot bind the plant port", nullptr);
    } else {
        tg::PlantSettings ps;
        for (int e = 0; e < 3; ++e) {
            ps.cal_m[e] = tg::kRefCalM[w->sensor_tendon[e]];
            ps.cal_b[e] = tg::kRefCalB[w->sensor_tendon[e]];
        }
        ps.polarity[0] = pol0;
        ps.polarity[1] = pol1;
        ps.noise = noise;
        ps.no_load_rpm *= plant_speed;
        ps.seed = imp.seed + (uint32_t)strut_id;
        int8_t emap[3] = {-1, -1, -1};
        for (int m = 0; m < 2; ++m) emap[w->motor_sensor[m]] = (int8_t)m;
        plant.use_builtin(ps, init0, init1, emap);
        if (step_port >= 0 && !plant.use_step_port((uint16_t)step_port)) return fail("cannot bind the step port", nullptr);
    }
    tg::PosixMotorDriver motors(&plant);
    tg::PosixStrainSensor strain(&plant);
    tg::UdpDatagram net(&clock, imp);
    if (!net.open((uint16_t)port, base_host, (uint16_t)base_port))
        return fail("cannot open the UDP socket (port in use, or bad --base host)", nullptr);
    tg::PosixStorage storage(state_dir);
    tg::PosixConsolePort con(console);
    tg::PosixBattery battery(&clock);
    if (battery_profile != nullptr) {
        const char *why = "";
        if (!battery.set_profile(battery_profile, clock.now_ms(), &why)) {
            fprintf(stderr, "strut-sil: --battery '%s': %s (want V or V@T_S,V@T_S..., e.g. 7.8,6.2@5)\n", battery_profile, why);
            return 2;
        }
    }
    static tg::Strut strut(tg::StrutHal{&clock, &motors, &strain, &net, &storage, &con, &battery});
    strut.begin();
    strut.provision((uint8_t)strut_id, key);
    memset(key, 0, sizeof key);
    if (!strut.save_config()) fprintf(stderr, "strut-sil: warning: cannot write the state directory\n");

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
    fprintf(stderr, "strut-sil: strut %d (node %d) on 127.0.0.1:%u, base %s:%ld, boot %u, clock %s, plant %s\n",
            strut_id, strut_id + 1, net.bound_port(), base_host, base_port, (unsigned)strut.config().boot_count,
            stepped ? "stepped" : "real", plant.external() ? "udp" : (plant.has_port() ? "builtin, stepped" : "builtin"));

    uint64_t t_start = clock.now64_us();
    while (!g_stop) {
        if (parent.gone()) {
            fprintf(stderr, "strut-sil: strut %d: the process that started it (pid %ld) has ended; stopping\n",
                    strut_id, (long)parent.parent());
            break;
        }
        uint64_t now = clock.now64_us();
        if (duration > 0.0f && (float)(now - t_start) * 1.0e-6f >= duration) break;
        if (jam_motor >= 0 && (float)(now - t_start) * 1.0e-6f >= jam_after_s) {
            plant.model().jam((uint8_t)jam_motor, true);
            jam_motor = -1;
        }
        if (!plant.external()) plant.advance_to(now);
        if (stepped) {
            pollfd pf[1] = {{plant.fd(), POLLIN, 0}};  // only an S line moves a stepped strut
            (void)::poll(pf, 1, 50);
            uint64_t t = 0;
            if (plant.receive(&t)) {
                clock.set_us(t);
                if (!plant.external()) plant.advance_to(clock.now64_us());  // the built-in model, to t
                // run every control tick due by t (poll() runs at most one per call)
                for (int i = 0; i < 1000; ++i) {
                    uint32_t before = strut.ticks();
                    strut.poll();
                    if (strut.ticks() == before) break;
                }
                plant.send_commands(clock.now64_us());
            }
            // Datagrams that arrive between S lines wait for the next one: each is handled at the
            // S line's time, whatever the host's scheduling, so the same S lines and datagrams give
            // the same run (the twin's determinism, issue 16).
            continue;
        }
        uint32_t before = strut.ticks();
        strut.poll();
        if (plant.external() && strut.ticks() != before) plant.send_commands(now);
        uint64_t t_dummy;
        if (plant.external()) (void)plant.receive(&t_dummy);
        // sleep until the next tick is near, or a datagram arrives
        pollfd pf[3] = {{net.fd(), POLLIN, 0}, {plant.fd(), POLLIN, 0}, {console ? 0 : -1, POLLIN, 0}};
        (void)::poll(pf, 3, 1);
    }
    motors.standby();
    if (plant.external()) plant.send_commands(clock.now64_us());
    const tg::Link::Stats &st = strut.link().stats();
    // Every receive outcome by its codec_errors name (rx_ok, rx_truncated, ..., rx_bad_mac,
    // rx_replay), then the HAL's and the strut's own counters: the same numbers HEALTH reports.
    char line[900];
    tg::TextBuf tb(line, sizeof line);
    tb.str("strut-sil: strut ").u32((uint32_t)strut_id).str(" exit: ticks ").u32(strut.ticks());
    tb.str(" loop_max_us ").u32(strut.loop_max_us_total()).str(" rx_ok ").u32(st.rx_status[TG_OK]);
    for (unsigned c = 1; c < TG_STATUS_COUNT; ++c) {
        char name[32];
        const char *n = tg_status_name((tg_status_t)c);
        if (n == nullptr) continue;
        size_t k = 0;
        for (; n[k] != '\0' && k + 1 < sizeof name; ++k) name[k] = (char)((n[k] >= 'A' && n[k] <= 'Z') ? n[k] + 32 : n[k]);
        name[k] = '\0';
        tb.str(" rx_").str(name).str(" ").u32(st.rx_status[c]);
    }
    tb.str(" rx_oversized ").u32(net.oversized()).str(" rx_not_for_us ").u32(st.rx_not_for_us);
    tb.str(" tx_frames ").u32(st.tx_frames).str(" tx_bytes ").u32(st.tx_bytes).str(" tx_failed ").u32(st.tx_failed);
    tb.str(" retries ").u32(st.retries).str(" gave_up ").u32(st.gave_up);
    tb.str(" outbox_dropped ").u32(strut.outbox_dropped()).str(" loop_overruns ").u32(strut.loop_overruns());
    tb.str(" heartbeat_max_gap_ms ").u32(strut.heartbeat_max_gap_ms());
    tb.str(" sim_dropped ").u32(net.dropped()).str(" sim_duplicated ").u32(net.duplicated()).str("\n");
    fputs(line, stderr);
    if (status_file != nullptr) {
        FILE *f = fopen(status_file, "w");
        if (f != nullptr) {
            fputs(line, f);
            fclose(f);
        }
    }
    return 0;
}

#endif  // PIO_UNIT_TESTING
