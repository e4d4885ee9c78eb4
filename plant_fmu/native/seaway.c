/* The sea, statement for statement as plant_fmu/seaway.py and plant_fmu/wave_forces.py (seaway.h).
 *
 * Same operations in the same order: the sums over the stations left to right from their first term
 * (sequential_sum), those over the components in seaway.LANES interleaved lanes (seaway.lane_sums),
 * products and sums one rounding each (-ffp-contract=off), the flow's exponentials and cos/sin by the
 * same IEEE arithmetic as seaway.exp_of / cos_sin (no libm: the loops over the components vectorise), the
 * spectrum by exp and pow (Python's math.exp and **). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "format.h"
#include "generated/plant_generated.h"
#include "seaway.h"
#include "splitmix.h"

struct PlantSea {
    double amplitude[PLANT_SEA_COMPONENTS];   /* m */
    double omega[PLANT_SEA_COMPONENTS];       /* rad/s */
    double wavenumber[PLANT_SEA_COMPONENTS];  /* rad/m */
    double phase[PLANT_SEA_COMPONENTS];       /* rad */
    double weight[3][PLANT_SEA_COMPONENTS];   /* A w, A w^2, A w k */
    double chi, cos_chi, sin_chi;             /* direction of travel, clockwise from north */
    double highest;                           /* m: sum of A, no surface the sum makes is higher */
    double cutoff, cutoff_exponent;           /* sea_cutoff (0: every component), -ln(sea_cutoff) */
    const PlantHull *hull;
    double *flow_re, *flow_im;    /* components: the complex flow factor of the station being summed */
    double *phase_re, *phase_im;  /* components: its e^(i theta) (the elevation) */
    /* rows of one evaluation (stations evaluated directly, spacings): the arguments' real parts, then
       e^(x) (cos y, sin y) in row_arg (re) and row_exp (im); cos y, sin y (the phases) */
    double *row_arg, *row_exp, *row_cos, *row_sin;   /* (hull->n + hull->n_gaps) x components */
    int *gap_row;             /* hull->n_gaps: the row of each spacing in this evaluation, -1: none yet */
    int *direct, *row_of;     /* hull->n, by visiting step: evaluated directly?, its row */
    /* per station: the sums over the components, the body-axis flow and the submerged fraction */
    double *scratch;          /* 9 x hull->n */
};

#define LANES 4   /* seaway.LANES */
/* the loops over the rows' components run CHUNK at a time (a fixed inner count: GCC -O2 vectorises only loops
   whose count it knows to be a multiple of the vector's); with sea_cutoff the rows are made for the kept
   components rounded up to CHUNK (their sums take only the kept ones) */
#define CHUNK (2 * LANES)
#if PLANT_SEA_COMPONENTS % CHUNK != 0
#error "the lanes' sums take the components LANES at a time, the rows CHUNK at a time"
#endif

/* seaway.py's constants of exp_of and cos_sin (fdlibm's kernels) */
static const double ROUND = 6755399441055744.0, INV_LN2 = 1.44269504088896338700e+00;
static const double LN2_HI = 6.93147180369123816490e-01, LN2_LO = 1.90821492927058770002e-10;
static const double EXP_P[5] = {1.66666666666666019037e-01, -2.77777777770155933842e-03,
                                6.61375632143793436117e-05, -1.65339022054652515390e-06,
                                4.13813679705723846039e-08};
static const double EXP_LOWEST = -708.0, TWO_OVER_PI = 6.36619772367581382433e-01;
static const double PIO2[3] = {1.57079632673412561417e+00, 6.07710050630396597660e-11,
                               2.02226624879595063154e-21};
static const double SIN_S[6] = {-1.66666666666666324348e-01, 8.33333333332248946124e-03,
                                -1.98412698298579493134e-04, 2.75573137070700676789e-06,
                                -2.50507602534068634195e-08, 1.58969099521155010221e-10};
static const double COS_C[6] = {4.16666666666666019037e-02, -1.38888888888741095749e-03,
                                2.48015872894767294178e-05, -2.75573143513906633035e-07,
                                2.08757232129817482790e-09, -1.13596475577881948265e-11};
static const double ANGLE_LIMIT = 1.0e6;

