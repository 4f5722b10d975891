/* Frames on the serial link: COBS(header | payload | CRC-16) followed by a 0x00 delimiter.
   Header: version u8, type u8, seq u16, payload length u8; multi-byte fields little-endian.
   The CRC (crc16.h) covers header and payload and is stored little-endian; it starts from
   CRC16_INIT ^ key, the key being the nonce of the connection the frame belongs to (0: none),
   so a frame of another connection fails its check. See ../PROTOCOL.md. */
#ifndef FAPF_FRAME_H
#define FAPF_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "cobs.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FRAME_HEADER_LEN 5
#define FRAME_CRC_LEN 2
#define FRAME_MAX_PAYLOAD 64
#define FRAME_MAX_RAW (FRAME_HEADER_LEN + FRAME_MAX_PAYLOAD + FRAME_CRC_LEN)
#define FRAME_MAX_ENCODED COBS_MAX_ENCODED(FRAME_MAX_RAW) /* bytes between two delimiters */
#define FRAME_MAX_WIRE (FRAME_MAX_ENCODED + 1)            /* with the delimiter */
#define FRAME_TYPE_OPEN 0x01 /* HELLO opens a connection: always key 0, its sender has none yet */

typedef struct {
    uint8_t version;
    uint8_t type;
    uint16_t seq;
    uint8_t len;
    const uint8_t *payload; /* len bytes */
} frame_t;

/* Writes the wire form of a frame of connection `key` (delimiter included) into out; returns its
   length, or 0 when len exceeds FRAME_MAX_PAYLOAD. */
size_t frame_encode(uint8_t version, uint8_t type, uint16_t seq, uint16_t key,
                    const uint8_t *payload, uint8_t len, uint8_t out[FRAME_MAX_WIRE]);

typedef enum {
    FRAME_NONE = 0,     /* byte consumed, no frame completed */
    FRAME_OK,           /* a valid frame is in parser.frame until the next feed */
    FRAME_ERR_OVERSIZE, /* more than FRAME_MAX_ENCODED bytes without a delimiter; rest dropped */
    FRAME_ERR_COBS,     /* malformed stuffing */
    FRAME_ERR_LENGTH,   /* shorter than header + CRC, or length field disagrees (truncation) */
    FRAME_ERR_CRC       /* checksum mismatch: bit errors, or a frame of another connection */
} frame_status_t;

/* Counts per outcome; each wraps at 65536. */
typedef struct {
    uint16_t ok, oversize, cobs, length, crc;
} frame_counters_t;

/* Incremental receiver: one byte per call, constant time per byte, fixed buffer. */
typedef struct {
    uint8_t buf[FRAME_MAX_ENCODED]; /* stuffed bytes, decoded in place at the delimiter */
    uint8_t n;
    uint8_t dropping; /* set after an oversize frame until the next delimiter */
    uint16_t key;     /* the connection frames are checked against; 0 after init */
    frame_counters_t count;
    frame_t frame;
} frame_parser_t;

void frame_parser_init(frame_parser_t *p);
frame_status_t frame_parser_feed(frame_parser_t *p, uint8_t byte);

#ifdef __cplusplus
}
#endif

#endif
