/* Numbers in the plant's messages written as the Python plant writes them (its sentences are the same). */
#ifndef PLANT_FORMAT_H
#define PLANT_FORMAT_H

/* Python-repr-like text of a double: the shortest of %.15g, %.16g, %.17g that reads back as the same
 * number, with ".0" when it would look like an integer. */
const char *plant_format_double(double x, char buf[32]);

#endif
