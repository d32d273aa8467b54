// storage.cpp (POSIX): see storage.h.
#include "storage.h"

#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

namespace tg {

PosixStorage::PosixStorage(const char *dir)
{
    if (dir != nullptr && dir[0] != '\0') {
        mkdir(dir, 0700);  // may exist already: then made private here (the config holds the key)
        chmod(dir, 0700);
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
    // The configuration holds the robot key: the file is created 0600 (never readable by others,
    // whatever the umask), then renamed over the old one (which takes its mode along).
    (void)unlink(tmp);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0600);
    if (fd < 0) return false;
    FILE *f = fdopen(fd, "wb");
    if (f == nullptr) {
        close(fd);
        return false;
    }
    bool ok = fwrite(buf, 1, len, f) == len;
    ok = (fclose(f) == 0) && ok;
    return ok && rename(tmp, path_) == 0;
}

}  // namespace tg
