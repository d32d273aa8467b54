// wiring.cpp: the strut wiring table (see wiring.h for where the numbers come from).
#include "wiring.h"

namespace tg {

namespace {
// TG_WIRING_TABLE_BEGIN (parsed by tests/python/firmware/test_wiring_table.py)
const StrutWiring kWiring[kStruts] = {
    {{2, 4}, {4, 2, 8}, {1, 0}},  // strut 0
    {{1, 3}, {3, 1, 7}, {1, 0}},  // strut 1
    {{0, 5}, {5, 0, 6}, {1, 0}},  // strut 2
};
// TG_WIRING_TABLE_END
}  // namespace

const StrutWiring *wiring_for(uint8_t strut_id)
{
    return strut_id < kStruts ? &kWiring[strut_id] : nullptr;
}

}  // namespace tg
