#include "ir.h"

/* (mV, mm), voltage rising as the distance falls. */
static const uint16_t curve[][2] = {
    {400, 800}, {450, 700}, {500, 600}, {600, 500}, {750, 400},
    {900, 300}, {1300, 200}, {1650, 150}, {2300, 100},
};
#define CURVE_LEN (sizeof curve / sizeof curve[0])

uint16_t ir_distance_mm(uint16_t mv)
{
    if (mv <= curve[0][0])
        return IR_MAX_MM;
    for (unsigned i = 1; i < CURVE_LEN; i++) {
        if (mv <= curve[i][0]) {
            /* 16-bit: (d0 - d1) (mv - v0) <= 100 x 650 */
            uint16_t v0 = curve[i - 1][0], d0 = curve[i - 1][1];
            uint16_t v1 = curve[i][0], d1 = curve[i][1];
            return (uint16_t)(d0 - (uint16_t)((uint16_t)(d0 - d1) * (uint16_t)(mv - v0)) /
                                       (uint16_t)(v1 - v0));
        }
    }
    return IR_MIN_MM;
}
