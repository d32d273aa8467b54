// Compiles every public header of the codec as C++ with the host warnings (-Wshadow included):
// the firmware core is C++ and includes them. Built as an object library; it has no code.
#include "tg_blake2s.h"
#include "tg_proto.h"
#include "tg_proto_desc.h"
#include "tg_proto_gen.h"

static_assert(sizeof(tg_frame_t) > 0, "tg_proto.h usable from C++");
