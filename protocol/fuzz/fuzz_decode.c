/*
 * libFuzzer harness of the C codec's decoder and replay guard (protocol/c), built with
 * clang -fsanitize=fuzzer,address,undefined (protocol/c/fuzz.cmake). It checks the decoder
 * invariants of protocol/c/README.md ("Security model"):
 *
 *   I1  never reads outside the datagram: every datagram sits in its own exact-size heap block,
 *       so AddressSanitizer stops any read past its length; never writes outside *out (a frame
 *       on the stack, also watched by ASan)
 *   I2  a frame is accepted only with a correct MAC: for every TG_OK the harness re-checks the
 *       framing and the MAC itself (one-shot BLAKE2s over table_hash || header || payload, a
 *       different path from the decoder's streaming one) and compares it with the frame's
 *   I3  encode(decode(x)) == x, byte for byte, for every accepted x
 *   I4  the replay guard accepts a frame only if its (boot_id, counter) is newer than the last
 *       accepted from that node (checked against a model kept here), and a frame that fails any
 *       step changes no state
 *   I5  every status is one of the table's codes, and the receiver counts each outcome once
 *
 * Input: byte 0 is a mode (bit 0: re-sign each datagram with the correct MAC before decoding, so
 * the fuzzer also reaches steps 7-9 it could never reach by forging MACs), then up to 8 datagrams,
 * each a little-endian u16 length (taken modulo 512) and that many bytes, all fed to one receiver.
 * protocol/fuzz/make_seeds.py writes the seed corpus from the golden vectors in this format.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tg_blake2s.h"
#include "tg_proto.h"

#define MAX_DATAGRAMS 8

static const uint8_t key[TG_KEY_BYTES] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

#define CHECK(cond)              \
    do {                         \
        if (!(cond)) {           \
            __builtin_trap();    \
        }                        \
    } while (0)

/* MAC of a datagram computed here, in one shot over a copied buffer (I2). */
static void harness_mac(const uint8_t *buf, size_t body_len, uint8_t mac[TG_MAC_BYTES])
{
    uint8_t msg[4 + TG_MAX_FRAME_BYTES];
    uint32_t th = TG_TABLE_HASH;
    msg[0] = (uint8_t)th;
    msg[1] = (uint8_t)(th >> 8);
    msg[2] = (uint8_t)(th >> 16);
    msg[3] = (uint8_t)(th >> 24);
    memcpy(msg + 4, buf, body_len);
    CHECK(tg_blake2s(mac, TG_MAC_BYTES, key, TG_KEY_BYTES, msg, 4 + body_len) == TG_OK);
}

/* The replay model: newest accepted (boot_id, counter) per node, all 256 possible src values. */
typedef struct {
    int seen[256];
    uint32_t boot_id[256];
    uint32_t counter[256];
} model_t;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static tg_receiver_t rx;
    static model_t model;
    size_t pos = 1, n_datagrams = 0;
    uint8_t mode;
    uint32_t total = 0;
    if (size < 1u) {
        return 0;
    }
    mode = data[0];
    CHECK(tg_receiver_init(&rx, key, TG_TABLE_HASH) == TG_OK);
    memset(&model, 0, sizeof model);
    while (pos + 2u <= size && n_datagrams < MAX_DATAGRAMS) {
        size_t len = (size_t)(data[pos] | (data[pos + 1] << 8)) % 512u;
        uint8_t *buf;
        tg_frame_t direct, via_rx;
        tg_replay_guard_t before;
        tg_status_t st_dec, st_rx;
        pos += 2u;
        if (len > size - pos) {
            len = size - pos;
        }
        buf = (uint8_t *)malloc(len ? len : 1u); /* exact size: ASan sees any over-read (I1) */
        CHECK(buf != NULL);
        memcpy(buf, data + pos, len);
        pos += len;
        n_datagrams++;
        if ((mode & 1u) && len >= TG_MIN_FRAME_BYTES && len <= TG_MAX_FRAME_BYTES) {
            harness_mac(buf, len - TG_MAC_BYTES, buf + len - TG_MAC_BYTES);
        }

        st_dec = tg_decode_frame(buf, len, key, TG_TABLE_HASH, &direct);
        CHECK((unsigned)st_dec < TG_STATUS_COUNT && st_dec != TG_ERR_REPLAY && st_dec != TG_ERR_BUFFER_TOO_SMALL);
        if (st_dec == TG_OK) {
            /* I2: framing and MAC re-checked independently */
            uint8_t mac[TG_MAC_BYTES], out[TG_MAX_FRAME_BYTES];
            size_t out_len = 0;
            CHECK(len >= TG_MIN_FRAME_BYTES && len == TG_MIN_FRAME_BYTES + buf[13]);
            CHECK(buf[0] == (TG_MAGIC & 0xFFu) && buf[1] == (TG_MAGIC >> 8) && buf[2] == TG_PROTOCOL_VERSION);
            CHECK(buf[6] == (TG_TABLE_TAG & 0xFFu) && buf[7] == (TG_TABLE_TAG >> 8));
            harness_mac(buf, len - TG_MAC_BYTES, mac);
            CHECK(memcmp(mac, buf + len - TG_MAC_BYTES, TG_MAC_BYTES) == 0);
            CHECK(tg_msg_type_name(direct.header.type) != NULL);
            CHECK((direct.header.flags & ~TG_FLAGS_KNOWN) == 0u);
            /* I3: encode(decode(x)) == x */
            CHECK(tg_encode_frame(&direct, key, TG_TABLE_HASH, out, sizeof out, &out_len) == TG_OK);
            CHECK(out_len == len && memcmp(out, buf, len) == 0);
        }

        before = rx.guard;
        st_rx = tg_receive(&rx, buf, len, &via_rx);
        total++;
        if (st_dec != TG_OK) {
            CHECK(st_rx == st_dec); /* I4: a failed frame changes nothing */
            CHECK(memcmp(&before, &rx.guard, sizeof before) == 0);
        } else {
            uint8_t s = direct.header.src;
            int newer = !model.seen[s] || direct.header.boot_id > model.boot_id[s] ||
                        (direct.header.boot_id == model.boot_id[s] && direct.header.counter > model.counter[s]);
            if (s >= TG_REPLAY_NODES) {
                newer = 0; /* the C guard keeps nodes 0..15 only; others are never accepted */
            }
            CHECK(st_rx == (newer ? TG_OK : TG_ERR_REPLAY));
            if (newer) {
                model.seen[s] = 1;
                model.boot_id[s] = direct.header.boot_id;
                model.counter[s] = direct.header.counter;
            } else {
                CHECK(memcmp(&before, &rx.guard, sizeof before) == 0);
            }
        }
        free(buf);
    }
    /* I5: every outcome counted exactly once */
    {
        uint32_t sum = 0;
        for (unsigned i = 0; i < TG_STATUS_COUNT; i++) {
            sum += rx.counts[i];
        }
        CHECK(sum == total);
    }
    return 0;
}
