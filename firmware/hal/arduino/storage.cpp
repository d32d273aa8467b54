// storage.cpp (Arduino): see storage.h. The record is read straight from flash into the caller's
// buffer and written from one static row image: no 520-byte copy on the stack (FlashStorage's
// FlashStorageClass<T>::read() and write(T) both pass the whole T by value).
#include "storage.h"

#include <string.h>

namespace tg {

namespace {
struct Header {
    uint32_t magic;
    uint32_t len;
};
struct Row {
    Header h;
    uint8_t bytes[Storage::kMaxRecord];
};
constexpr uint32_t kMagic = 0x54475332u;  // "TGS2"
Flash(g_flash, sizeof(Row));
Row g_row;  // the image of the next write
}  // namespace

bool ArduinoStorage::hook_load(void *buf, size_t len)
{
    Header h;
    g_flash.read(_datag_flash, &h, sizeof h);
    if (h.magic != kMagic || h.len != len || len > kMaxRecord) return false;
    g_flash.read(_datag_flash + sizeof h, buf, (uint32_t)len);
    return true;
}

bool ArduinoStorage::hook_save(const void *buf, size_t len)
{
    if (len > kMaxRecord) return false;
    g_row.h.magic = kMagic;
    g_row.h.len = (uint32_t)len;
    memset(g_row.bytes, 0, sizeof g_row.bytes);
    memcpy(g_row.bytes, buf, len);
    g_flash.erase();
    g_flash.write(&g_row);
    // read back: a failed write must not count as saved (the boot counter relies on it)
    Header h;
    g_flash.read(_datag_flash, &h, sizeof h);
    if (h.magic != kMagic || h.len != len) return false;
    // through FlashClass::read (a volatile read): to the compiler the row is a const array of zeros
    const uint8_t *want = static_cast<const uint8_t *>(buf);
    uint8_t chunk[32];
    for (size_t off = 0; off < len; off += sizeof chunk) {
        size_t k = len - off < sizeof chunk ? len - off : sizeof chunk;
        g_flash.read(_datag_flash + sizeof h + off, chunk, (uint32_t)k);
        if (memcmp(chunk, want + off, k) != 0) return false;
    }
    return true;
}

}  // namespace tg
