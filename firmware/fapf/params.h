/* Tunable parameters of the board, indexed as in params.def. */
#ifndef FAPF_PARAMS_H
#define FAPF_PARAMS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
#define PARAM(id, name, def, lo, hi) id,
#include "params.def"
#undef PARAM
    PARAM_COUNT
};

void params_defaults(float values[PARAM_COUNT]);

/* Writes one value; returns 0, or -1 when the index is unknown or the value out of bounds (or NaN). */
int params_set(float values[PARAM_COUNT], uint8_t index, float value);

#ifndef __AVR__
/* Host builds only, for checking the Python copy of the table: name and bounds of one entry. */
const char *params_name(uint8_t index);
float params_bound(uint8_t index, int which); /* 0 default, 1 min, 2 max */
#endif

#ifdef __cplusplus
}
#endif

#endif
