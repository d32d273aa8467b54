/* The replay guard (SPEC section 4, decode step 9) and the one-call receiver (steps 1-9). */
#include <string.h>

#include "tg_proto.h"

void tg_replay_init(tg_replay_guard_t *guard) { memset(guard, 0, sizeof(*guard)); }

tg_status_t tg_replay_check(const tg_replay_guard_t *guard, const tg_header_t *header)
{
    uint8_t n;
    if (guard == NULL || header == NULL || header->src >= TG_REPLAY_NODES) {
        return TG_ERR_REPLAY;
    }
    n = header->src;
    if ((guard->seen & (1u << n)) == 0u) {
        return TG_OK;
    }
    if (header->boot_id > guard->boot_id[n]) {
        return TG_OK;
    }
    if (header->boot_id == guard->boot_id[n] && header->counter > guard->counter[n]) {
        return TG_OK;
    }
    return TG_ERR_REPLAY;
}

tg_status_t tg_replay_accept(tg_replay_guard_t *guard, const tg_header_t *header)
{
    tg_status_t st = tg_replay_check(guard, header);
    if (st == TG_OK) {
        guard->boot_id[header->src] = header->boot_id;
        guard->counter[header->src] = header->counter;
        guard->seen = (uint16_t)(guard->seen | (1u << header->src));
    }
    return st;
}

tg_status_t tg_receiver_init(tg_receiver_t *rx, const uint8_t key[TG_KEY_BYTES], uint32_t table_hash)
{
    if (rx == NULL || key == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    memset(rx, 0, sizeof(*rx));
    memcpy(rx->key, key, TG_KEY_BYTES);
    if (tg_key_init(&rx->prepared_key, key) != TG_OK) {
        return TG_ERR_BAD_FIELD;
    }
    rx->table_hash = table_hash;
    tg_replay_init(&rx->guard);
    return TG_OK;
}

tg_status_t tg_receive(tg_receiver_t *rx, const uint8_t *buf, size_t len, tg_frame_t *out)
{
    tg_status_t st;
    if (rx == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    st = tg_decode_frame_prepared(buf, len, &rx->prepared_key, rx->table_hash, out);
    if (st == TG_OK) {
        st = tg_replay_accept(&rx->guard, &out->header);
    }
    if ((unsigned)st < TG_STATUS_COUNT) {
        rx->counts[st]++;
    }
    return st;
}
