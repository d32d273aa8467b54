// storage.h (POSIX): the configuration record as a file in the state directory
// (<dir>/strut_config.bin, replaced atomically), or in memory when no directory is given.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "hal_storage.h"

namespace tg {

class PosixStorage : public Storage {
public:
    // dir: state directory (created if missing); nullptr or "" keeps the record in memory only.
    explicit PosixStorage(const char *dir);
    const char *path() const { return path_; }
    // Makes every save fail (tests of the STORAGE nack).
    void fail_writes(bool on) { fail_ = on; }

protected:
    bool hook_load(void *buf, size_t len) override;
    bool hook_save(const void *buf, size_t len) override;

private:
    char path_[512] = {};
    unsigned char mem_[kMaxRecord] = {};
    size_t mem_len_ = 0;
    bool fail_ = false;
};

}  // namespace tg
