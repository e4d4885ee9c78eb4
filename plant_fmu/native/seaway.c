/* The sea, statement for statement as plant_fmu/seaway.py and plant_fmu/wave_forces.py (seaway.h).
 *
 * Same operations in the same order: every sum left to right from its first term (the Python's
 * np.cumsum / sequential_sum), products and sums one rounding each (-ffp-contract=off), the complex
 * exponentials by the C library's cexp (numpy's exp of a complex array calls it), the spectrum by exp and
 * pow (Python's math.exp and **). */
#include <complex.h>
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
    const PlantHull *hull;
    double *flow_re, *flow_im;    /* hull->n x components: the complex flow factor of each station */
    double *ratio_re, *ratio_im;  /* hull->n_gaps x components */
    int *have_ratio;          /* hull->n_gaps flags for one evaluation */
    /* per station: the sums over the components, the body-axis flow and the submerged fraction */
    double *scratch;          /* 9 x hull->n */
};

/* c = a + ib without complex arithmetic (C99: a complex is an array of two doubles) */
static double complex complex_of(double a, double b)
{
    double complex z;
    ((double *)&z)[0] = a;
    ((double *)&z)[1] = b;
    return z;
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
        sea->flow_re = malloc(sizeof(double) * (size_t)hull->n * (size_t)n);
        sea->flow_im = malloc(sizeof(double) * (size_t)hull->n * (size_t)n);
        sea->ratio_re = malloc(sizeof(double) * (size_t)(hull->n_gaps ? hull->n_gaps : 1) * (size_t)n);
        sea->ratio_im = malloc(sizeof(double) * (size_t)(hull->n_gaps ? hull->n_gaps : 1) * (size_t)n);
        sea->have_ratio = malloc(sizeof(int) * (size_t)(hull->n_gaps ? hull->n_gaps : 1));
        sea->scratch = malloc(sizeof(double) * 9 * (size_t)hull->n);
    }
    if (!sea || !sea->flow_re || !sea->flow_im || !sea->ratio_re || !sea->ratio_im || !sea->have_ratio
        || !sea->scratch) {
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
    free(sea->ratio_re);
    free(sea->ratio_im);
    free(sea->have_ratio);
    free(sea->scratch);
    free(sea);
}

