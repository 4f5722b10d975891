#include "frame.h"

#include <string.h>

#include "crc16.h"

/* Where a frame's CRC starts: the connection's key folded into the initial value. */
static uint16_t crc_start(uint8_t type, uint16_t key)
{
    return (uint16_t)(CRC16_INIT ^ (type == FRAME_TYPE_OPEN ? 0 : key));
}

size_t frame_encode(uint8_t version, uint8_t type, uint16_t seq, uint16_t key,
                    const uint8_t *payload, uint8_t len, uint8_t out[FRAME_MAX_WIRE])
{
    uint8_t raw[FRAME_MAX_RAW];
    if (len > FRAME_MAX_PAYLOAD)
        return 0;
    raw[0] = version;
    raw[1] = type;
    raw[2] = (uint8_t)(seq & 0xFF);
    raw[3] = (uint8_t)(seq >> 8);
    raw[4] = len;
    if (len)
        memcpy(raw + FRAME_HEADER_LEN, payload, len);
    uint16_t crc = crc16(crc_start(type, key), raw, FRAME_HEADER_LEN + (size_t)len);
    raw[FRAME_HEADER_LEN + len] = (uint8_t)(crc & 0xFF);
    raw[FRAME_HEADER_LEN + len + 1] = (uint8_t)(crc >> 8);
    size_t n = cobs_encode(raw, FRAME_HEADER_LEN + (size_t)len + FRAME_CRC_LEN, out);
    out[n] = 0;
    return n + 1;
}

void frame_parser_init(frame_parser_t *p)
{
    memset(p, 0, sizeof *p);
}

/* Checks a complete stuffed frame held in p->buf. */
static frame_status_t finish(frame_parser_t *p)
{
    int n = cobs_decode(p->buf, p->n, p->buf, sizeof p->buf);
    p->n = 0;
    if (n < 0) {
        p->count.cobs++;
        return FRAME_ERR_COBS;
    }
    const uint8_t *raw = p->buf;
    if (n < FRAME_HEADER_LEN + FRAME_CRC_LEN || raw[4] != n - FRAME_HEADER_LEN - FRAME_CRC_LEN) {
        p->count.length++;
        return FRAME_ERR_LENGTH;
    }
    uint16_t got = (uint16_t)(raw[n - 2] | (raw[n - 1] << 8));
    if (crc16(crc_start(raw[1], p->key), raw, (size_t)n - FRAME_CRC_LEN) != got) {
        p->count.crc++;
        return FRAME_ERR_CRC;
    }
    p->frame.version = raw[0];
    p->frame.type = raw[1];
    p->frame.seq = (uint16_t)(raw[2] | (raw[3] << 8));
    p->frame.len = raw[4];
    p->frame.payload = raw + FRAME_HEADER_LEN;
    p->count.ok++;
    return FRAME_OK;
}

frame_status_t frame_parser_feed(frame_parser_t *p, uint8_t byte)
{
    if (byte == 0) {
        if (p->dropping) {
            p->dropping = 0;
            return FRAME_NONE;
        }
        return p->n ? finish(p) : FRAME_NONE; /* back-to-back delimiters are idle fill */
    }
    if (p->dropping)
        return FRAME_NONE;
    if (p->n == sizeof p->buf) {
        p->n = 0;
        p->dropping = 1;
        p->count.oversize++;
        return FRAME_ERR_OVERSIZE;
    }
    p->buf[p->n++] = byte;
    return FRAME_NONE;
}