/* The loops over the components, compiled twice where GCC can choose at load time (an ifunc): for AVX2
 * and for the baseline. Elementwise IEEE operations and the same order of every sum: the same bits either
 * way (AVX2 without FMA; -ffp-contract=off), only twice as many lanes per instruction. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define COMPONENT_LOOPS __attribute__((target_clones("avx2", "default")))
#else
#define COMPONENT_LOOPS
#endif

/* seaway.exp_of of one x in [EXP_LOWEST, 0] (inlined into the loops over the components, which vectorise) */
static inline double exp_kernel(double x)
{
    union { double d; uint64_t u; } round_bits = {ROUND}, kr, two_k;
    kr.d = x * INV_LN2 + ROUND;
    const double k = kr.d - ROUND;
    const double hi = x - k * LN2_HI, lo = k * LN2_LO;
    const double r = hi - lo, t = r * r;
    const double c = r - t * (EXP_P[0] + t * (EXP_P[1] + t * (EXP_P[2] + t * (EXP_P[3] + t * EXP_P[4]))));
    const double e = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    /* times 2^k, k from the low bits of kr (ROUND's exponent leaves k there in two's complement) */
    two_k.u = (kr.u - round_bits.u + 1023u) << 52;
    return e * two_k.d;
}

/* seaway.cos_sin of one y, |y| <= ANGLE_LIMIT */
static inline void cos_sin_kernel(double y, double *co, double *si)
{
    const double n = (y * TWO_OVER_PI + ROUND) - ROUND;
    const double r = ((y - n * PIO2[0]) - n * PIO2[1]) - n * PIO2[2];
    const double z = r * r;
    const double s = r + (z * r) * (SIN_S[0] + z * (SIN_S[1] + z * (SIN_S[2] + z * (SIN_S[3] + z * (SIN_S[4]
                                                                                              + z * SIN_S[5])))));
    const double c = 1.0 - (0.5 * z - z * (z * (COS_C[0] + z * (COS_C[1] + z * (COS_C[2] + z * (COS_C[3] + z * (
        COS_C[4] + z * COS_C[5])))))));
    /* the quadrant q = n mod 4 (0..3, exact), and y's cos, sin from r's: (a, b) = (cos, sin)(q pi / 2) */
    const double q = n - 4.0 * (((n - 1.5) * 0.25 + ROUND) - ROUND);
    const double a = fabs(q - 2.0) - 1.0, b = 1.0 - fabs(q - 1.0);
    *co = a * c - b * s;
    *si = a * s + b * c;
}

/* does any |y[j]| exceed ANGLE_LIMIT (left to math.cos, math.sin as the Python)? */
COMPONENT_LOOPS static int any_big_angle(const double *restrict y, int n)
{
    int big = 0;
    for (int c = 0; c < n; c += CHUNK)
        for (int j = c; j < c + CHUNK; ++j)
            big |= fabs(y[j]) > ANGLE_LIMIT;
    return big;
}

/* seaway.cos_sin on one row of components: y[j], si[j] = cos(y[j]), sin(y[j]) */
COMPONENT_LOOPS static void cos_sin_row(double *restrict y, double *restrict si, int n)
{
    double angle[PLANT_SEA_COMPONENTS];
    int j;
    const int big = any_big_angle(y, n);
    if (big)
        memcpy(angle, y, sizeof(double) * (size_t)n);
    for (int c = 0; c < n; c += CHUNK)
        for (j = c; j < c + CHUNK; ++j)
            cos_sin_kernel(y[j], y + j, si + j);
    if (big)   /* math.cos / math.sin, as the Python */
        for (j = 0; j < n; ++j)
            if (fabs(angle[j]) > ANGLE_LIMIT) {
                y[j] = cos(angle[j]);
                si[j] = sin(angle[j]);
            }
}

/* One row of factors e^(x) (cos y + i sin y) in one pass: x in re, y in co on entry; on return
 * re + i im the factor and co + i si = cos y + i sin y (seaway.exp_of, cos_sin, then the products) */
COMPONENT_LOOPS static void factor_row(double *restrict re, double *restrict im, double *restrict co,
                                       double *restrict si, int n)
{
    int j;
    for (int c = 0; c < n; c += CHUNK)   /* a loop of its own: both loops vectorise */
        for (j = c; j < c + CHUNK; ++j)
            re[j] = re[j] < EXP_LOWEST ? EXP_LOWEST : re[j];
    if (any_big_angle(co, n)) {   /* rare (about 4 days of wave time): the row's phases first, by cos_sin_row */
        cos_sin_row(co, si, n);
        for (j = 0; j < n; ++j) {
            const double e = exp_kernel(re[j]);
            re[j] = e * co[j];
            im[j] = e * si[j];
        }
        return;
    }
    for (int chunk = 0; chunk < n; chunk += CHUNK)
        for (j = chunk; j < chunk + CHUNK; ++j) {
            double c, s;
            const double e = exp_kernel(re[j]);
            cos_sin_kernel(co[j], &c, &s);
            co[j] = c;
            si[j] = s;
            re[j] = e * c;
            im[j] = e * s;
        }
}

/* the arguments of a station's direct row: x = -k dd (dd its depth, 0 above the surface), y = w t - k s + eps */
COMPONENT_LOOPS static void direct_arguments(const PlantSea *sea, double t, double s, double dd, double *restrict x,
                                             double *restrict y, int n)
{
    for (int c = 0; c < n; c += CHUNK)
        for (int j = c; j < c + CHUNK; ++j) {
            x[j] = -sea->wavenumber[j] * dd;
            y[j] = sea->omega[j] * t - sea->wavenumber[j] * s + sea->phase[j];
        }
}

