#include "cobs.h"

size_t cobs_encode(const uint8_t *src, size_t len, uint8_t *dst)
{
    const uint8_t *end = src + len;
    uint8_t *code_at = dst; /* where the current block's code byte goes */
    uint8_t *out = dst + 1;
    uint8_t code = 1; /* 1 + number of data bytes in the current block */
    while (src != end) {
        uint8_t byte = *src++;
        if (byte != 0) {
            *out++ = byte;
            if (++code != 0xFF)
                continue;
        }
        *code_at = code; /* a zero, or a full block: close it */
        code_at = out++;
        code = 1;
    }
    *code_at = code;
    return (size_t)(out - dst);
}

int cobs_decode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap)
{
    size_t in = 0, out = 0;
    while (in < len) {
        uint8_t code = src[in++];
        if (code == 0 || in + code - 1 > len)
            return -1; /* a zero inside a frame, or a block running past the end */
        for (uint8_t k = 1; k < code; k++) {
            if (src[in] == 0 || out >= cap)
                return -1;
            dst[out++] = src[in++];
        }
        if (code != 0xFF && in < len) { /* a short block stands for a zero, except at the end */
            if (out >= cap)
                return -1;
            dst[out++] = 0;
        }
    }
    return (int)out;
}
