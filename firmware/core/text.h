// text.h: small text helpers for the console and log messages: float parse/format, hex, integer
// printing into fixed buffers.
//
// Hand-written rather than strtof / snprintf("%f"): newlib's strtof and printf's %f work in
// double, which pulls double-precision soft-float helpers into the Cortex-M0+ build (the budget
// check forbids them) and several KB of flash.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace tg {

// Parses a decimal float ("-12.5", "3", "0.045", "1e-3"); true when all of s was consumed.
bool parse_float(const char *s, float *out);
// Parses a decimal unsigned integer below 2^32; true when all of s was consumed.
bool parse_uint(const char *s, uint32_t *out);
// Parses exactly 2*n hex digits into out[0..n).
bool parse_hex(const char *s, uint8_t *out, size_t n);

// Bounded string builder: appends never overflow, the result is always NUL-terminated.
class TextBuf {
public:
    TextBuf(char *buf, size_t cap) : buf_(buf), cap_(cap) { clear(); }
    void clear();
    TextBuf &str(const char *s);
    TextBuf &ch(char c);
    TextBuf &u32(uint32_t v);
    TextBuf &i32(int32_t v);
    // Fixed-point with `decimals` digits after the point (0..6), rounded; "nan"/"inf" handled.
    TextBuf &f32(float v, uint8_t decimals);
    const char *c_str() const { return buf_; }
    size_t size() const { return len_; }

private:
    char *buf_;
    size_t cap_;
    size_t len_ = 0;
};

}  // namespace tg
