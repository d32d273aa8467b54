// hal_storage.cpp: argument checks of the storage interface (see hal_storage.h).
#include "hal_storage.h"

namespace tg {

bool Storage::load(void *buf, size_t len)
{
    if (buf == nullptr || len == 0 || len > kMaxRecord) return false;
    return hook_load(buf, len);
}

bool Storage::save(const void *buf, size_t len)
{
    if (buf == nullptr || len == 0 || len > kMaxRecord) return false;
    return hook_save(buf, len);
}

}  // namespace tg
