/*
 * tg_frame_json.h: FRAME_JSON (protocol/SPEC.md shared contract; the same form the Python codec
 * reads and writes) <-> tg_frame_t, driven by the codec's descriptor tables. Host only.
 */
#ifndef TG_FRAME_JSON_H
#define TG_FRAME_JSON_H

#include <stddef.h>
#include <stdio.h>

#include "tg_json.h"
#include "tg_proto.h"

/* Fills *out from the FRAME_JSON object at node root. TG_OK, or TG_ERR_UNKNOWN_TYPE (no message
 * of that name) / TG_ERR_BAD_FIELD (wrong kind, out of range, missing or unknown key), with
 * err holding plain words that name the key at fault. Header keys other than type default to 0. */
tg_status_t tg_frame_from_json(const tj_doc_t *doc, int root, tg_frame_t *out, char *err, size_t err_len);

/* Writes *frame as FRAME_JSON on one line (header keys in contract order, message fields in table
 * order, f32 as "%.9g", bytes as lowercase hex), followed by a newline. */
void tg_frame_to_json(FILE *out, const tg_frame_t *frame);

#endif /* TG_FRAME_JSON_H */
