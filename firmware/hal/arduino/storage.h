// storage.h (Arduino): the configuration record in a flash row (cmaglie/FlashStorage). Written
// only on an explicit save and once per boot (the boot counter), far below the flash's
// 10,000-cycle endurance over the strut's life.
#pragma once
#include <Arduino.h>

#include "hal_storage.h"

namespace tg {

class ArduinoStorage : public Storage {
protected:
    bool hook_load(void *buf, size_t len) override;
    bool hook_save(const void *buf, size_t len) override;
};

}  // namespace tg