/* the arguments of a spacing's row (the ratio from station to station): x = k (g st), y = -(k (g along)) */
COMPONENT_LOOPS static void gap_arguments(const double *restrict k, double gs, double ga, double *restrict x,
                                          double *restrict y, int n)
{
    for (int c = 0; c < n; c += CHUNK)
        for (int j = c; j < c + CHUNK; ++j) {
            x[j] = k[j] * gs;
            y[j] = -(k[j] * ga);
        }
}

/* seaway.lane_sums of one row: the lanes left to right, then lane 0 + lane 1 + ... */
static double lane_sum(const double *restrict v)
{
    double lane[LANES];
    int j, l;
    for (l = 0; l < LANES; ++l)
        lane[l] = v[l];
    for (j = LANES; j < PLANT_SEA_COMPONENTS; j += LANES)
        for (l = 0; l < LANES; ++l)
            lane[l] += v[j + l];
    double total = lane[0];
    for (l = 1; l < LANES; ++l)
        total += lane[l];
    return total;
}

/* seaway.spectral_density */
static double spectral_density(double w, double hs, double tp, int jonswap, double gamma)
{
    const double wp = 2.0 * PLANT_PI / tp;
    const double q = wp / w;
    const double q4 = (q * q) * (q * q);
    double s = 5.0 / 16.0 * hs * hs * q4 / w * exp(-1.25 * q4);
    if (jonswap) {
        const double sigma = w <= wp ? PLANT_JONSWAP_SIGMA_LOW : PLANT_JONSWAP_SIGMA_HIGH;
        const double d = w - wp;
        s = s * pow(gamma, exp(-(d * d) / (2.0 * sigma * sigma * wp * wp)));
    }
    return s;
}

/* seaway.sea_spec's checks and choice; 1 with the message if refused, *hs = 0 for a calm */
static int choose_sea(const PlantParams *p, double *hs, double *tp, int *jonswap, char *msg, size_t msg_size)
{
    char a[32], b[32];
    static const double table[][2] = PLANT_SEA_STATES;   /* code 2.. : H_1/3 (m), T_p (s) */
    if (strcmp(p->spectrum, "pierson-moskowitz") == 0)
        *jonswap = 0;
    else if (strcmp(p->spectrum, "jonswap") == 0)
        *jonswap = 1;
    else {
        snprintf(msg, msg_size, "spectrum '%s' unknown: use one of pierson-moskowitz, jonswap", p->spectrum);
        return 1;
    }
    *hs = 0.0;
    if (p->significant_wave_height > 0.0) {
        if (!(isfinite(p->significant_wave_height) && isfinite(p->peak_period) && p->peak_period > 0.0)) {
            snprintf(msg, msg_size, "significant_wave_height = %s m needs a finite positive peak_period (got %s s)",
                     plant_format_double(p->significant_wave_height, a), plant_format_double(p->peak_period, b));
            return 1;
        }
        *hs = p->significant_wave_height;
        *tp = p->peak_period;
    } else if (p->sea_state == 0) {
        return 0;
    } else if (p->sea_state >= PLANT_SEA_STATE_FIRST && p->sea_state <= PLANT_SEA_STATE_LAST) {
        *hs = table[p->sea_state - PLANT_SEA_STATE_FIRST][0];
        *tp = table[p->sea_state - PLANT_SEA_STATE_FIRST][1];
    } else {
        snprintf(msg, msg_size, "sea_state = %d: the table (Bales 1983) has codes 0 and %d-%d; for others give "
                 "significant_wave_height and peak_period", p->sea_state, PLANT_SEA_STATE_FIRST, PLANT_SEA_STATE_LAST);
        return 1;
    }
    if (*jonswap && !(1.0 <= p->jonswap_gamma && p->jonswap_gamma <= 10.0)) {
        snprintf(msg, msg_size, "jonswap_gamma = %s must lie in [1, 10] (3.3 is typical)",
                 plant_format_double(p->jonswap_gamma, a));
        return 1;
    }
    if (!isfinite(p->wave_direction)) {
        snprintf(msg, msg_size, "wave_direction = %s rad must be finite", plant_format_double(p->wave_direction, a));
        return 1;
    }
    return 0;
}

