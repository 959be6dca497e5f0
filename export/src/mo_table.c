/* mo_table: parse, validate and interpolate a motionopt trajectory table (see mo_table.h). */

#include "mo_table.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void set_message(char *message, size_t message_size, const char *format, ...)
{
    va_list args;
    if (message == NULL || message_size == 0) {
        return;
    }
    va_start(args, format);
    vsnprintf(message, message_size, format, args);
    va_end(args);
}

static uint32_t read_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static double read_f64(const unsigned char *p)
{
    uint64_t bits = 0;
    double value;
    int i;
    for (i = 7; i >= 0; i--) {
        bits = (bits << 8) | (uint64_t)p[i];
    }
    memcpy(&value, &bits, sizeof value);
    return value;
}

void mo_table_free(mo_table *table)
{
    if (table == NULL) {
        return;
    }
    free(table->time);  /* one block holds time, values and slopes */
    table->time = NULL;
    table->values = NULL;
    table->slopes = NULL;
    table->rows = 0;
    table->signals = 0;
    table->segment = 0;
}

static void finite_difference_slopes(mo_table *t, size_t j)
{
    const size_t n = t->rows, m = t->signals;
    size_t r;
    if (n < 2) {
        t->slopes[j] = 0.0;
        return;
    }
    /* first-order one-sided differences at both ends, second-order central inside
     * (the same formula as numpy.gradient(y, t, edge_order=1)) */
    t->slopes[j] = (t->values[m + j] - t->values[j]) / (t->time[1] - t->time[0]);
    t->slopes[(n - 1) * m + j] = (t->values[(n - 1) * m + j] - t->values[(n - 2) * m + j])
                                 / (t->time[n - 1] - t->time[n - 2]);
    for (r = 1; r + 1 < n; r++) {
        const double h0 = t->time[r] - t->time[r - 1];
        const double h1 = t->time[r + 1] - t->time[r];
        const double d0 = (t->values[r * m + j] - t->values[(r - 1) * m + j]) / h0;
        const double d1 = (t->values[(r + 1) * m + j] - t->values[r * m + j]) / h1;
        t->slopes[r * m + j] = (h1 * d0 + h0 * d1) / (h0 + h1);
    }
}

