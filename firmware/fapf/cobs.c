#include "cobs.h"

size_t cobs_encode(const uint8_t *src, size_t len, uint8_t *dst)
{
    size_t code_at = 0; /* where the current block's code byte goes */
    size_t out = 1;
    uint8_t code = 1; /* 1 + number of data bytes in the current block */
    for (size_t i = 0; i < len; i++) {
        if (src[i] != 0) {
            dst[out++] = src[i];
            code++;
        }
        if (src[i] == 0 || code == 0xFF) { /* close the block */
            dst[code_at] = code;
            code_at = out++;
            code = 1;
        }
    }
    dst[code_at] = code;
    return out;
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
