/* noise.c: the sensors' Gaussian noise, from the counter-based generator Philox4x32-10.

   Generator. Philox4x32-10 (J. K. Salmon, M. A. Moraes, R. O. Dror, D. E. Shaw, "Parallel
   random numbers: as easy as 1, 2, 3", SC'11, 2011, doi:10.1145/2063384.2063405; the generator
   of Random123, of cuRAND's Philox4_32_10 and of TensorFlow) is a keyed bijection of a 128-bit
   counter: out = P_key(ctr), ctr four 32-bit words, key two. One round, with the multipliers
   M0 = 0xD2511F53, M1 = 0xCD9E8D57 and (hi, lo) the halves of a 32 x 32 -> 64-bit product:
       (h0, l0) = M0 ctr0,  (h1, l1) = M1 ctr2
       ctr = (h1 ^ ctr1 ^ key0, l1, h0 ^ ctr3 ^ key1, l0)
   ten rounds, the key bumped by the Weyl constants (0x9E3779B9, 0xBB67AE85) between rounds.
   It passes TestU01's BigCrush with a margin (7 rounds already do);
   tests/models/sensors/test_noise.py checks this implementation against Random123's published
   known-answer vectors and the statistics of its normals.

   Why a counter-based generator: the noise of sample k of a source is a pure function of
   (seed, source, k), so the model state holds nothing but the seed, the numbers cannot depend
   on the communication step, on skipped samples or on the order of calls, an FMU state is
   just the sample clocks, and a new source never changes an existing one.

   Streams. key = (seed, stream), stream the source's index (sensors.h: gyro white noise 0,
   gyro rate random walk 1, magnetometer 2, sun sensors 3, GNSS 4, tachometers 5, star
   tracker 6). Component c of row k (the row = the `dim` standard normals of one sample) is
   element c % 2 of the normal pair (k, c / 2):

       ctr = (k mod 2^32, k div 2^32, c / 2, 0),  (x0, x1, x2, x3) = P_(seed, stream)(ctr)
       a = x0 + 2^32 x1,  b = x2 + 2^32 x3                             (two 64-bit words)
       u1 = (floor(a / 2^11) + 1) 2^-53  in (0, 1],   u2 = floor(b / 2^11) 2^-53  in [0, 1)
       z0 = sqrt(-2 ln u1) cos(2 pi u2),   z1 = sqrt(-2 ln u1) sin(2 pi u2)

   The normals are Box and Muller's (G. E. P. Box, M. E. Muller, "A note on the generation of
   random normal deviates", Ann. Math. Statist. 29(2), 1958): exact, two independent N(0, 1)
   per pair of uniforms, no rejection, so a fixed number of generator calls per sample. Each
   uniform is the top 53 bits of its 64-bit word, on the grid of multiples of 2^-53; u1 excludes 0
   (ln 0) and may be 1 (radius 0), so |z| <= sqrt(106 ln 2) = 8.57. The values depend on libm's
   log, sqrt, cos and sin: bit for bit across machines with the same libm, to an ulp across
   libms. */
#include <math.h>

#include "sensors.h"

#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u
#define PHILOX_ROUNDS 10
#define TWO_PI (2.0 * ROT_PI)

void sens_philox4x32_10(const uint32_t ctr[4], const uint32_t key[2], uint32_t out[4])
{
    uint32_t c0 = ctr[0], c1 = ctr[1], c2 = ctr[2], c3 = ctr[3], k0 = key[0], k1 = key[1];
    for (int round = 0; round < PHILOX_ROUNDS; round++) {
        if (round > 0) {
            k0 += PHILOX_W0;
            k1 += PHILOX_W1;
        }
        const uint64_t p0 = (uint64_t)PHILOX_M0 * c0, p1 = (uint64_t)PHILOX_M1 * c2;
        const uint32_t n0 = (uint32_t)(p1 >> 32) ^ c1 ^ k0, n2 = (uint32_t)(p0 >> 32) ^ c3 ^ k1;
        c1 = (uint32_t)p1;
        c3 = (uint32_t)p0;
        c0 = n0;
        c2 = n2;
    }
    out[0] = c0;
    out[1] = c1;
    out[2] = c2;
    out[3] = c3;
}

/* the normal pair (k, pair) of a stream: components 2 pair and 2 pair + 1 of row k */
void sens_normal_pair(uint32_t seed, uint32_t stream, int64_t k, uint32_t pair, double z[2])
{
    const uint64_t n = (uint64_t)k;
    const uint32_t ctr[4] = {(uint32_t)n, (uint32_t)(n >> 32), pair, 0u}, key[2] = {seed, stream};
    uint32_t x[4];
    sens_philox4x32_10(ctr, key, x);
    const uint64_t a = (uint64_t)x[0] | (uint64_t)x[1] << 32, b = (uint64_t)x[2] | (uint64_t)x[3] << 32;
    const double u1 = (double)((a >> 11) + 1) * 0x1p-53, u2 = (double)(b >> 11) * 0x1p-53;
    const double radius = sqrt(-2.0 * log(u1)), phase = TWO_PI * u2;
    z[0] = radius * cos(phase);
    z[1] = radius * sin(phase);
}

/* rows k .. k + rows - 1 of a stream of `dim` normals per row, row-major into out (the model
   asks for one row per sample; the tests for many) */
void sens_noise_rows(uint32_t seed, uint32_t stream, int64_t k, int64_t rows, int dim, double *out)
{
    for (int64_t i = 0; i < rows; i++) {
        double *row = out + i * dim;
        for (int c = 0; c < dim; c += 2) {
            double z[2];
            sens_normal_pair(seed, stream, k + i, (uint32_t)(c / 2), z);
            row[c] = z[0];
            if (c + 1 < dim) row[c + 1] = z[1];
        }
    }
}
