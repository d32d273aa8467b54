/* Names <-> codes for codec status and message types, from the generated tables. */
#include <string.h>

#include "tg_proto.h"
#include "tg_proto_desc.h"

extern const char *const tg_status_names[TG_STATUS_COUNT];

const char *tg_status_name(tg_status_t status)
{
    unsigned s = (unsigned)status;
    return s < TG_STATUS_COUNT ? tg_status_names[s] : NULL;
}

tg_status_t tg_status_from_name(const char *name, tg_status_t *out)
{
    if (name == NULL || out == NULL) {
        return TG_ERR_BAD_FIELD;
    }
    for (unsigned s = 0; s < TG_STATUS_COUNT; s++) {
        if (tg_status_names[s] != NULL && strcmp(tg_status_names[s], name) == 0) {
            *out = (tg_status_t)s;
            return TG_OK;
        }
    }
    return TG_ERR_BAD_FIELD;
}

const char *tg_msg_type_name(uint8_t type)
{
    const tg_msg_desc_t *d = tg_msg_desc(type);
    return d ? d->name : NULL;
}

tg_status_t tg_msg_type_from_name(const char *name, uint8_t *out)
{
    if (name == NULL || out == NULL) {
        return TG_ERR_UNKNOWN_TYPE;
    }
    for (unsigned i = 0; i < TG_MSG_COUNT; i++) {
        if (strcmp(tg_msg_descs[i].name, name) == 0) {
            *out = tg_msg_descs[i].id;
            return TG_OK;
        }
    }
    return TG_ERR_UNKNOWN_TYPE;
}
