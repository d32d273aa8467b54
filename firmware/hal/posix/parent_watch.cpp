// parent_watch.cpp (POSIX): see parent_watch.h.
#include "parent_watch.h"

#include <unistd.h>

namespace tg {

ParentWatch::ParentWatch() : parent_(getppid()) {}

bool ParentWatch::gone() const { return getppid() != parent_; }

}  // namespace tg