/* Seaway.elevation_along: zeta (m) at along-travel distance s (m) */
static double elevation_along(const PlantSea *sea, double t, double s)
{
    double total = 0.0;
    for (int j = 0; j < PLANT_SEA_COMPONENTS; ++j) {
        const double theta = sea->omega[j] * t - sea->wavenumber[j] * s + sea->phase[j];
        const double term = sea->amplitude[j] * creal(cexp(complex_of(0.0, theta)));
        total = j == 0 ? term : total + term;
    }
    return total;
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
 * (wet NULL: not wanted); sea NULL: the calm surface (elevation 0), else the elevation at station i from
 * the sea at (t, s0, along) */
static void free_surface(const PlantHull *hull, double depth, double st, double ct, double sp, double cp,
                         double highest, const PlantSea *sea, double t, double s0, double along, double *wet,
                         double f[6])
{
    const double zc = hull->centre_z;
    double lost = 0.0, moment = 0.0;
    for (int i = 0; i < hull->n; ++i) {
        const double dc = depth - hull->x[i] * st + zc * (ct * cp);
        double e = 0.0;
        if (!(dc - hull->semi_height[i] > highest)) {
            const double zeta = sea ? elevation_along(sea, t, s0 + hull->x[i] * along) : 0.0;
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
    free_surface(hull, depth, sin(theta), cos(theta), sin(phi), cos(phi), 0.0, NULL, 0.0, 0.0, 0.0, NULL, f);
    add_force(hull, f, dot);
}

/* acc[h][0..5] += the products of components 1 .. n-1 of station h's flow (re, im) with the weights */
static void accumulate_pair(const PlantSea *sea, const double *restrict cr, const double *restrict ci,
                            const double *restrict dr, const double *restrict di, double acc[2][6])
{
    const double *restrict w0 = sea->weight[0], *restrict w1 = sea->weight[1], *restrict w2 = sea->weight[2];
    double a0 = acc[0][0], a1 = acc[0][1], a2 = acc[0][2], b0 = acc[0][3], b1 = acc[0][4], b2 = acc[0][5];
    double c0 = acc[1][0], c1 = acc[1][1], c2 = acc[1][2], e0 = acc[1][3], e1 = acc[1][4], e2 = acc[1][5];
    for (int j = 1; j < PLANT_SEA_COMPONENTS; ++j) {
        a0 += cr[j] * w0[j];
        a1 += cr[j] * w1[j];
        a2 += cr[j] * w2[j];
        b0 += ci[j] * w0[j];
        b1 += ci[j] * w1[j];
        b2 += ci[j] * w2[j];
        c0 += dr[j] * w0[j];
        c1 += dr[j] * w1[j];
        c2 += dr[j] * w2[j];
        e0 += di[j] * w0[j];
        e1 += di[j] * w1[j];
        e2 += di[j] * w2[j];
    }
    acc[0][0] = a0; acc[0][1] = a1; acc[0][2] = a2; acc[0][3] = b0; acc[0][4] = b1; acc[0][5] = b2;
    acc[1][0] = c0; acc[1][1] = c1; acc[1][2] = c2; acc[1][3] = e0; acc[1][4] = e1; acc[1][5] = e2;
}

/* Seaway.line_kinematics: per station the 6 sums over the components into sums[0..5][station]
 * (re: A w, A w^2, A w k; im: A w, A w^2, A w k). */
static void line_sums(PlantSea *sea, double t, double s0, double depth, double along, double st,
                      double *sums[6])
{
    const PlantHull *hull = sea->hull;
    const int n = PLANT_SEA_COMPONENTS;
    const double *k = sea->wavenumber;
    const int *order = st > 0.0 ? hull->descending : hull->ascending;
    const int *gap_id = st > 0.0 ? hull->descending_gap : hull->ascending_gap;
    int previous = -1, previous_wet = 0, j;
    for (int g = 0; g < hull->n_gaps; ++g)
        sea->have_ratio[g] = 0;
    for (int step = 0; step < hull->n; ++step) {
        const int i = order[step];
        const double d = depth - hull->x[i] * st;
        const int wet = d >= 0.0;
        double *restrict cr = sea->flow_re + (size_t)i * n, *restrict ci = sea->flow_im + (size_t)i * n;
        if (previous >= 0 && wet && previous_wet) {
            const int id = gap_id[step];
            const double gap = hull->gaps[id];
            double *restrict rr = sea->ratio_re + (size_t)id * n, *restrict ri = sea->ratio_im + (size_t)id * n;
            if (!sea->have_ratio[id]) {
                for (j = 0; j < n; ++j) {
                    const double complex z = cexp(complex_of(k[j] * (gap * st), -(k[j] * (gap * along))));
                    rr[j] = creal(z);
                    ri[j] = cimag(z);
                }
                sea->have_ratio[id] = 1;
            }
            const double *restrict pr = sea->flow_re + (size_t)previous * n;
            const double *restrict pi = sea->flow_im + (size_t)previous * n;
            for (j = 0; j < n; ++j) {
                cr[j] = pr[j] * rr[j] - pi[j] * ri[j];
                ci[j] = pr[j] * ri[j] + pi[j] * rr[j];
            }
        } else {
            const double s = s0 + hull->x[i] * along;
            for (j = 0; j < n; ++j) {
                const double complex z = cexp(complex_of(-k[j] * (wet ? d : 0.0),
                                                         sea->omega[j] * t - k[j] * s + sea->phase[j]));
                cr[j] = creal(z);
                ci[j] = cimag(z);
            }
        }
        previous = i;
        previous_wet = wet;
    }
    /* each sum left to right from the first component (np.cumsum); two stations at a time, so that 12
       independent additions, not 6, wait for the adder (the order within each sum is unchanged) */
    for (int i = 0; i < hull->n; i += 2) {
        const int i2 = i + 1 < hull->n ? i + 1 : i;
        double acc[2][6];
        for (int h = 0; h < 2; ++h) {
            const double *cr = sea->flow_re + (size_t)(h ? i2 : i) * n, *ci = sea->flow_im + (size_t)(h ? i2 : i) * n;
            for (int b = 0; b < 3; ++b) {
                acc[h][b] = cr[0] * sea->weight[b][0];
                acc[h][3 + b] = ci[0] * sea->weight[b][0];
            }
        }
        accumulate_pair(sea, sea->flow_re + (size_t)i * n, sea->flow_im + (size_t)i * n,
                        sea->flow_re + (size_t)i2 * n, sea->flow_im + (size_t)i2 * n, acc);
        for (int b = 0; b < 6; ++b) {
            sums[b][i] = acc[0][b];
            sums[b][i2] = acc[1][b];
        }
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
    double lost[6];
    int i;
    for (i = 0; i < 6; ++i)
        sums[i] = sea->scratch + i * m;
    const double s0 = (north * sea->cos_chi + east * sea->sin_chi) + zc * (r20 * sea->cos_chi + r21 * sea->sin_chi);
    const double d0 = depth + zc * r22;
    line_sums(sea, t, s0, d0, along, st, sums);
    /* the submerged fraction of each section (1: no water above it) and the buoyancy emerged ones lose */
    const int emerging = may_emerge(hull, depth, theta, sea->highest);
    if (emerging)
        free_surface(hull, depth, st, ct, sp, cp, sea->highest, sea, t, s0, along, wet, lost);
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