int plant_sea_create(const PlantParams *params, const char *vehicle_name, const PlantHull *hull, double g,
                     PlantSea **out, char *msg, size_t msg_size)
{
    double hs, tp, a2[PLANT_SEA_COMPONENTS];
    int jonswap, j;
    const int n = PLANT_SEA_COMPONENTS;
    *out = NULL;
    if (choose_sea(params, &hs, &tp, &jonswap, msg, msg_size))
        return 1;
    if (hs == 0.0)
        return 0;   /* calm: no sea object at all */
    if (hull == NULL) {
        snprintf(msg, msg_size, "vehicle '%s' has no [cross_flow] stations: the sea needs them", vehicle_name);
        return 1;
    }
    PlantSea *sea = calloc(1, sizeof *sea);
    if (sea) {
        sea->flow_re = malloc(sizeof(double) * (size_t)n);
        sea->flow_im = malloc(sizeof(double) * (size_t)n);
        sea->phase_re = malloc(sizeof(double) * (size_t)n);
        sea->phase_im = malloc(sizeof(double) * (size_t)n);
        const size_t rows = (size_t)(hull->n + hull->n_gaps) * (size_t)n;
        sea->row_arg = malloc(sizeof(double) * rows);
        sea->row_exp = malloc(sizeof(double) * rows);
        sea->row_cos = malloc(sizeof(double) * rows);
        sea->row_sin = malloc(sizeof(double) * rows);
        sea->gap_row = malloc(sizeof(int) * (size_t)(hull->n_gaps ? hull->n_gaps : 1));
        sea->direct = malloc(sizeof(int) * (size_t)hull->n);
        sea->row_of = malloc(sizeof(int) * (size_t)hull->n);
        sea->scratch = malloc(sizeof(double) * 10 * (size_t)hull->n);
    }
    if (!sea || !sea->flow_re || !sea->flow_im || !sea->phase_re || !sea->phase_im || !sea->row_arg || !sea->row_exp
        || !sea->row_cos || !sea->row_sin || !sea->gap_row || !sea->direct || !sea->row_of || !sea->scratch) {
        plant_sea_free(sea);
        snprintf(msg, msg_size, "plant_create: out of memory for the sea");
        return 1;
    }
    sea->hull = hull;
    /* Seaway.from_spec */
    const double wp = 2.0 * PLANT_PI / tp;
    const uint64_t seed = (uint64_t)params->wave_seed;
    const double span = (PLANT_SEA_W_HIGH - PLANT_SEA_W_LOW) / n;
    for (j = 0; j < n; ++j) {
        const double low = wp * (PLANT_SEA_W_LOW + j * span);
        const double dw = wp * (PLANT_SEA_W_LOW + (j + 1) * span) - low;
        const double wj = low + plant_splitmix_uniform_at(seed, (uint64_t)j) * dw;
        sea->omega[j] = wj;
        a2[j] = 2.0 * spectral_density(wj, hs, tp, jonswap, params->jonswap_gamma) * dw;
    }
    double total = a2[0];
    for (j = 1; j < n; ++j)
        total += a2[j];
    const double scale = (pow(hs, 2.0) / 16.0) / (0.5 * total);
    for (j = 0; j < n; ++j) {
        sea->amplitude[j] = sqrt(a2[j] * scale);
        sea->wavenumber[j] = sea->omega[j] * sea->omega[j] / g;
        sea->phase[j] = 2.0 * PLANT_PI * plant_splitmix_uniform_at(seed, (uint64_t)(n + j));
        const double aw = sea->amplitude[j] * sea->omega[j];
        sea->weight[0][j] = aw;
        sea->weight[1][j] = aw * sea->omega[j];
        sea->weight[2][j] = aw * sea->wavenumber[j];
    }
    sea->highest = sea->amplitude[0];   /* Seaway.elevation_bound */
    for (j = 1; j < n; ++j)
        sea->highest += sea->amplitude[j];
    sea->cutoff = params->sea_cutoff;   /* the table's bounds: 0 <= sea_cutoff <= its maximum */
    sea->cutoff_exponent = sea->cutoff > 0.0 ? -log(sea->cutoff) : 0.0;
    sea->chi = params->wave_direction + PLANT_PI;
    sea->cos_chi = cos(sea->chi);
    sea->sin_chi = sin(sea->chi);
    *out = sea;
    return 0;
}

void plant_sea_free(PlantSea *sea)
{
    if (!sea)
        return;
    free(sea->flow_re);
    free(sea->flow_im);
    free(sea->phase_re);
    free(sea->phase_im);
    free(sea->row_arg);
    free(sea->row_exp);
    free(sea->row_cos);
    free(sea->row_sin);
    free(sea->gap_row);
    free(sea->direct);
    free(sea->row_of);
    free(sea->scratch);
    free(sea);
}

