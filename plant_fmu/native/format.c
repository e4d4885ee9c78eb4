/* format.h: a double as Python's repr writes it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "format.h"

const char *plant_format_double(double x, char buf[32])
{
    for (int digits = 15; digits <= 17; ++digits) {
        snprintf(buf, 32, "%.*g", digits, x);
        if (strtod(buf, NULL) == x || x != x)
            break;
    }
    if (isfinite(x) && !strpbrk(buf, ".e"))
        strcat(buf, ".0");  /* 3601 -> 3601.0, as Python writes a float */
    return buf;
}
