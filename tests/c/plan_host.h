/* What the plan-driven hosts tests/c/trajectory.c (FMI 2.0) and trajectory3.c (FMI 3.0) share:
 * opening the library and the plan, loading functions, printing doubles as their bits, and the
 * file format of a serialized FMU state (the time, then the state's bytes). */
#ifndef TVFMU_PLAN_HOST_H
#define TVFMU_PLAN_HOST_H
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* `name` from the library `lib` as a `nameTYPE *` (the standard's function types), or main
 * returns 2. */
#define LOAD(name)                                                     \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name);                \
    if (!name) {                                                       \
        printf("missing %s\n", #name);                                 \
        return 2;                                                      \
    }

static unsigned long long bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return (unsigned long long)u;
}

/* `<program> <library> <plan>`: the library loaded and the plan opened, else NULL (said why). */
static FILE *open_plan(int argc, char **argv, void **lib) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s <library> <plan>\n", argv[0]);
        return NULL;
    }
    *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!*lib) {
        printf("dlopen %s: %s\n", argv[1], dlerror());
        return NULL;
    }
    FILE *plan = fopen(argv[2], "r");
    if (!plan) printf("cannot open %s\n", argv[2]);
    return plan;
}

/* A serialized FMU state and its time to `path`; 0, or -1 if the file cannot be written. */
static int write_state(const char *path, double t, const void *blob, size_t size) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    int ok = fwrite(&t, sizeof t, 1, f) == 1 && fwrite(blob, 1, size, f) == size;
    return fclose(f) == 0 && ok ? 0 : -1;
}

/* What write_state wrote: the time to *t, the state into blob (at most cap bytes); its size,
 * or (size_t)-1 if the file cannot be read. */
static size_t read_state(const char *path, double *t, void *blob, size_t cap) {
    FILE *f = fopen(path, "rb");
    if (!f) return (size_t)-1;
    size_t size = fread(t, sizeof *t, 1, f) == 1 ? fread(blob, 1, cap, f) : (size_t)-1;
    fclose(f);
    return size;
}
#endif
