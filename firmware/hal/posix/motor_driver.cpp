// motor_driver.cpp (POSIX): everything is inline in motor_driver.h; this file keeps the backend's
// file names parallel to hal/arduino/ (STYLE.md).
#include "motor_driver.h"
