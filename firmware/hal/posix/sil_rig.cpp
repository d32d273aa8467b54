// sil_rig.cpp (POSIX): see sil_rig.h.
#include "sil_rig.h"

#include <string.h>

#include "reference_calibration.h"

namespace tg {

namespace {
PlantSettings plant_for(uint8_t id)
{
    PlantSettings ps;
    const StrutWiring *w = wiring_for(id);
    for (int e = 0; e < 3; ++e) {
        ps.cal_m[e] = kRefCalM[w->sensor_tendon[e]];
        ps.cal_b[e] = kRefCalB[w->sensor_tendon[e]];
    }
    return ps;
}
}  // namespace

SilRig::SilRig(uint8_t strut_id, const uint8_t key[32], float l0_mm, float l1_mm, uint32_t local_start_ms)
    : clock(PosixClock::kStepped), motors(&plant), strain(&plant), storage(nullptr), console(false),
      battery(&clock), strut(StrutHal{&clock, &motors, &strain, &net, &storage, &console, &battery}), id(strut_id)
{
    clock.set_us((uint64_t)local_start_ms * 1000u);
    const StrutWiring *w = wiring_for(strut_id);
    int8_t emap[3] = {-1, -1, -1};
    for (int m = 0; m < 2; ++m) emap[w->motor_sensor[m]] = (int8_t)m;
    plant.use_builtin(plant_for(strut_id), l0_mm, l1_mm, emap);
    plant.advance_to(clock.now64_us());
    strut.begin();
    strut.provision(strut_id, key);
}

void SilRig::calibrate()
{
    Config c = strut.config();
    const StrutWiring *w = wiring_for(id);
    for (uint8_t e = 0; e < 3; ++e) {
        (void)config_set(c, TG_PARAM_CAL_M, e, kRefCalM[w->sensor_tendon[e]]);
        (void)config_set(c, TG_PARAM_CAL_B, e, kRefCalB[w->sensor_tendon[e]]);
    }
    (void)strut.apply_config(c);
}

void SilRig::advance_us(uint64_t us)
{
    uint64_t end = clock.now64_us() + us;
    while (clock.now64_us() < end) {
        uint64_t step = end - clock.now64_us();
        if (step > 1000u) step = 1000u;
        clock.advance_us(step);
        plant.advance_to(clock.now64_us());
        strut.poll();
    }
}

BaseSim::BaseSim(const uint8_t key[32], SilRig *const *rigs, int nrigs, uint32_t base_start_ms)
    : base_ms(base_start_ms), nrigs_(nrigs > 3 ? 3 : nrigs)
{
    memcpy(key_, key, 32);
    for (int i = 0; i < nrigs_; ++i) rigs_[i] = rigs[i];
    if (tg_receiver_init(&rx_, key, TG_TABLE_HASH) != TG_OK) rx_errors++;
}

void BaseSim::send(tg_frame_t *f, uint8_t dst, bool ack_req)
{
    f->header.src = TG_NODE_BASE;
    f->header.dst = dst;
    f->header.seq = ++seq_;
    f->header.flags = ack_req ? TG_FLAG_ACK_REQ : 0;
    f->header.boot_id = boot_id_;
    f->header.counter = ++counter_;
    last_sent_ = *f;
    last_dst_ = dst;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t n = 0;
    if (tg_encode_frame(f, key_, TG_TABLE_HASH, buf, sizeof buf, &n) != TG_OK) return;
    for (int i = 0; i < nrigs_; ++i) {
        uint8_t node = (uint8_t)(TG_NODE_STRUT0 + rigs_[i]->id);
        if (dst == TG_NODE_ALL_STRUTS || dst == node) rigs_[i]->net.push(buf, n);
    }
}

void BaseSim::resend_last_as_retry()
{
    tg_frame_t f = last_sent_;
    f.header.flags = (uint8_t)(f.header.flags | TG_FLAG_RETRY);
    f.header.counter = ++counter_;
    uint8_t buf[TG_MAX_FRAME_BYTES];
    size_t n = 0;
    if (tg_encode_frame(&f, key_, TG_TABLE_HASH, buf, sizeof buf, &n) != TG_OK) return;
    for (int i = 0; i < nrigs_; ++i) {
        uint8_t node = (uint8_t)(TG_NODE_STRUT0 + rigs_[i]->id);
        if (last_dst_ == TG_NODE_ALL_STRUTS || last_dst_ == node) rigs_[i]->net.push(buf, n);
    }
}

void BaseSim::send_raw(int rig, const uint8_t *buf, size_t len) { rigs_[rig]->net.push(buf, len); }

void BaseSim::heartbeat()
{
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_HEARTBEAT);
    f.msg.heartbeat.base_time_ms = base_ms;
    send(&f, TG_NODE_ALL_STRUTS, false);
}

