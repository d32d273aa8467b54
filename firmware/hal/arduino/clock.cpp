// clock.cpp (Arduino): everything is inline in clock.h; the file keeps the backend's file names
// parallel to hal/posix/ (STYLE.md).
#include "clock.h"