/* Seaway.elevation_along: zeta (m) at along-travel distance s (m) */
static double elevation_along(const PlantSea *sea, double t, double s)
{
    double theta[PLANT_SEA_COMPONENTS], si[PLANT_SEA_COMPONENTS];
    int j;
    for (j = 0; j < PLANT_SEA_COMPONENTS; ++j)
        theta[j] = sea->omega[j] * t - sea->wavenumber[j] * s + sea->phase[j];
    cos_sin_row(theta, si, PLANT_SEA_COMPONENTS);
    for (j = 0; j < PLANT_SEA_COMPONENTS; ++j)
        theta[j] = sea->amplitude[j] * theta[j];
    return lane_sum(theta);
}

double plant_sea_elevation(const PlantSea *sea, double t, double north, double east)
{
    return elevation_along(sea, t, north * sea->cos_chi + east * sea->sin_chi);
}

/* wave_forces.emerged_fraction: the share of an ellipse above a line eta semi-heights above its centre */
static double emerged_fraction(double eta)
{
    if (eta >= 1.0)
        return 0.0;
    if (eta <= -1.0)
        return 1.0;
    return (acos(eta) - eta * sqrt(1.0 - eta * eta)) / PLANT_PI;
}

/* HullStrips.may_emerge */
static int may_emerge(const PlantHull *hull, double depth, double theta, double highest)
{
    return !(depth - hull->reach * fabs(theta) - hull->top > highest);
}

/* HullStrips.free_surface: wet[i] the submerged fraction of each section, f the lost buoyancy's (X..N);
 * (wet NULL: not wanted); elevation NULL: the calm surface (elevation 0), else the sea's elevation (m, up)
 * above each station */
static void free_surface(const PlantHull *hull, double depth, double st, double ct, double sp, double cp,
                         double highest, const double *elevation, double *wet, double f[6])
{
    const double zc = hull->centre_z;
    double lost = 0.0, moment = 0.0;
    for (int i = 0; i < hull->n; ++i) {
        const double dc = depth - hull->x[i] * st + zc * (ct * cp);
        double e = 0.0;
        if (!(dc - hull->semi_height[i] > highest)) {
            const double zeta = elevation ? elevation[i] : 0.0;
            e = emerged_fraction((zeta + dc) / hull->semi_height[i]);
        }
        const double load = hull->buoyancy[i] * e;
        lost += load;
        moment += hull->x[i] * load;
        if (wet)
            wet[i] = 1.0 - e;
    }
    f[0] = -st * lost;
    f[1] = (ct * sp) * lost;
    f[2] = (ct * cp) * lost;
    f[3] = -zc * f[1];
    f[4] = zc * f[0] - (ct * cp) * moment;
    f[5] = (ct * sp) * moment;
}

/* HullStrips.add: dot += A^-1 f */
static void add_force(const PlantHull *hull, const double f[6], double dot[PLANT_N_BODY])
{
    for (int i = 0; i < 6; ++i) {
        double acc = 0.0;   /* Python's sum() of the non-zero entries, from 0 */
        for (int e = 0; e < 6; ++e)
            if (hull->inverse_mass[i][e] != 0.0)
                acc += hull->inverse_mass[i][e] * f[e];
        dot[i] += acc;
    }
}

void plant_surface_add(const PlantHull *hull, const double x[PLANT_N_BODY], double dot[PLANT_N_BODY])
{
    double f[6];
    const double depth = x[8], phi = x[9], theta = x[10];
    if (!may_emerge(hull, depth, theta, 0.0))
        return;
    free_surface(hull, depth, sin(theta), cos(theta), sin(phi), cos(phi), 0.0, NULL, NULL, f);
    add_force(hull, f, dot);
}

/* One station's flow c (re, im) and its 6 sums over the components (re, im) x (A w, A w^2, A w k) in the
 * lanes' order (seaway.lane_sums); with `step` c is first replaced, in place, by c times the ratio rr + i ri
 * (the previous station's flow times the spacing's factor), made and summed in one pass. */
