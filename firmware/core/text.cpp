// text.cpp: see text.h (why these are hand-written).
#include "text.h"

namespace tg {

bool parse_uint(const char *s, uint32_t *out)
{
    if (s == nullptr || *s == '\0') return false;
    uint32_t v = 0;
    for (; *s; ++s) {
        if (*s < '0' || *s > '9') return false;
        uint32_t d = (uint32_t)(*s - '0');
        if (v > (0xFFFFFFFFu - d) / 10u) return false;
        v = v * 10u + d;
    }
    *out = v;
    return true;
}

bool parse_float(const char *s, float *out)
{
    if (s == nullptr || *s == '\0') return false;
    bool neg = false;
    if (*s == '+' || *s == '-') neg = (*s++ == '-');
    float v = 0.0f;
    int digits = 0;
    while (*s >= '0' && *s <= '9') {
        v = v * 10.0f + (float)(*s++ - '0');
        ++digits;
    }
    if (*s == '.') {
        ++s;
        float scale = 0.1f;
        while (*s >= '0' && *s <= '9') {
            v += scale * (float)(*s++ - '0');
            scale *= 0.1f;
            ++digits;
        }
    }
    if (digits == 0 || digits > 12) return false;
    if (*s == 'e' || *s == 'E') {
        ++s;
        bool eneg = false;
        if (*s == '+' || *s == '-') eneg = (*s++ == '-');
        int e = 0, ed = 0;
        while (*s >= '0' && *s <= '9' && ed < 3) {
            e = e * 10 + (*s++ - '0');
            ++ed;
        }
        if (ed == 0 || e > 38) return false;
        for (int i = 0; i < e; ++i) v = eneg ? v * 0.1f : v * 10.0f;
    }
    if (*s != '\0') return false;
    *out = neg ? -v : v;
    return true;
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

bool parse_hex(const char *s, uint8_t *out, size_t n)
{
    if (s == nullptr) return false;
    for (size_t i = 0; i < n; ++i) {
        int hi = hex_digit(s[2 * i]);
        if (hi < 0) return false;
        int lo = hex_digit(s[2 * i + 1]);
        if (lo < 0) return false;
        out[i] = (uint8_t)(hi * 16 + lo);
    }
    return s[2 * n] == '\0';
}

void TextBuf::clear()
{
    len_ = 0;
    if (cap_ > 0) buf_[0] = '\0';
}

TextBuf &TextBuf::ch(char c)
{
    if (len_ + 1 < cap_) {
        buf_[len_++] = c;
        buf_[len_] = '\0';
    }
    return *this;
}

TextBuf &TextBuf::str(const char *s)
{
    while (s != nullptr && *s) ch(*s++);
    return *this;
}

TextBuf &TextBuf::u32(uint32_t v)
{
    char tmp[11];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u && n < 10);
    while (n > 0) ch(tmp[--n]);
    return *this;
}

TextBuf &TextBuf::i32(int32_t v)
{
    if (v < 0) {
        ch('-');
        return u32((uint32_t)(-(v + 1)) + 1u);
    }
    return u32((uint32_t)v);
}

TextBuf &TextBuf::f32(float v, uint8_t decimals)
{
    if (!(v == v)) return str("nan");
    if (v > 4.0e9f || v < -4.0e9f) return str(v > 0.0f ? "inf" : "-inf");
    if (decimals > 6) decimals = 6;
    if (v < 0.0f) {
        ch('-');
        v = -v;
    }
    uint32_t scale = 1;
    for (uint8_t i = 0; i < decimals; ++i) scale *= 10u;
    // split first so that large values keep their integer part exact
    uint32_t ip = (uint32_t)v;
    float frac = v - (float)ip;
    uint32_t fp = (uint32_t)(frac * (float)scale + 0.5f);
    if (fp >= scale) {
        ip += 1u;
        fp -= scale;
    }
    u32(ip);
    if (decimals > 0) {
        ch('.');
        for (uint32_t d = scale / 10u; d > 0u; d /= 10u) ch((char)('0' + (fp / d) % 10u));
    }
    return *this;
}

}  // namespace tg
