/* dlopen & co. on Windows, so that the POSIX test hosts (host.c, trajectory.c) build unchanged
 * with mingw-w64: `-I tests/c/win` puts this file in front of the (absent) system one. */
#ifndef TVFMU_WIN_DLFCN_H
#define TVFMU_WIN_DLFCN_H
#include <stdio.h>
#include <windows.h>

#define RTLD_NOW 2
#define RTLD_LOCAL 0

static char tvfmu_dlerror_text[64];

static void *dlopen(const char *path, int flags) {
    (void)flags;
    return (void *)LoadLibraryA(path);
}

static void *dlsym(void *lib, const char *name) {
    return (void *)GetProcAddress((HMODULE)lib, name);
}

static int dlclose(void *lib) { return FreeLibrary((HMODULE)lib) ? 0 : -1; }

static const char *dlerror(void) {
    snprintf(tvfmu_dlerror_text, sizeof tvfmu_dlerror_text, "Windows error %lu",
             (unsigned long)GetLastError());
    return tvfmu_dlerror_text;
}
#endif
