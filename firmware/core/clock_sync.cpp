// clock_sync.cpp: see clock_sync.h.
#include "clock_sync.h"

namespace tg {

void ClockSync::on_heartbeat(uint32_t base_ms, uint32_t local_ms)
{
    int32_t off = (int32_t)(base_ms - local_ms);
    // A jump of more than 1 s (base restarted, or clock set): start the window afresh.
    if (n_ > 0 && (off - offset_ > 1000 || offset_ - off > 1000)) n_ = 0;
    if (n_ == 0) next_ = 0;
    window_[next_] = off;
    next_ = (uint8_t)((next_ + 1) % kWindow);
    if (n_ < kWindow) ++n_;
    int32_t best = window_[0];
    for (uint8_t i = 1; i < n_; ++i) {
        if (window_[i] - best > 0) best = window_[i];
    }
    offset_ = best;
}

}  // namespace tg