COMPONENT_LOOPS static void station_sums(const PlantSea *sea, double *cr, double *ci, const double *rr,
                                         const double *ri, int step, int n, double out[6])
{
    const double *w0 = sea->weight[0], *w1 = sea->weight[1], *w2 = sea->weight[2];
    int b, j, l;
#if defined(__GNUC__)
    /* the LANES partial sums of each sum side by side in one vector (GCC's vector extension: elementwise
       IEEE operations), six named accumulators so that they stay in registers (an array of them was kept
       in memory, each block's sums waiting on a store and a load) */
    typedef double Lanes __attribute__((vector_size(LANES * sizeof(double))));
    Lanes re, im, a, c, e, f, wb, sum[6];
#define LOAD_BLOCK(j)                                   \
    do {                                                \
        memcpy(&re, cr + (j), sizeof re);               \
        memcpy(&im, ci + (j), sizeof im);               \
        if (step) {                                     \
            a = re;                                     \
            c = im;                                     \
            memcpy(&e, rr + (j), sizeof e);             \
            memcpy(&f, ri + (j), sizeof f);             \
            re = a * e - c * f;                         \
            im = a * f + c * e;                         \
            memcpy(cr + (j), &re, sizeof re);           \
            memcpy(ci + (j), &im, sizeof im);           \
        }                                               \
    } while (0)
    /* the first block starts each sum (0 + x would turn -0.0 into +0.0) */
    LOAD_BLOCK(0);
    memcpy(&wb, w0, sizeof wb);
    Lanes s0r = re * wb, s0i = im * wb;
    memcpy(&wb, w1, sizeof wb);
    Lanes s1r = re * wb, s1i = im * wb;
    memcpy(&wb, w2, sizeof wb);
    Lanes s2r = re * wb, s2i = im * wb;
    for (j = LANES; j < n; j += LANES) {
        LOAD_BLOCK(j);
        memcpy(&wb, w0 + j, sizeof wb);
        s0r += re * wb;
        s0i += im * wb;
        memcpy(&wb, w1 + j, sizeof wb);
        s1r += re * wb;
        s1i += im * wb;
        memcpy(&wb, w2 + j, sizeof wb);
        s2r += re * wb;
        s2i += im * wb;
    }
#undef LOAD_BLOCK
    sum[0] = s0r;
    sum[1] = s1r;
    sum[2] = s2r;
    sum[3] = s0i;
    sum[4] = s1i;
    sum[5] = s2i;
#else
    double sum[6][LANES];
    if (step)
        for (j = 0; j < n; ++j) {
            const double a = cr[j], c = ci[j];
            cr[j] = a * rr[j] - c * ri[j];
            ci[j] = a * ri[j] + c * rr[j];
        }
    const double *w[3] = {w0, w1, w2};
    for (b = 0; b < 3; ++b)
        for (l = 0; l < LANES; ++l) {
            sum[b][l] = cr[l] * w[b][l];
            sum[3 + b][l] = ci[l] * w[b][l];
        }
    for (j = LANES; j < n; j += LANES)
        for (b = 0; b < 3; ++b)
            for (l = 0; l < LANES; ++l) {
                sum[b][l] += cr[j + l] * w[b][j + l];
                sum[3 + b][l] += ci[j + l] * w[b][j + l];
            }
#endif
    for (b = 0; b < 6; ++b) {
        out[b] = sum[b][0];
        for (l = 1; l < LANES; ++l)
            out[b] += sum[b][l];
    }
}

/* The surface's elevation above a station: its phases u (re, im), with `step` first replaced in place by u
 * times the spacing's phase factor co + i si, then sum_j A_j Re u_j in the lanes' order (seaway.lane_sums) */
COMPONENT_LOOPS static double station_elevation(const double *restrict amplitude, double *restrict ur,
                                                double *restrict ui, const double *restrict co,
                                                const double *restrict si, int step)
{
    double lane[LANES];
    int j, l;
    if (step)
        for (j = 0; j < PLANT_SEA_COMPONENTS; ++j) {
            const double a = ur[j], c = ui[j];
            ur[j] = a * co[j] - c * si[j];
            ui[j] = a * si[j] + c * co[j];
        }
    for (l = 0; l < LANES; ++l)
        lane[l] = ur[l] * amplitude[l];
    for (j = LANES; j < PLANT_SEA_COMPONENTS; j += LANES)
        for (l = 0; l < LANES; ++l)
            lane[l] += ur[j + l] * amplitude[j + l];
    double total = lane[0];
    for (l = 1; l < LANES; ++l)
        total += lane[l];
    return total;
}

/* Seaway.kept_components: the first components whose e^(-k d) at depth_top (m) is at least sea_cutoff (k
 * increases with j), LANES at a time; every component if depth_top is not below the surface */
static int kept_components(const PlantSea *sea, double depth_top)
{
    int j = 0;
    if (!(depth_top > 0.0))
        return PLANT_SEA_COMPONENTS;
    while (j < PLANT_SEA_COMPONENTS && sea->wavenumber[j] * depth_top <= sea->cutoff_exponent)
        ++j;
    j = (j + LANES - 1) / LANES * LANES;
    return j < LANES ? LANES : j;
}

/* Seaway.line_kinematics: per station the 6 sums over the components into sums[0..5][station]
 * (re: A w, A w^2, A w k; im: A w, A w^2, A w k), and with elevation non-NULL the surface's elevation (m)
 * above each station. */
