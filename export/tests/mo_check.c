/*
 * mo_check: a host program that drives the FMU's C code without an importer, for sanitizer runs
 * (tests/test_export_sanitize.py compiles it with -fsanitize=address,undefined together with
 * mo_fmi2.c, mo_fmi3.c, mo_model.c, mo_table.c and a generated mo_config.h).
 *
 *   mo_check play <resource_dir>   instantiate through fmi2Instantiate and
 *                                  fmi3InstantiateCoSimulation, step both through the table with
 *                                  every parameter combination, free. Exit 10 if both accepted
 *                                  the table, 20 if both rejected it, 30 if they disagree.
 *   mo_check fuzz <table_file>     parse every prefix of the file and 3000 seeded single/multi-byte
 *                                  mutations with mo_table_parse, evaluating accepted tables.
 *                                  Exit 10.
 * Any memory error or undefined behaviour aborts under the sanitizers instead (exit code 1).
 */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "mo_model.h"

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...)
{
    va_list args;
    (void)env;
    va_start(args, message);
    fprintf(stderr, "[fmi2 %s %d %s] ", name, (int)status, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    fprintf(stderr, "[fmi3 %d %s] %s\n", (int)status, category, message);
}

static const double probe_offsets[] = {-1.0, -1e-9, 0.0, 0.013, 0.5, 0.999, 1.0, 1.5, 2.75, 10.0};

static int play2(const char *dir)
{
    fmi2CallbackFunctions functions = {logger2, calloc, free, NULL, NULL};
    char uri[4096];
    fmi2ValueReference vrs[MO_N_OUTPUTS];
    fmi2Real values[MO_N_OUTPUTS];
    fmi2Integer modes[2];
    const fmi2ValueReference mode_vrs[2] = {MO_VR_END_BEHAVIOUR, MO_VR_INTERPOLATION};
    const fmi2ValueReference offset_vr = MO_VR_TIME_OFFSET;
    int end, interp, k, i;
    snprintf(uri, sizeof uri, "file://%s", dir);
    for (i = 0; i < MO_N_OUTPUTS; i++) vrs[i] = MO_VR_FIRST_OUTPUT + (fmi2ValueReference)i;
    for (end = 1; end <= 2; end++) {
        for (interp = 1; interp <= 2; interp++) {
            fmi2Real offset = 0.25 * (end + interp);
            double t0 = 0.0, t;
            fmi2Component c = fmi2Instantiate("check", fmi2CoSimulation, MO_INSTANTIATION_TOKEN, uri,
                                              &functions, fmi2False, fmi2False);
            if (c == NULL) return 0;
            modes[0] = end;
            modes[1] = interp;
            if (fmi2SetInteger(c, mode_vrs, 2, modes) != fmi2OK) abort();
            if (fmi2SetReal(c, &offset_vr, 1, &offset) != fmi2OK) abort();
            if (fmi2SetupExperiment(c, fmi2False, 0.0, t0, fmi2False, 0.0) != fmi2OK) abort();
            if (fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK) abort();
            t = t0;
            for (k = 0; k < (int)(sizeof probe_offsets / sizeof probe_offsets[0]); k++) {
                const double next = probe_offsets[k] + 3.0;
                if (fmi2DoStep(c, t, next - t, fmi2True) != fmi2OK) abort();
                t = next;
                if (fmi2GetReal(c, vrs, MO_N_OUTPUTS, values) != fmi2OK) abort();
            }
            /* errors must be reported, not crash */
            if (fmi2SetReal(c, &offset_vr, 1, &offset) != fmi2Error) abort();
            if (fmi2GetReal(c, mode_vrs, 1, values) != fmi2Error) abort();
            fmi2Terminate(c);
            fmi2FreeInstance(c);
        }
    }
    return 1;
}

static int play3(const char *dir)
{
    char path[4096];
    fmi3ValueReference vrs[MO_N_OUTPUTS];
    fmi3Float64 values[MO_N_OUTPUTS];
    fmi3Int64 modes[2];
    const fmi3ValueReference mode_vrs[2] = {MO_VR_END_BEHAVIOUR, MO_VR_INTERPOLATION};
    const fmi3ValueReference offset_vr = MO_VR_TIME_OFFSET;
    int end, interp, k, i;
    snprintf(path, sizeof path, "%s/", dir);
    for (i = 0; i < MO_N_OUTPUTS; i++) vrs[i] = MO_VR_FIRST_OUTPUT + (fmi3ValueReference)i;
    for (end = 1; end <= 2; end++) {
        for (interp = 1; interp <= 2; interp++) {
            fmi3Float64 offset = -0.5 * (end + interp);
            fmi3Boolean event, terminate, early;
            fmi3Float64 last, t = -2.0;
            fmi3Instance c = fmi3InstantiateCoSimulation("check", MO_INSTANTIATION_TOKEN, path, fmi3False,
                                                         fmi3False, fmi3False, fmi3False, NULL, 0, NULL,
                                                         logger3, NULL);
            if (c == NULL) return 0;
            modes[0] = end;
            modes[1] = interp;
            if (fmi3SetInt64(c, mode_vrs, 2, modes, 2) != fmi3OK) abort();
            if (fmi3SetFloat64(c, &offset_vr, 1, &offset, 1) != fmi3OK) abort();
            if (fmi3EnterInitializationMode(c, fmi3False, 0.0, t, fmi3False, 0.0) != fmi3OK) abort();
            if (fmi3ExitInitializationMode(c) != fmi3OK) abort();
            for (k = 0; k < (int)(sizeof probe_offsets / sizeof probe_offsets[0]); k++) {
                const double next = probe_offsets[k];
                if (fmi3DoStep(c, t, next - t, fmi3True, &event, &terminate, &early, &last) != fmi3OK) abort();
                t = next;
                if (fmi3GetFloat64(c, vrs, MO_N_OUTPUTS, values, MO_N_OUTPUTS) != fmi3OK) abort();
            }
            if (fmi3GetFloat64(c, vrs, MO_N_OUTPUTS, values, 1) != fmi3Error) abort();
            if (fmi3DoStep(c, t, -1.0, fmi3True, &event, &terminate, &early, &last) != fmi3Error) abort();
            fmi3Terminate(c);
            fmi3FreeInstance(c);
        }
    }
    return 1;
}

static unsigned long lcg_state = 12345u;
static unsigned long lcg(void)
{
    lcg_state = (lcg_state * 1103515245ul + 12345ul) & 0x7fffffffUL;
    return lcg_state;
}

static void try_parse(const unsigned char *bytes, size_t size)
{
    static const int derivative[MO_N_OUTPUTS] = MO_DERIVATIVE_COLUMNS;
    char message[MO_MESSAGE_SIZE];
    double out[MO_N_OUTPUTS];
    mo_table table;
    if (mo_table_parse(&table, bytes, size, MO_N_OUTPUTS, derivative, message, sizeof message) == 0) {
        const double t0 = table.time[0], t1 = table.time[table.rows - 1];
        mo_table_eval(&table, t0 - 1.0, MO_INTERP_HERMITE, MO_END_LOOP, out);
        mo_table_eval(&table, 0.5 * (t0 + t1), MO_INTERP_HERMITE, MO_END_HOLD, out);
        mo_table_eval(&table, t1 + 0.37 * (t1 - t0), MO_INTERP_LINEAR, MO_END_LOOP, out);
        mo_table_eval(&table, t1 + 1.0, MO_INTERP_LINEAR, MO_END_HOLD, out);
        mo_table_free(&table);
    }
    mo_table_free(&table); /* twice: must be harmless */
}

static int fuzz(const char *file)
{
    char message[MO_MESSAGE_SIZE];
    unsigned char *bytes, *copy;
    size_t size, n, k;
    if (mo_table_read_file(file, &bytes, &size, message, sizeof message) != 0) {
        fprintf(stderr, "%s\n", message);
        return 2;
    }
    copy = (unsigned char *)malloc(size + 16);
    if (copy == NULL) return 2;
    for (n = 0; n <= size; n++) {  /* every truncation, in an exactly sized buffer */
        unsigned char *prefix = (unsigned char *)malloc(n > 0 ? n : 1);
        if (prefix == NULL) return 2;
        memcpy(prefix, bytes, n);
        try_parse(prefix, n);
        free(prefix);
    }
    for (k = 0; k < 3000; k++) {
        size_t flips = 1 + lcg() % 4, f;
        memcpy(copy, bytes, size);
        for (f = 0; f < flips; f++) {
            copy[lcg() % size] = (unsigned char)(lcg() & 0xff);
        }
        try_parse(copy, size);
    }
    try_parse(NULL, 0);
    free(copy);
    free(bytes);
    return 10;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "play") == 0) {
        const int ok2 = play2(argv[2]);
        const int ok3 = play3(argv[2]);
        return ok2 && ok3 ? 10 : (!ok2 && !ok3 ? 20 : 30);
    }
    if (argc == 3 && strcmp(argv[1], "fuzz") == 0) {
        return fuzz(argv[2]);
    }
    fprintf(stderr, "usage: mo_check play <resource_dir> | fuzz <table_file>\n");
    return 2;
}
