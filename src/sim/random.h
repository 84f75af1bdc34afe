/* random.h — counter-based random numbers for the simulator: every (seed, frame, pixel)
 * has its own stream, so the data never depend on the thread count or order (internal). */
#ifndef RSV_SIM_RANDOM_H
#define RSV_SIM_RANDOM_H

#include <math.h>
#include <stdint.h>

/* ln k!, thread-safe (lgamma writes the global signgam: a data race in parallel loops). */
static inline double log_factorial(double k)
{
    int sign;
    return lgamma_r(k + 1, &sign);
}

typedef struct rsv__rng {
    uint64_t state;
} rsv__rng;

static inline uint64_t rsv__splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* The stream of item `index` in frame `frame`. */
static inline rsv__rng rsv__rng_for(uint64_t seed, uint64_t frame, uint64_t index)
{
    uint64_t s = seed;
    uint64_t a = rsv__splitmix64(&s);
    s = a ^ (frame * 0xD1B54A32D192ED03ull);
    uint64_t b = rsv__splitmix64(&s);
    s = b ^ (index * 0x8CB92BA72F3D8DD7ull);
    rsv__rng r = {rsv__splitmix64(&s)};
    return r;
}

/* Uniform in [0, 1). */
static inline double rsv__uniform(rsv__rng *r)
{
    return (double)(rsv__splitmix64(&r->state) >> 11) * 0x1.0p-53;
}

/* A Poisson deviate of mean `mu`: multiplication for small means, Hormann's transformed
 * rejection (PTRS, 1993) for mu >= 10. */
static inline double rsv__poisson(rsv__rng *r, double mu)
{
    if (mu <= 0)
        return 0;
    if (mu < 10) {
        double limit = exp(-mu), prod = rsv__uniform(r);
        double k = 0;
        while (prod > limit) {
            prod *= rsv__uniform(r);
            k += 1;
        }
        return k;
    }
    const double smu = sqrt(mu), b = 0.931 + 2.53 * smu, a = -0.059 + 0.02483 * b;
    const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2);
    const double log_mu = log(mu);
    for (;;) {
        double u = rsv__uniform(r) - 0.5, v = rsv__uniform(r);
        double us = 0.5 - fabs(u);
        double k = floor((2 * a / us + b) * u + mu + 0.43);
        if (us >= 0.07 && v <= vr)
            return k;
        if (k < 0 || (us < 0.013 && v > us))
            continue;
        if (log(v) + log(inv_alpha) - log(a / (us * us) + b) <= -mu + k * log_mu - log_factorial(k))
            return k;
    }
}

#endif
