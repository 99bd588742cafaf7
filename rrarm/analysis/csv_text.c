/* CSV text of a row-major double matrix, each value as C's "%.10g" (what np.savetxt(fmt="%.10g")
 * writes through Python's % operator, which is C's printf), NaN as "nan" and infinities as
 * "inf" / "-inf" (Python's spelling; glibc would print "-nan" for a NaN with its sign bit set).
 * rrarm/analysis/csv_text.py compiles this once into the cache and calls it with ctypes.
 *
 * printf's "%.10g" costs ~0.4 us a value (exact multi-precision decimal conversion).  The same text
 * comes from 10 significant digits N = round(|v| 10^(9 - X)), X = floor(log10 |v|), with the
 * scaling done in long double (64-bit mantissa): |v| 10^k from a correctly rounded power of ten is
 * within 3 units of 2^-64 of the exact product, i.e. below 1e-8 absolute for N < 10^10.  Where
 * that error could change the rounding -- the scaled value within 1e-6 of a half, N's last digit
 * a tie -- and for zero, subnormals, NaN and infinities, snprintf writes the value as before.  So
 * the bytes are printf's always; the fast path is an exact shortcut, not an approximation. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PRECISION 10
#define POW_MIN (-330)                    /* 10^k for k in [POW_MIN, POW_MAX] */
#define POW_MAX 330

static long double pow10_table[POW_MAX - POW_MIN + 1];
static int pow10_ready = 0;

/* Correctly rounded long double powers of ten (strtold), filled once. */
static void fill_pow10(void)
{
    char text[16];
    for (int k = POW_MIN; k <= POW_MAX; ++k) {
        snprintf(text, sizeof text, "1e%d", k);
        pow10_table[k - POW_MIN] = strtold(text, NULL);
    }
    pow10_ready = 1;
}

static int slow_cell(double v, char *cell, size_t size)
{
    if (isnan(v))
        return snprintf(cell, size, "nan");
    if (isinf(v))
        return snprintf(cell, size, v > 0 ? "inf" : "-inf");
    return snprintf(cell, size, "%.10g", v);
}

/* "%.10g" of v into cell (at least 32 bytes); returns the length. */
static int cell_text(double v, char *cell, size_t size)
{
    double a = fabs(v);
    if (!(a >= DBL_MIN && a <= DBL_MAX))            /* zero, subnormal, NaN, infinity */
        return slow_cell(v, cell, size);
    uint64_t bits;
    memcpy(&bits, &a, sizeof bits);
    int b = (int)(bits >> 52) - 1023;               /* a in [2^b, 2^(b+1)): a is normal */
    int x = (b * 78913) >> 18;                      /* floor(b log10 2) for |b| < 1700: X or X - 1 */
    long double scaled = (long double)a * pow10_table[PRECISION - 1 - x - POW_MIN];
    if (scaled >= 1e10L) {                          /* the estimate was one low */
        ++x;
        scaled = (long double)a * pow10_table[PRECISION - 1 - x - POW_MIN];
    }
    if (scaled < 1e9L - 1e-6L)                      /* cannot happen for a normal a; be safe */
        return slow_cell(v, cell, size);
    /* Nearest in the current (round-to-nearest) mode: no x87 control-word switch, as a cast's
     * truncation would need.  |frac| <= 1/2; a near-tie is left to printf. */
    long long nearest = llrintl(scaled);
    long double frac = scaled - (long double)nearest;
    if (frac > 0.5L - 1e-6L || frac < -0.5L + 1e-6L)
        return slow_cell(v, cell, size);
    unsigned long long n = (unsigned long long)nearest;
    if (n >= 10000000000ULL) {                      /* 9999999999.5.. rounds up to 10^10 */
        n = 1000000000ULL;
        ++x;
    }
    if (n < 1000000000ULL)                          /* scaled just below 10^9: no tie, but be exact */
        return slow_cell(v, cell, size);
    char digits[PRECISION];
    for (int i = PRECISION - 1; i >= 0; --i) {
        digits[i] = (char)('0' + n % 10);
        n /= 10;
    }
    int last = PRECISION - 1;                       /* the last significant digit after stripping zeros */
    while (last > 0 && digits[last] == '0')
        --last;
    char *p = cell;
    if (v < 0)
        *p++ = '-';
    if (x >= -4 && x < PRECISION) {                 /* fixed notation */
        if (x >= 0) {
            memcpy(p, digits, (size_t)x + 1);
            p += x + 1;
            if (last > x) {
                *p++ = '.';
                memcpy(p, digits + x + 1, (size_t)(last - x));
                p += last - x;
            }
        } else {
            *p++ = '0';
            *p++ = '.';
            for (int i = 0; i < -x - 1; ++i)
                *p++ = '0';
            memcpy(p, digits, (size_t)last + 1);
            p += last + 1;
        }
    } else {                                        /* d.ddde+XX, at least two exponent digits */
        *p++ = digits[0];
        if (last > 0) {
            *p++ = '.';
            memcpy(p, digits + 1, (size_t)last);
            p += last;
        }
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        int ax = x < 0 ? -x : x;
        if (ax >= 100)
            *p++ = (char)('0' + ax / 100);
        *p++ = (char)('0' + ax / 10 % 10);
        *p++ = (char)('0' + ax % 10);
    }
    return (int)(p - cell);
}

/* Fills the table of powers; call once before rrarm_csv_text (from one thread). */
void rrarm_csv_init(void)
{
    if (!pow10_ready)
        fill_pow10();
}

/* Writes at most `capacity` bytes into `out`; returns the length written, or -1 if it did not fit. */
long rrarm_csv_text(const double *data, long rows, long cols, char *out, long capacity)
{
    long used = 0;
    if (!pow10_ready)
        return -1;
    for (long i = 0; i < rows; ++i) {
        for (long j = 0; j < cols; ++j) {
            char cell[40];
            int len = cell_text(data[i * cols + j], cell, sizeof cell);
            if (len < 0 || used + len + 1 > capacity)
                return -1;
            memcpy(out + used, cell, (size_t)len);
            used += len;
            out[used++] = (j + 1 < cols) ? ',' : '\n';
        }
    }
    return used;
}
