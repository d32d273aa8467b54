// main.cpp (Arduino): the sketch entry of the strut firmware (`pio run -e nano33iot`). The board
// (board.h) is one static object: no heap after start-up.
#include "board.h"

namespace {
tg::Board g_board;
}  // namespace

static_assert(sizeof(tg::Strut) < 8192, "the core's state must leave the SAMD21's RAM to the libraries");

void setup() { g_board.setup(); }

void loop() { g_board.loop(); }
