/*
 * mo_table: the trajectory table of a motionopt FMU (fixed code, no FMI dependency).
 *
 * Resource file format "MOTIONTB" version 1 (all integers and floats little-endian):
 *
 *   offset  size        field
 *   0       8           magic, the bytes "MOTIONTB"
 *   8       4 (uint32)  format version = 1
 *   12      4 (uint32)  rows R >= 1 (samples)
 *   16      4 (uint32)  columns C >= 2 (time + signals)
 *   20      4 (uint32)  flags = 0 (reserved)
 *   24      8*R*C       float64 values, row-major: row r = time_r, signal_1 .. signal_(C-1)
 *
 * The file size must be exactly 24 + 8*R*C. Every value must be finite and time strictly
 * increasing. Nothing in the file is trusted: any violation makes mo_table_parse fail with a
 * message, never read out of bounds.
 */
#ifndef MO_TABLE_H
#define MO_TABLE_H

#include <stddef.h>

#define MO_TABLE_MAGIC "MOTIONTB"
#define MO_TABLE_VERSION 1u
#define MO_TABLE_HEADER_BYTES 24u
/* Refuse resource files above this size (a corrupt header cannot make us allocate more). */
#define MO_TABLE_MAX_BYTES ((size_t)1 << 30)

/* Interpolation between samples (values of the FMU's `interpolation` parameter). */
#define MO_INTERP_LINEAR 1
#define MO_INTERP_HERMITE 2
/* Behaviour after the last sample (values of the FMU's `end_behaviour` parameter). */
#define MO_END_HOLD 1
#define MO_END_LOOP 2

typedef struct mo_table {
    size_t rows;      /* samples */
    size_t signals;   /* columns without time */
    double *time;     /* [rows] */
    double *values;   /* [rows * signals], row-major */
    double *slopes;   /* [rows * signals], d value / d time at each sample (Hermite) */
    size_t segment;   /* cached index of the last segment used */
} mo_table;

/* Parse and validate `size` bytes. `expected_signals` is the number of outputs the FMU was
 * generated for; `derivative[j]` is the signal whose values are the slope of signal j for Hermite
 * interpolation, or -1 for finite-difference slopes (np.gradient, edge_order=1).
 * Returns 0 on success; otherwise nonzero, `table` left empty and `message` filled. */
int mo_table_parse(mo_table *table, const unsigned char *bytes, size_t size,
                   size_t expected_signals, const int *derivative,
                   char *message, size_t message_size);

/* Read a whole file (at most MO_TABLE_MAX_BYTES). Returns 0 on success; the caller frees
 * *bytes with free(). */
int mo_table_read_file(const char *path, unsigned char **bytes, size_t *size,
                       char *message, size_t message_size);

/* Release the table's memory; safe on an empty or already freed table. */
void mo_table_free(mo_table *table);

/* Evaluate every signal at table time `tau` into out[signals]. Before the first sample the
 * first row is held; after the last one the last row is held (MO_END_HOLD) or the table is
 * repeated with period time[rows-1] - time[0] (MO_END_LOOP). */
void mo_table_eval(mo_table *table, double tau, int interpolation, int end_behaviour,
                   double *out);

#endif /* MO_TABLE_H */
