/* The campaign's stepping loop in C (docs/campaign.md §4, §9): the same calls, in the same
 * order and with the same arguments as the Python loop of fmu.py (LoadedFmu.simulate), so
 * the results are bit-identical; it only removes the per-call Python/ctypes cost. Plain C,
 * loaded with ctypes (not a Python extension module: it uses no Python API). The FMI
 * functions come as pointers from the FMU's library (FMI 2.0 signatures, fmi2Functions.h). */
#include <stddef.h>

typedef int (*set_real_t)(void *, const unsigned int *, size_t, const double *);
typedef int (*do_step_t)(void *, double, double, int);
typedef int (*get_real_t)(void *, const unsigned int *, size_t, double *);

/* Steps k = 0..n-1: set (temperature[k], elevon_cmd[k]), fmi2DoStep(k h, h), get n_out
 * outputs into out[k * n_out ...]. Returns -1 when every call returned fmi2OK, else the step
 * index of the first other status, with *which = 0 (set), 1 (step) or 2 (get) and *status. */
long hyperlpv_campaign_run(void *c, void *set_real, void *do_step, void *get_real,
                           const unsigned int *vr_in, const unsigned int *vr_out,
                           size_t n_out, const double *temperature,
                           const double *elevon_cmd, size_t n, double h, double *out,
                           int *which, int *status)
{
    set_real_t set = (set_real_t)set_real;
    do_step_t step = (do_step_t)do_step;
    get_real_t get = (get_real_t)get_real;
    double u[2];
    for (size_t k = 0; k < n; k++) {
        int s;
        u[0] = temperature[k];
        u[1] = elevon_cmd[k];
        if ((s = set(c, vr_in, 2, u)) != 0) {
            *which = 0;
            *status = s;
            return (long)k;
        }
        if ((s = step(c, (double)k * h, h, 1)) != 0) {
            *which = 1;
            *status = s;
            return (long)k;
        }
        if ((s = get(c, vr_out, n_out, out + k * n_out)) != 0) {
            *which = 2;
            *status = s;
            return (long)k;
        }
    }
    return -1;
}
