/* Host-build helpers for the Python tests (ctypes): the size of the state structs and
   read access to the fields a test checks, so Python never mirrors a C struct layout. */
#include <string.h>

#include "board.h"

size_t host_parser_size(void) { return sizeof(frame_parser_t); }

/* Check frames against the connection of this key (frame.h). */
void host_parser_set_key(frame_parser_t *p, uint16_t key) { p->key = key; }

/* ok, oversize, cobs, length, crc */
void host_parser_counts(const frame_parser_t *p, uint16_t out[5])
{
    const frame_counters_t *c = &p->count;
    uint16_t v[5] = {c->ok, c->oversize, c->cobs, c->length, c->crc};
    memcpy(out, v, sizeof v);
}

/* The last valid frame: version, type, seq (two bytes, little-endian), len, then the payload. */
void host_parser_frame(const frame_parser_t *p, uint8_t out[5 + FRAME_MAX_PAYLOAD])
{
    const frame_t *f = &p->frame;
    out[0] = f->version;
    out[1] = f->type;
    out[2] = (uint8_t)f->seq;
    out[3] = (uint8_t)(f->seq >> 8);
    out[4] = f->len;
    memcpy(out + 5, f->payload, f->len);
}

size_t host_board_size(void) { return sizeof(board_t); }

/* pwm right, pwm left, mode, flags */
void host_board_outputs(const board_t *b, int16_t out[4])
{
    int16_t v[4] = {b->pwm_right, b->pwm_left, b->mode, b->flags};
    memcpy(out, v, sizeof v);
}

size_t host_flc_size(void) { return sizeof(flc_t); }
size_t host_apf_config_size(void) { return sizeof(apf_config_t); }
size_t host_fapf_size(void) { return sizeof(fapf_t); }
size_t host_fuzzy_ctl_size(void) { return sizeof(fuzzy_ctl_t); }

/* The reference of the last on-board step: v, theta, risk. */
void host_board_reference(const board_t *b, float out[3])
{
    const fapf_out_t *r = &b->nav.ref;
    float v[3] = {r->v, r->theta, r->risk};
    memcpy(out, v, sizeof v);
}