static void line_sums(PlantSea *sea, double t, double s0, double depth, double along, double st, int count,
                      double *sums[6], double *elevation)
{
    const PlantHull *hull = sea->hull;
    const int n = PLANT_SEA_COMPONENTS;   /* the rows' stride; count: the components summed (the first) */
    const int made = (count + CHUNK - 1) / CHUNK * CHUNK;   /* the components the rows are made for */
    const double *k = sea->wavenumber;
    const int *order = st > 0.0 ? hull->descending : hull->ascending;
    const int *gap_id = st > 0.0 ? hull->descending_gap : hull->ascending_gap;
    int previous_wet = 0, rows = 0, step;
    int *direct = sea->direct, *row_of = sea->row_of;
    for (int g = 0; g < hull->n_gaps; ++g)
        sea->gap_row[g] = -1;
    /* which stations are evaluated directly and which step from the previous, with which row of
       exponentials (the arguments first: real parts in row_arg, imaginary in row_cos) */
    for (step = 0; step < hull->n; ++step) {
        const int i = order[step];
        const double d = depth - hull->x[i] * st;
        const int wet = d >= 0.0;
        direct[step] = !(step > 0 && wet && previous_wet);
        if (!direct[step]) {
            const int id = gap_id[step];
            if (sea->gap_row[id] < 0) {
                const double gap = hull->gaps[id];
                gap_arguments(k, gap * st, gap * along, sea->row_arg + (size_t)rows * n, sea->row_cos + (size_t)rows * n,
                              made);
                sea->gap_row[id] = rows++;
            }
            row_of[step] = sea->gap_row[id];
        } else {
            direct_arguments(sea, t, s0 + hull->x[i] * along, wet ? d : 0.0, sea->row_arg + (size_t)rows * n,
                             sea->row_cos + (size_t)rows * n, made);
            row_of[step] = rows++;
        }
        previous_wet = wet;
    }
    /* each row's e^(x) (cos y, sin y), into row_arg (re) and row_exp (im) */
    for (int row = 0; row < rows; ++row)
        factor_row(sea->row_arg + (size_t)row * n, sea->row_exp + (size_t)row * n, sea->row_cos + (size_t)row * n,
                   sea->row_sin + (size_t)row * n, made);
    /* the stations in visiting order, each flow (and phase) row stepped in place from the previous */
    double *cr = sea->flow_re, *ci = sea->flow_im, *ur = sea->phase_re, *ui = sea->phase_im;
    for (step = 0; step < hull->n; ++step) {
        const int i = order[step];
        const double *re = sea->row_arg + (size_t)row_of[step] * n, *im = sea->row_exp + (size_t)row_of[step] * n;
        const double *co = sea->row_cos + (size_t)row_of[step] * n, *si = sea->row_sin + (size_t)row_of[step] * n;
        double out[6];
        if (direct[step]) {
            memcpy(cr, re, sizeof(double) * (size_t)count);
            memcpy(ci, im, sizeof(double) * (size_t)count);
            if (elevation) {
                memcpy(ur, co, sizeof(double) * (size_t)count);
                memcpy(ui, si, sizeof(double) * (size_t)count);
            }
        }
        station_sums(sea, cr, ci, re, im, !direct[step], count, out);
        for (int b = 0; b < 6; ++b)
            sums[b][i] = out[b];
        if (elevation)
            elevation[i] = station_elevation(sea->amplitude, ur, ui, co, si, !direct[step]);
    }
}

/* wave_forces._drag */
static void drag(double cy, double cz, double vl, double wl, double *fy, double *fz)
{
    const double ucf = sqrt(vl * vl + wl * wl);
    if (ucf <= PLANT_CROSS_FLOW_CUTOFF) {
        *fy = 0.0;
        *fz = 0.0;
        return;
    }
    const double d = (cy * vl * vl + cz * wl * wl) / ucf;
    *fy = -d * vl;
    *fz = -d * wl;
}

