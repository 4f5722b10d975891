/* Sharp GP2Y0A21YK infrared ranger: output voltage to distance (reference/paper-notes.md section 9.1).
   Piecewise-linear through points read off the datasheet's typical curve [EXT]; clipped to the
   10-80 cm working range, so 800 mm also means "nothing seen". */
#ifndef FAPF_IR_H
#define FAPF_IR_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define IR_COUNT 5
#define IR_MIN_MM 100
#define IR_MAX_MM 800

uint16_t ir_distance_mm(uint16_t millivolts);

#ifdef __cplusplus
}
#endif

#endif