int mo_table_parse(mo_table *table, const unsigned char *bytes, size_t size,
                   size_t expected_signals, const int *derivative,
                   char *message, size_t message_size)
{
    uint32_t version, rows32, cols32, flags;
    size_t rows, cols, signals, cells, r, j, blocks;
    double *block;

    if (table == NULL) {
        set_message(message, message_size, "internal error: no table");
        return 1;
    }
    memset(table, 0, sizeof *table);
    if (bytes == NULL || size == 0) {
        set_message(message, message_size, "table file is empty");
        return 1;
    }
    if (size < MO_TABLE_HEADER_BYTES) {
        set_message(message, message_size, "table file is truncated: %lu bytes, header needs %u",
                    (unsigned long)size, MO_TABLE_HEADER_BYTES);
        return 1;
    }
    if (memcmp(bytes, MO_TABLE_MAGIC, 8) != 0) {
        set_message(message, message_size, "not a motionopt table (bad magic)");
        return 1;
    }
    version = read_u32(bytes + 8);
    rows32 = read_u32(bytes + 12);
    cols32 = read_u32(bytes + 16);
    flags = read_u32(bytes + 20);
    if (version != MO_TABLE_VERSION) {
        set_message(message, message_size, "unsupported table format version %lu (expected %u)",
                    (unsigned long)version, MO_TABLE_VERSION);
        return 1;
    }
    if (flags != 0) {
        set_message(message, message_size, "unsupported table flags 0x%lx", (unsigned long)flags);
        return 1;
    }
    if (rows32 < 1) {
        set_message(message, message_size, "table has no rows");
        return 1;
    }
    if (expected_signals < 1 || cols32 < 2 || (size_t)cols32 - 1 != expected_signals) {
        set_message(message, message_size,
                    "table has %lu columns, this FMU expects %lu (time + %lu signals)",
                    (unsigned long)cols32, (unsigned long)(expected_signals + 1),
                    (unsigned long)expected_signals);
        return 1;
    }
    rows = rows32;
    cols = cols32;
    signals = cols - 1;
    /* size must be exactly header + 8 * rows * cols; check without overflowing */
    if (rows > (MO_TABLE_MAX_BYTES / 8) / cols) {
        set_message(message, message_size, "table of %lu x %lu values is too large",
                    (unsigned long)rows, (unsigned long)cols);
        return 1;
    }
    cells = rows * cols;
    if (size - MO_TABLE_HEADER_BYTES != cells * 8) {
        set_message(message, message_size,
                    "table file has %lu bytes, header announces %lu rows x %lu columns (%lu bytes)%s",
                    (unsigned long)size, (unsigned long)rows, (unsigned long)cols,
                    (unsigned long)(MO_TABLE_HEADER_BYTES + cells * 8),
                    size - MO_TABLE_HEADER_BYTES < cells * 8 ? ": truncated" : ": trailing bytes");
        return 1;
    }
    for (j = 0; j < signals; j++) {
        if (derivative != NULL && (derivative[j] < -1 || derivative[j] >= (int)signals
                                   || derivative[j] == (int)j)) {
            set_message(message, message_size, "internal error: bad derivative column %d for signal %lu",
                        derivative[j], (unsigned long)j);
            return 1;
        }
    }
    /* one block: time[rows], values[rows*signals], slopes[rows*signals] (bounded above) */
    blocks = rows * (1 + 2 * signals);
    block = (double *)malloc(blocks * sizeof(double));
    if (block == NULL) {
        set_message(message, message_size, "out of memory for a table of %lu rows", (unsigned long)rows);
        return 1;
    }
    table->time = block;
    table->values = block + rows;
    table->slopes = block + rows + rows * signals;
    table->rows = rows;
    table->signals = signals;
    for (r = 0; r < rows; r++) {
        const unsigned char *row = bytes + MO_TABLE_HEADER_BYTES + r * cols * 8;
        const double t = read_f64(row);
        if (!isfinite(t)) {
            set_message(message, message_size, "time at row %lu is not finite", (unsigned long)r);
            mo_table_free(table);
            return 1;
        }
        if (r > 0 && !(t > table->time[r - 1])) {
            set_message(message, message_size,
                        "time is not strictly increasing at row %lu (%.17g after %.17g)",
                        (unsigned long)r, t, table->time[r - 1]);
            mo_table_free(table);
            return 1;
        }
        table->time[r] = t;
        for (j = 0; j < signals; j++) {
            const double v = read_f64(row + 8 * (j + 1));
            if (!isfinite(v)) {
                set_message(message, message_size, "value at row %lu, column %lu is not finite",
                            (unsigned long)r, (unsigned long)(j + 1));
                mo_table_free(table);
                return 1;
            }
            table->values[r * signals + j] = v;
        }
    }
    for (j = 0; j < signals; j++) {
        const int d = derivative != NULL ? derivative[j] : -1;
        if (d >= 0) {
            for (r = 0; r < rows; r++) {
                table->slopes[r * signals + j] = table->values[r * signals + (size_t)d];
            }
        } else {
            finite_difference_slopes(table, j);
        }
    }
    /* a finite table can still give infinite finite-difference slopes (time steps near 1e-308) */
    for (r = 0; r < rows * signals; r++) {
        if (!isfinite(table->slopes[r])) {
            set_message(message, message_size, "time steps too small: slope at row %lu is not finite",
                        (unsigned long)(r / signals));
            mo_table_free(table);
            return 1;
        }
    }
    return 0;
}

