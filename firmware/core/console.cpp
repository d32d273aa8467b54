// console.cpp: see console.h.
#include "console.h"

#include <string.h>

#include "text.h"
#include "tg_proto_gen.h"

namespace tg {

namespace {

constexpr uint8_t kMaxWords = 5;

uint8_t split(char *s, char *words[kMaxWords])
{
    uint8_t n = 0;
    while (*s && n < kMaxWords) {
        while (*s == ' ' || *s == '\t') *s++ = '\0';
        if (!*s) break;
        words[n++] = s;
        while (*s && *s != ' ' && *s != '\t') ++s;
    }
    while (*s == ' ' || *s == '\t') *s++ = '\0';
    if (*s) n = kMaxWords + 1 > 255 ? 255 : (uint8_t)(kMaxWords + 1);  // too many words
    return n;
}

bool eq(const char *a, const char *b)
{
    for (; *a && *b; ++a, ++b) {
        char x = (*a >= 'A' && *a <= 'Z') ? (char)(*a + 32) : *a;
        if (x != *b) return false;
    }
    return *a == '\0' && *b == '\0';
}

bool parse_ip(const char *s, uint8_t out[4])
{
    uint8_t part = 0;
    uint32_t v = 0;
    int digits = 0;
    for (;; ++s) {
        if (*s >= '0' && *s <= '9') {
            v = v * 10u + (uint32_t)(*s - '0');
            if (++digits > 3 || v > 255u) return false;
        } else if ((*s == '.' || *s == '\0') && digits > 0 && part < 4) {
            out[part++] = (uint8_t)v;
            v = 0;
            digits = 0;
            if (*s == '\0') return part == 4;
        } else {
            return false;
        }
    }
}

const char *const kHelp[] = {
    "commands: help | show | id N | ssid NAME | pass PASSWORD | key HEX64 | base A.B.C.D PORT\n",
    "          port N | set PARAM INDEX VALUE | get PARAM INDEX | save\n",
    "note: on the board, uploading an image erases the saved configuration: provision again after it\n",
};

}  // namespace

bool Console::feed(char c)
{
    if (c == '\r') return false;
    if (c == '\n') {
        line_[len_] = '\0';
        bool ready = !overflow_;
        len_ = 0;
        overflow_ = false;
        return ready;
    }
    if (len_ >= kLineMax) {
        overflow_ = true;
        return false;
    }
    line_[len_++] = c;
    return false;
}

Console::Action Console::execute(const char *line_in, Config &c, bool locked, char *reply, size_t cap,
                                 bool *more)
{
    TextBuf out(reply, cap);
    *more = false;
    char buf[kLineMax + 1];
    size_t n = strlen(line_in);
    if (n > kLineMax) n = kLineMax;
    memcpy(buf, line_in, n);
    buf[n] = '\0';
    char *w[kMaxWords] = {};
    uint8_t nw = split(buf, w);
    if (nw == 0) {
        reply[0] = '\0';
        return kNone;
    }
    if (nw > kMaxWords) {
        out.str("error: too many words\n");
        return kNone;
    }
    const char *cmd = w[0];

    if (eq(cmd, "help")) {
        out.str(kHelp[show_row_]);
        show_row_ = (uint8_t)(show_row_ + 1);
        *more = show_row_ < sizeof kHelp / sizeof kHelp[0];
        if (!*more) show_row_ = 0;
        return kNone;
    }
    if (eq(cmd, "show")) {
        // One row per call: identity and network first, then every config_params entry.
        uint8_t row = show_row_++;
        *more = true;
        if (row == 0) {
            out.str("strut_id ");
            if (c.strut_id > 2) out.str("unset"); else out.u32(c.strut_id);
            out.str(" boot ").u32(c.boot_count).str(" key ").str(c.key_set ? "set" : "unset");
            out.str(" ssid '").str(c.wifi_ssid).str("' pass ");
            if (c.wifi_pass[0]) out.str("set (").u32((uint32_t)strlen(c.wifi_pass)).str(" chars)");
            else out.str("unset");
            out.str("\n");
            return kNone;
        }
        if (row == 1) {
            out.str("base ").u32(c.base_ip[0]).ch('.').u32(c.base_ip[1]).ch('.').u32(c.base_ip[2]).ch('.');
            out.u32(c.base_ip[3]).ch(':').u32(c.base_port).str(" port ").u32(c.local_port).str("\n");
            return kNone;
        }
        uint8_t param = (uint8_t)(row - 1);  // config_params codes 1..17
        const char *name = config_param_name(param);
        if (name == nullptr) {
            show_row_ = 0;
            *more = false;
            out.str("ok\n");
            return kNone;
        }
        if (param == TG_PARAM_STRUT_ID) return kNone;  // shown in the first row
        out.str(name);
        for (uint8_t i = 0; i < config_param_count(param); ++i) {
            float v = 0.0f;
            if (config_get(c, param, i, &v)) out.ch(' ').f32(v, 4);
        }
        out.str("\n");
        return kNone;
    }
    if (eq(cmd, "get")) {
        uint8_t param = 0;
        uint32_t idx = 0;
        float v = 0.0f;
        if (nw != 3 || !config_param_from_name(w[1], &param) || !parse_uint(w[2], &idx) || idx > 255u ||
            !config_get(c, param, (uint8_t)idx, &v)) {
            out.str("error: usage: get PARAM INDEX (PARAM from config_params, INDEX in range)\n");
            return kNone;
        }
        out.str("ok ").str(config_param_name(param)).ch(' ').u32(idx).ch(' ').f32(v, 5).str("\n");
        return kNone;
    }
    if (locked && !eq(cmd, "save")) {
        out.str("error: strut is armed; disarm it before changing its configuration\n");
        return kNone;
    }
    if (eq(cmd, "save")) {
        out.str("ok saving\n");
        return kSave;
    }
    if (eq(cmd, "id")) {
        uint32_t id = 0;
        if (nw != 2 || !parse_uint(w[1], &id) || id > 2u) {
            out.str("error: usage: id N with N in 0..2\n");
            return kNone;
        }
        c.strut_id = (uint8_t)id;
        out.str("ok id ").u32(id).str(" (save and restart to take effect)\n");
        return kChanged;
    }
    if (eq(cmd, "ssid") || eq(cmd, "pass")) {
        bool ssid = eq(cmd, "ssid");
        size_t maxlen = ssid ? kSsidMax : kPassMax;
        if (nw != 2 || strlen(w[1]) > maxlen) {
            out.str("error: usage: ").str(ssid ? "ssid NAME" : "pass PASSWORD").str(" (at most ");
            out.u32((uint32_t)maxlen).str(" bytes, no spaces)\n");
            return kNone;
        }
        char *dst = ssid ? c.wifi_ssid : c.wifi_pass;
        memset(dst, 0, maxlen + 1);
        memcpy(dst, w[1], strlen(w[1]));
        if (ssid) out.str("ok ssid '").str(c.wifi_ssid).str("'\n");
        else out.str("ok pass set (").u32((uint32_t)strlen(c.wifi_pass)).str(" chars)\n");
        return kChanged;
    }
    if (eq(cmd, "key")) {
        uint8_t k[kKeyBytes];
        if (nw != 2 || strlen(w[1]) != 2 * kKeyBytes || !parse_hex(w[1], k, kKeyBytes)) {
            out.str("error: usage: key HEX with exactly 64 hex digits (32 bytes)\n");
            memset(k, 0, sizeof k);
            return kNone;
        }
        memcpy(c.key, k, kKeyBytes);
        memset(k, 0, sizeof k);
        c.key_set = 1;
        out.str("ok key set\n");
        return kChanged;
    }
    if (eq(cmd, "base")) {
        uint8_t ip[4];
        uint32_t port = 0;
        if (nw != 3 || !parse_ip(w[1], ip) || !parse_uint(w[2], &port) || port == 0u || port > 65535u) {
            out.str("error: usage: base A.B.C.D PORT\n");
            return kNone;
        }
        memcpy(c.base_ip, ip, 4);
        c.base_port = (uint16_t)port;
        out.str("ok base set\n");
        return kChanged;
    }
    if (eq(cmd, "port")) {
        uint32_t port = 0;
        if (nw != 2 || !parse_uint(w[1], &port) || port == 0u || port > 65535u) {
            out.str("error: usage: port N with N in 1..65535\n");
            return kNone;
        }
        c.local_port = (uint16_t)port;
        out.str("ok port ").u32(port).str("\n");
        return kChanged;
    }
    if (eq(cmd, "set")) {
        uint8_t param = 0;
        uint32_t idx = 0;
        float v = 0.0f;
        if (nw != 4 || !config_param_from_name(w[1], &param) || !parse_uint(w[2], &idx) || idx > 255u ||
            !parse_float(w[3], &v)) {
            out.str("error: usage: set PARAM INDEX VALUE (PARAM from config_params)\n");
            return kNone;
        }
        if (config_set(c, param, (uint8_t)idx, v) != kConfigOk) {
            out.str("error: ").str(config_param_name(param)).ch(' ').u32(idx).ch(' ').f32(v, 4);
            out.str(" rejected (index or value out of range, or limits inconsistent)\n");
            return kNone;
        }
        out.str("ok ").str(config_param_name(param)).ch(' ').u32(idx).ch(' ').f32(v, 5).str("\n");
        return kChanged;
    }
    out.str("error: unknown command '").str(cmd).str("' (try help)\n");
    return kNone;
}

}  // namespace tg
