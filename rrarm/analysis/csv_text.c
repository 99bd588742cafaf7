/* CSV text of a row-major double matrix, each value as C's "%.10g" (what np.savetxt(fmt="%.10g")
 * writes through Python's % operator, which is C's printf), NaN as "nan" and infinities as
 * "inf" / "-inf" (Python's spelling; glibc would print "-nan" for a NaN with its sign bit set).
 * rrarm/analysis/csv_text.py compiles this once into the cache and calls it with ctypes. */
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Writes at most `capacity` bytes into `out`; returns the length written, or -1 if it did not fit. */
long rrarm_csv_text(const double *data, long rows, long cols, char *out, long capacity)
{
    long used = 0;
    for (long i = 0; i < rows; ++i) {
        for (long j = 0; j < cols; ++j) {
            double v = data[i * cols + j];
            char cell[32];
            int len;
            if (isnan(v))
                len = snprintf(cell, sizeof cell, "nan");
            else if (isinf(v))
                len = snprintf(cell, sizeof cell, v > 0 ? "inf" : "-inf");
            else
                len = snprintf(cell, sizeof cell, "%.10g", v);
            if (len < 0 || used + len + 1 > capacity)
                return -1;
            memcpy(out + used, cell, (size_t)len);
            used += len;
            out[used++] = (j + 1 < cols) ? ',' : '\n';
        }
    }
    return used;
}