int mo_table_read_file(const char *path, unsigned char **bytes, size_t *size,
                       char *message, size_t message_size)
{
    FILE *file;
    long length;
    unsigned char *buffer;
    size_t got;

    if (bytes == NULL || size == NULL) {
        set_message(message, message_size, "internal error: no output buffer");
        return 1;
    }
    *bytes = NULL;
    *size = 0;
    if (path == NULL) {
        set_message(message, message_size, "no table path");
        return 1;
    }
    file = fopen(path, "rb");
    if (file == NULL) {
        set_message(message, message_size, "cannot open table file %s", path);
        return 1;
    }
    if (fseek(file, 0, SEEK_END) != 0 || (length = ftell(file)) < 0 || fseek(file, 0, SEEK_SET) != 0) {
        set_message(message, message_size, "cannot determine the size of %s", path);
        fclose(file);
        return 1;
    }
    if ((unsigned long)length > (unsigned long)MO_TABLE_MAX_BYTES) {
        set_message(message, message_size, "table file %s is larger than %lu bytes", path,
                    (unsigned long)MO_TABLE_MAX_BYTES);
        fclose(file);
        return 1;
    }
    buffer = (unsigned char *)malloc(length > 0 ? (size_t)length : 1u);
    if (buffer == NULL) {
        set_message(message, message_size, "out of memory reading %s", path);
        fclose(file);
        return 1;
    }
    got = length > 0 ? fread(buffer, 1, (size_t)length, file) : 0;
    if (got != (size_t)length || ferror(file)) {
        set_message(message, message_size, "cannot read %s", path);
        free(buffer);
        fclose(file);
        return 1;
    }
    fclose(file);
    *bytes = buffer;
    *size = got;
    return 0;
}

/* index k with time[k] <= tau < time[k+1], for time[0] <= tau < time[rows-1] */
static size_t find_segment(mo_table *t, double tau)
{
    size_t lo, hi, k = t->segment;
    if (k + 1 < t->rows && t->time[k] <= tau && tau < t->time[k + 1]) {
        return k;
    }
    if (k + 2 < t->rows && t->time[k + 1] <= tau && tau < t->time[k + 2]) {
        t->segment = k + 1;
        return k + 1;
    }
    lo = 0;
    hi = t->rows - 1;  /* invariant: time[lo] <= tau < time[hi] */
    while (hi - lo > 1) {
        const size_t mid = lo + (hi - lo) / 2;
        if (t->time[mid] <= tau) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    t->segment = lo;
    return lo;
}

void mo_table_eval(mo_table *table, double tau, int interpolation, int end_behaviour, double *out)
{
    size_t j, k, m;
    double t0, t1, h, s;
    if (table == NULL || out == NULL || table->rows == 0 || table->time == NULL) {
        return;
    }
    m = table->signals;
    t0 = table->time[0];
    t1 = table->time[table->rows - 1];
    if (end_behaviour == MO_END_LOOP && tau >= t1 && t1 > t0) {
        tau = t0 + fmod(tau - t0, t1 - t0);
        if (!(tau >= t0 && tau < t1)) {  /* rounding at the period boundary */
            tau = t0;
        }
    }
    if (!(tau > t0)) {  /* also catches NaN */
        memcpy(out, table->values, m * sizeof(double));
        return;
    }
    if (tau >= t1) {
        memcpy(out, table->values + (table->rows - 1) * m, m * sizeof(double));
        return;
    }
    k = find_segment(table, tau);
    h = table->time[k + 1] - table->time[k];
    s = (tau - table->time[k]) / h;
    if (interpolation == MO_INTERP_HERMITE) {
        const double s2 = s * s, s3 = s2 * s;
        const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        const double h10 = s3 - 2.0 * s2 + s;
        const double h01 = -2.0 * s3 + 3.0 * s2;
        const double h11 = s3 - s2;
        for (j = 0; j < m; j++) {
            out[j] = h00 * table->values[k * m + j] + h10 * h * table->slopes[k * m + j]
                     + h01 * table->values[(k + 1) * m + j] + h11 * h * table->slopes[(k + 1) * m + j];
        }
    } else {
        for (j = 0; j < m; j++) {
            const double y0 = table->values[k * m + j];
            out[j] = y0 + s * (table->values[(k + 1) * m + j] - y0);
        }
    }
}
