/* Constant tables in flash: on the AVR, const data is copied to RAM at start unless it is placed
   in program memory and read with the lpm instruction (avr/pgmspace.h); on a host, plain arrays. */
#ifndef FAPF_FLASH_H
#define FAPF_FLASH_H

#ifdef __AVR__
#include <avr/pgmspace.h>
#define FLASH PROGMEM
#define flash_word(p) pgm_read_word(p)
#define flash_float(p) pgm_read_float(p)
#else
#define FLASH
#define flash_word(p) (*(p))
#define flash_float(p) (*(p))
#endif

#endif
