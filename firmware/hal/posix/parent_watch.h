// parent_watch.h (POSIX): notices that the process which started strut-sil has gone.
//
// A strut-sil whose parent (a test runner, the daemon, the physics twin) dies in any way, kill -9
// included, must not keep running: it would hold its UDP port and drive its motors with nobody
// listening. The watch records the parent's pid at start and reports the parent gone once
// getppid() changes (the kernel re-parents an orphan to init or to a subreaper, never to a pid
// that was our parent). It is polled from the main loop, which wakes at least every 50 ms.
//
// Why not prctl(PR_SET_PDEATHSIG): that signal fires when the *thread* that forked the child
// ends, not the process, so a parent that starts struts from a worker thread would lose them while
// it still runs; it is also Linux-only. The poll costs one system call per loop pass.
#pragma once
#include <sys/types.h>

namespace tg {

class ParentWatch {
public:
    // Watches the current parent (getppid() now).
    ParentWatch();
    pid_t parent() const { return parent_; }
    // True once the parent recorded at start is no longer our parent.
    bool gone() const;

private:
    pid_t parent_;
};

}  // namespace tg
