#include "params.h"

static const float defaults[PARAM_COUNT] = {
#define PARAM(id, name, def, lo, hi) def,
#include "params.def"
#undef PARAM
};
static const float lows[PARAM_COUNT] = {
#define PARAM(id, name, def, lo, hi) lo,
#include "params.def"
#undef PARAM
};
static const float highs[PARAM_COUNT] = {
#define PARAM(id, name, def, lo, hi) hi,
#include "params.def"
#undef PARAM
};

void params_defaults(float values[PARAM_COUNT])
{
    for (int i = 0; i < PARAM_COUNT; i++)
        values[i] = defaults[i];
}

int params_set(float values[PARAM_COUNT], uint8_t index, float value)
{
    if (index >= PARAM_COUNT || !(value >= lows[index] && value <= highs[index]))
        return -1; /* the negated form also rejects NaN */
    values[index] = value;
    return 0;
}

#ifndef __AVR__
static const char *const names[PARAM_COUNT] = {
#define PARAM(id, name, def, lo, hi) name,
#include "params.def"
#undef PARAM
};

const char *params_name(uint8_t index)
{
    return index < PARAM_COUNT ? names[index] : 0;
}

float params_bound(uint8_t index, int which)
{
    const float *table[3] = {defaults, lows, highs};
    return table[which][index];
}
#endif