/* SeaForces.generalised_force: (X, Y, Z, K, M, N) */
static void generalised_force(PlantSea *sea, double t, const double x[PLANT_N_BODY], double f[6])
{
    const PlantHull *hull = sea->hull;
    const int m = hull->n;
    const double u = x[0], v = x[1], w = x[2], q = x[4], r = x[5];
    const double north = x[6], east = x[7], depth = x[8], phi = x[9], theta = x[10], psi = x[11];
    const double sp = sin(phi), cp = cos(phi), st = sin(theta), ct = cos(theta);
    const double ss = sin(psi), cs = cos(psi);
    /* rows of R^T: the body axes in NED */
    const double r00 = cs * ct, r01 = ss * ct, r02 = -st;
    const double r10 = cs * st * sp - ss * cp, r11 = ss * st * sp + cs * cp, r12 = ct * sp;
    const double r20 = cs * st * cp + ss * sp, r21 = ss * st * cp - cs * sp, r22 = ct * cp;
    /* the section centres (x, 0, z_c): s0, d0 those of the axis point (0, 0, z_c) */
    const double zc = hull->centre_z;
    const double along = r00 * sea->cos_chi + r01 * sea->sin_chi;
    double *sums[6], *vb1 = sea->scratch + 6 * m, *vb2 = sea->scratch + 7 * m, *wet = sea->scratch + 8 * m;
    double *elevation = sea->scratch + 9 * m;
    double lost[6];
    int i;
    for (i = 0; i < 6; ++i)
        sums[i] = sea->scratch + i * m;
    const double s0 = (north * sea->cos_chi + east * sea->sin_chi) + zc * (r20 * sea->cos_chi + r21 * sea->sin_chi);
    const double d0 = depth + zc * r22;
    const int emerging = may_emerge(hull, depth, theta, sea->highest);
    /* with sea_cutoff, a deep hull sums only the components it feels (SeaForces.generalised_force) */
    int count = PLANT_SEA_COMPONENTS;
    if (sea->cutoff > 0.0 && !emerging) {
        const int *order = st > 0.0 ? hull->descending : hull->ascending;
        count = kept_components(sea, d0 - hull->x[order[0]] * st);
    }
    line_sums(sea, t, s0, d0, along, st, count, sums, emerging ? elevation : NULL);
    /* the submerged fraction of each section (1: no water above it) and the buoyancy emerged ones lose */
    if (emerging)
        free_surface(hull, depth, st, ct, sp, cp, sea->highest, elevation, wet, lost);
    else
        for (i = 0; i < m; ++i)
            wet[i] = 1.0;
    double X = 0.0, Y = 0.0, Z = 0.0, M = 0.0, N = 0.0;
    for (i = 0; i < m; ++i) {
        const double uh = sums[0][i], wd = sums[3][i];
        const double ah = -sums[4][i], ad = sums[1][i];
        const double grad_down = -(uh * sums[2][i] + wd * sums[5][i]);
        const double vn = uh * sea->cos_chi, ve = uh * sea->sin_chi;
        const double an = ah * sea->cos_chi, ae = ah * sea->sin_chi, adown = ad + grad_down;
        const double ab0 = r00 * an + r01 * ae + r02 * adown;
        const double ab1 = r10 * an + r11 * ae + r12 * adown;
        const double ab2 = r20 * an + r21 * ae + r22 * adown;
        vb1[i] = r10 * vn + r11 * ve + r12 * wd;
        vb2[i] = r20 * vn + r21 * ve + r22 * wd;
        /* no water, no wave force: FK, added mass and suction times the submerged fraction */
        const double fx = hull->cx[i] * ab0 * wet[i], fy = hull->cy[i] * ab1 * wet[i], fz = hull->cz[i] * ab2 * wet[i];
        const double mz = hull->x[i] * fz, ny = hull->x[i] * fy;
        /* left to right from the first station, as sequential_sum */
        X = i == 0 ? fx : X + fx;
        Y = i == 0 ? fy : Y + fy;
        Z = i == 0 ? fz : Z + fz;
        M = i == 0 ? mz : M + mz;
        N = i == 0 ? ny : N + ny;
    }
    /* each section's force at its centre (x, 0, z_c) */
    double K = -zc * Y;
    M = zc * X - M;
    /* relative velocity in the cross-flow drag: the difference to the calm drag, on the CG's line */
    for (i = 0; i < m; ++i) {
        const double xs = hull->x[i];
        const double vl = v + xs * r, wl = w - xs * q;
        double dy, dz, cy0, cz0;
        drag(hull->drag_cy[i], hull->drag_cz[i], vl - vb1[i], wl - vb2[i], &dy, &dz);
        drag(hull->drag_cy[i], hull->drag_cz[i], vl, wl, &cy0, &cz0);
        const double ey = (dy - cy0) * wet[i], ez = (dz - cz0) * wet[i];
        Y += ey;
        Z += ez;
        M -= xs * ez;
        N += xs * ey;
    }
    /* and in the linear lift terms, with the hull mean of the orbital velocity (dry sections: none) */
    double vm = 0.0, wm = 0.0;
    for (i = 0; i < m; ++i) {
        const double a = hull->mean_weight[i] * vb1[i] * wet[i], b = hull->mean_weight[i] * vb2[i] * wet[i];
        vm = i == 0 ? a : vm + a;
        wm = i == 0 ? b : wm + b;
    }
    Y -= hull->Yv * u * vm;
    N -= hull->Nv * u * vm;
    Z -= hull->Zw * u * wm;
    M -= hull->Mw * u * wm;
    if (emerging) {
        X = X + lost[0];
        Y = Y + lost[1];
        Z = Z + lost[2];
        K = K + lost[3];
        M = M + lost[4];
        N = N + lost[5];
    }
    f[0] = X;
    f[1] = Y;
    f[2] = Z;
    f[3] = K;
    f[4] = M;
    f[5] = N;
}

void plant_sea_add(PlantSea *sea, double t, const double x[PLANT_N_BODY], double dot[PLANT_N_BODY])
{
    double f[6];
    generalised_force(sea, t, x, f);
    add_force(sea->hull, f, dot);
}
