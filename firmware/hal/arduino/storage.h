// storage.h (Arduino): the configuration record in a flash row of the SAMD21 (cmaglie/FlashStorage's
// FlashClass). Written only on an explicit save and once per boot (the boot counter), far below
// the flash's 10,000-cycle endurance over the strut's life.
//
// The row is part of the image (FlashStorage reserves it as a const array), and an upload
// (bossac --erase, what `pio run -t upload` runs) erases the whole application flash: every
// upload wipes the provisioned configuration. The console's help and save say so; provision
// again after each upload (firmware/README.md).
#pragma once
#include "board_libs.h"
#include "hal_storage.h"

namespace tg {

class ArduinoStorage : public Storage {
protected:
    bool hook_load(void *buf, size_t len) override;
    bool hook_save(const void *buf, size_t len) override;
};

}  // namespace tg
