// FlashStorage.h (fake, host): cmaglie/FlashStorage 1.0.0's FlashClass and its macros. The row is a
// const array of the image, as on the board; reads and writes go to a shadow copy kept by the
// fake (fake::flash), erased to 0xFF, written by AND as NOR flash does.
#pragma once
#include "Arduino.h"

#define PPCAT_NX(A, B) A##B
#define PPCAT(A, B) PPCAT_NX(A, B)
#define Flash(name, size)                                                           \
    __attribute__((__aligned__(256))) static const uint8_t PPCAT(_data, name)[(size + 255) / 256 * 256] = {}; \
    FlashClass name(PPCAT(_data, name), size);

class FlashClass {
public:
    FlashClass(const void *flash_addr = nullptr, uint32_t size = 0);
    void write(const void *data) { write(flash_address_, data, flash_size_); }
    void erase() { erase(flash_address_, flash_size_); }
    void read(void *data) { read(flash_address_, data, flash_size_); }
    void write(const volatile void *flash_ptr, const void *data, uint32_t size);
    void erase(const volatile void *flash_ptr, uint32_t size);
    void read(const volatile void *flash_ptr, void *data, uint32_t size);

private:
    const volatile void *flash_address_;
    uint32_t flash_size_;
};

template <class T>
class FlashStorageClass {
public:
    FlashStorageClass(const void *flash_addr) : flash_(flash_addr, sizeof(T)) {}
    void write(T data)
    {
        flash_.erase();
        flash_.write(&data);
    }
    void read(T *data) { flash_.read(data); }
    T read()
    {
        T data;
        read(&data);
        return data;
    }

private:
    FlashClass flash_;
};
#define FlashStorage(name, T)                                                                  \
    __attribute__((__aligned__(256))) static const uint8_t PPCAT(_data, name)[(sizeof(T) + 255) / 256 * 256] = {}; \
    FlashStorageClass<T> name(PPCAT(_data, name));
