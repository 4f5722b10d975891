/* Consistent Overhead Byte Stuffing: removes every 0x00 from a frame so that 0x00 can delimit frames. */
#ifndef FAPF_COBS_H
#define FAPF_COBS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Worst-case encoded size of n input bytes, without the delimiter. */
#define COBS_MAX_ENCODED(n) ((n) + (n) / 254 + 1)

/* Encodes len bytes of src into dst (room for COBS_MAX_ENCODED(len)); returns the encoded length. */
size_t cobs_encode(const uint8_t *src, size_t len, uint8_t *dst);

/* Decodes len bytes (no delimiter) into dst of cap bytes; dst may equal src (in place).
   Returns the decoded length, or -1 when the input is malformed or does not fit. */
int cobs_decode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap);

#ifdef __cplusplus
}
#endif

#endif
