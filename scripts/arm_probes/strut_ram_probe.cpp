// Budget probe, compiled only by scripts/check_arm_budget.py (never built into firmware): it
// reserves the static RAM the board build really uses for the core (the one tg::Strut instance
// that firmware/hal/arduino/main.cpp defines), so the budget check counts it in .bss.
#include "strut.h"

alignas(tg::Strut) unsigned char tg_arm_ram_probe_strut[sizeof(tg::Strut)];
