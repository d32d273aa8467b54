// strain_sensor.cpp (POSIX): everything is inline in strain_sensor.h; this file keeps the
// backend's file names parallel to hal/arduino/ (STYLE.md).
#include "strain_sensor.h"
