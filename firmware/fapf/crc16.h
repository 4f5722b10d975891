/* CRC-16/CCITT-FALSE: polynomial 0x1021, initial value 0xFFFF, no reflection, no final XOR.
   Check value: crc16(CRC16_INIT, "123456789", 9) == 0x29B1. */
#ifndef FAPF_CRC16_H
#define FAPF_CRC16_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CRC16_INIT 0xFFFF

/* The CRC register `crc` carried on over data: start from CRC16_INIT (frames start from
   CRC16_INIT ^ their connection's nonce, frame.h). */
uint16_t crc16(uint16_t crc, const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif
