// plant_port.cpp (POSIX): see plant_port.h.
#include "plant_port.h"
#include "loopback_udp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

namespace tg {

static_assert(sizeof(sockaddr_in) <= 32, "peer buffer too small");

void PlantPort::use_builtin(const PlantSettings &s, float l0_mm, float l1_mm, const int8_t electrode_motor[3])
{
    model_.configure(s);
    model_.reset(l0_mm, l1_mm);
    model_.set_electrode_map(electrode_motor);
}

bool PlantPort::use_udp(uint16_t local_port)
{
    int fd = open_loopback_udp(local_port, nullptr);
    if (fd < 0) return false;
    fd_ = fd;
    return true;
}

bool PlantPort::use_step_port(uint16_t local_port)
{
    if (!use_udp(local_port)) return false;
    step_only_ = true;
    return true;
}

bool PlantPort::counts(uint16_t out[3])
{
    if (!external()) {
        model_.counts(out);
        return true;
    }
    if (!have_counts_) return false;
    memcpy(out, ext_counts_, sizeof ext_counts_);
    return true;
}

void PlantPort::advance_to(uint64_t now_us)
{
    if (external()) return;
    if (!model_started_) {
        model_us_ = now_us;
        model_started_ = true;
        return;
    }
    while (model_us_ < now_us) {
        uint64_t dt = now_us - model_us_;
        if (dt > 1000u) dt = 1000u;
        model_.step(cmd_, standby_, (float)dt * 1.0e-6f);
        model_us_ += dt;
    }
}

bool PlantPort::receive(uint64_t *t_us)
{
    if (!has_port()) return false;
    bool got = false;
    for (;;) {
        char buf[128];
        sockaddr_in from{};
        socklen_t fl = sizeof from;
        ssize_t n = recvfrom(fd_, buf, sizeof buf - 1, 0, (sockaddr *)&from, &fl);
        if (n <= 0) break;
        buf[n] = '\0';
        unsigned long long t = 0;
        unsigned c0 = 0, c1 = 0, c2 = 0;
        int got_fields = sscanf(buf, "S %llu %u %u %u", &t, &c0, &c1, &c2);
        if (step_only_ && got_fields >= 1) {  // the built-in model makes the counts: only the time counts
            memcpy(peer_, &from, sizeof from);
            have_peer_ = true;
            *t_us = t;
            got = true;
            continue;
        }
        if (got_fields != 4 || c0 > 1023 || c1 > 1023 || c2 > 1023) {
            fprintf(stderr, "strut-sil: plant port: ignoring malformed line '%.60s'\n", buf);
            continue;
        }
        memcpy(peer_, &from, sizeof from);
        have_peer_ = true;
        ext_counts_[0] = (uint16_t)c0;
        ext_counts_[1] = (uint16_t)c1;
        ext_counts_[2] = (uint16_t)c2;
        have_counts_ = true;
        *t_us = t;
        got = true;
    }
    return got;
}

void PlantPort::send_commands(uint64_t t_us)
{
    if (!has_port() || !have_peer_) return;
    char buf[96];
    int n = snprintf(buf, sizeof buf, "M %llu %.4f %.4f %d\n", (unsigned long long)t_us, (double)cmd_[0],
                     (double)cmd_[1], standby_ ? 1 : 0);
    if (n > 0) (void)sendto(fd_, buf, (size_t)n, 0, (const sockaddr *)peer_, sizeof(sockaddr_in));
}

}  // namespace tg
