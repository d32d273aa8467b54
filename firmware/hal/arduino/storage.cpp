// storage.cpp (Arduino): see storage.h.
#include "storage.h"

#include <FlashStorage.h>
#include <string.h>

namespace tg {

namespace {
struct Row {
    uint32_t magic;
    uint16_t len;
    uint8_t bytes[Storage::kMaxRecord];
};
constexpr uint32_t kMagic = 0x54475331u;  // "TGS1"
FlashStorage(g_row, Row);
}  // namespace

bool ArduinoStorage::hook_load(void *buf, size_t len)
{
    Row r = g_row.read();
    if (r.magic != kMagic || r.len != len) return false;
    memcpy(buf, r.bytes, len);
    return true;
}

bool ArduinoStorage::hook_save(const void *buf, size_t len)
{
    static Row r;  // static: the row is larger than we want on the stack
    r.magic = kMagic;
    r.len = (uint16_t)len;
    memset(r.bytes, 0, sizeof r.bytes);
    memcpy(r.bytes, buf, len);
    g_row.write(r);
    return true;
}

}  // namespace tg