void BaseSim::collect()
{
    for (int i = 0; i < nrigs_; ++i) {
        MemoryDatagram &net = rigs_[i]->net;
        for (int k = 0; k < net.sent_count(); ++k) {
            size_t len = 0;
            const uint8_t *b = net.sent(k, &len);
            tg_frame_t f;
            if (tg_receive(&rx_, b, len, &f) != TG_OK) {
                rx_errors++;
                continue;
            }
            if (f.header.type == TG_MSG_TELEMETRY) {
                telemetry_count++;
                last_telemetry[f.header.src & 3] = f.msg.telemetry;
                if (!keep_telemetry) continue;
            }
            if (n_ < kInbox) {
                inbox_[n_] = f;
                inbox_ms_[n_] = base_ms;
                n_++;
            } else {  // keep the newest
                memmove(inbox_, inbox_ + 1, sizeof inbox_[0] * (kInbox - 1));
                memmove(inbox_ms_, inbox_ms_ + 1, sizeof inbox_ms_[0] * (kInbox - 1));
                inbox_[kInbox - 1] = f;
                inbox_ms_[kInbox - 1] = base_ms;
            }
            if (f.header.type == TG_MSG_STEP_REACHED || f.header.type == TG_MSG_FAULT) {
                if (auto_ack && (f.header.flags & TG_FLAG_ACK_REQ)) {
                    tg_frame_t a;
                    tg_frame_clear(&a, TG_MSG_ACK);
                    a.msg.ack.acked_seq = f.header.seq;
                    a.msg.ack.acked_type = f.header.type;
                    send(&a, f.header.src, false);
                }
                if (f.header.type == TG_MSG_STEP_REACHED) on_step_reached(f);
            }
        }
        net.clear_sent();
    }
}

void BaseSim::on_step_reached(const tg_frame_t &f)
{
    if (!auto_advance || f.msg.step_reached.status != 0) return;
    const tg_msg_step_reached_t &r = f.msg.step_reached;
    if (r.exec_id == adv_exec_ && r.step < adv_step_) return;  // a late repeat of an old step
    if (r.exec_id != adv_exec_ || r.step != adv_step_) {
        adv_exec_ = r.exec_id;
        adv_step_ = r.step;
        adv_prim_ = r.primitive_id;
        adv_mask_ = 0;
    }
    adv_mask_ = (uint8_t)(adv_mask_ | (1u << (f.header.src - TG_NODE_STRUT0)));
    uint8_t all = 0;
    for (int i = 0; i < nrigs_; ++i) all = (uint8_t)(all | (1u << rigs_[i]->id));
    if (adv_mask_ == all) {
        tg_frame_t a;
        tg_frame_clear(&a, TG_MSG_STEP_ADVANCE);
        a.msg.step_advance.exec_id = adv_exec_;
        a.msg.step_advance.primitive_id = adv_prim_;
        a.msg.step_advance.step = (uint8_t)(adv_step_ + 1);
        send(&a, TG_NODE_ALL_STRUTS);
        adv_mask_ = 0;
        adv_step_ = (uint8_t)(adv_step_ + 1);
    }
}

void BaseSim::run_ms(uint32_t ms)
{
    for (uint32_t t = 0; t < ms; ++t) {
        if (hb_period_ms != 0 && (int32_t)(base_ms - next_hb_ms_) >= 0) {
            heartbeat();
            next_hb_ms_ = base_ms + hb_period_ms;
        }
        for (int i = 0; i < nrigs_; ++i) rigs_[i]->advance_us(1000);
        base_ms++;
        collect();
    }
}

void BaseSim::link_and_arm(uint8_t dst)
{
    run_ms(300);
    tg_frame_t f;
    tg_frame_clear(&f, TG_MSG_ARM);
    send(&f, dst);
    run_ms(20);
}

int BaseSim::count_type(uint8_t type, uint8_t src) const
{
    int c = 0;
    for (int i = 0; i < n_; ++i) {
        if (inbox_[i].header.type == type && (src == 0xFF || inbox_[i].header.src == src)) ++c;
    }
    return c;
}

int BaseSim::last(uint8_t type, uint8_t src) const
{
    for (int i = n_ - 1; i >= 0; --i) {
        if (inbox_[i].header.type == type && (src == 0xFF || inbox_[i].header.src == src)) return i;
    }
    return -1;
}

}  // namespace tg
