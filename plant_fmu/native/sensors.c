/* The depth and pitch sensors, statement for statement as plant_fmu/sensors.py. */
#include "plant.h"
#include "splitmix.h"

double plant_sensor_measure(double true_value, double std, double bias, long seed, int channel,
                            unsigned long long index)
{
    if (std == 0.0 && bias == 0.0)
        return true_value;
    const uint64_t key = plant_splitmix_word_at((uint64_t)seed, (uint64_t)channel);
    return true_value + (bias + std * plant_splitmix_normal_at(key, (uint64_t)index));
}
