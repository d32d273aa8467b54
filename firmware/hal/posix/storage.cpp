// storage.cpp (POSIX): see storage.h.
#include "storage.h"

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

namespace tg {

PosixStorage::PosixStorage(const char *dir)
{
    if (dir != nullptr && dir[0] != '\0') {
        mkdir(dir, 0700);  // may exist already
        snprintf(path_, sizeof path_, "%s/strut_config.bin", dir);
    }
}

bool PosixStorage::hook_load(void *buf, size_t len)
{
    if (path_[0] == '\0') {
        if (mem_len_ != len) return false;
        memcpy(buf, mem_, len);
        return true;
    }
    FILE *f = fopen(path_, "rb");
    if (f == nullptr) return false;
    size_t n = fread(buf, 1, len, f);
    int extra = fgetc(f);
    fclose(f);
    return n == len && extra == EOF;
}

bool PosixStorage::hook_save(const void *buf, size_t len)
{
    if (fail_) return false;
    if (path_[0] == '\0') {
        memcpy(mem_, buf, len);
        mem_len_ = len;
        return true;
    }
    char tmp[sizeof path_ + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", path_);
    FILE *f = fopen(tmp, "wb");
    if (f == nullptr) return false;
    bool ok = fwrite(buf, 1, len, f) == len;
    ok = (fclose(f) == 0) && ok;
    return ok && rename(tmp, path_) == 0;
}

}  // namespace tg
