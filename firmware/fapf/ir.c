#include "ir.h"

/* Segments (mV, mm) to (mV, mm) of the curve, voltage rising as the distance falls, with the
   slope in mm per mV as Q20 rounded up: the product below then exceeds the exact decrement by
   less than 650 / 2^20 < 1 / (mV span), so its floor is that of the exact one, without the
   16-bit division (200 cycles a sensor on the AVR). */
typedef struct {
    uint16_t mv, mm;
    uint32_t slope;
} segment_t;

#define SEGMENT(v0, d0, v1, d1) {v0, d0, (uint32_t)(((d0) - (d1)) * 1048576.0 / ((v1) - (v0))) + 1}
static const segment_t curve[] = {
    SEGMENT(400, 800, 450, 700),   SEGMENT(450, 700, 500, 600),   SEGMENT(500, 600, 600, 500),
    SEGMENT(600, 500, 750, 400),   SEGMENT(750, 400, 900, 300),   SEGMENT(900, 300, 1300, 200),
    SEGMENT(1300, 200, 1650, 150), SEGMENT(1650, 150, 2300, 100),
};
#define CURVE_LEN (sizeof curve / sizeof curve[0])
#define CURVE_END 2300 /* mV at IR_MIN_MM */

uint16_t ir_distance_mm(uint16_t mv)
{
    if (mv <= curve[0].mv)
        return IR_MAX_MM;
    if (mv >= CURVE_END)
        return IR_MIN_MM;
    const segment_t *s = curve;
    while (s + 1 < curve + CURVE_LEN && mv > s[1].mv)
        s++;
    uint16_t high = (uint16_t)(((uint32_t)(mv - s->mv) * s->slope) >> 16); /* a byte move */
    return (uint16_t)(s->mm - (high >> 4));
}
