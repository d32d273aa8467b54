// hal_storage.h: persistent storage of one configuration record (a flash page on the board, a
// file in the state directory in SIL). The record carries its own version and checksum
// (config.h); the storage only keeps bytes.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace tg {

class Storage {
public:
    static constexpr size_t kMaxRecord = 512;

    // Reads len bytes of the stored record into buf; false when nothing is stored or len is wrong.
    bool load(void *buf, size_t len);
    // Replaces the stored record with buf[0..len); false on a write failure.
    bool save(const void *buf, size_t len);

protected:
    ~Storage() = default;
    virtual bool hook_load(void *buf, size_t len) = 0;
    virtual bool hook_save(const void *buf, size_t len) = 0;
};

}  // namespace tg
