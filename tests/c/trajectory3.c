/* trajectory.c for FMI 3.0: loads an FMU's FMI 3.0 library, runs the plan read from a file and
 * prints every result as the exact bits of the doubles, so that tests/python/test_platforms.py
 * can compare the x86_64-linux, x86_64-windows (under wine) and aarch64-linux (under qemu)
 * binaries, and the Co-Simulation trajectory with FMI 2.0's (trajectory.c: the same plan lines,
 * the same T lines). Built from this one source for each platform.
 *
 *   trajectory3 <library> <plan>
 *
 * Plan lines (vr = value reference, h = step size), beyond trajectory.c's (inst = cs, set, watch,
 * steps, save, restore, write, read, reset, terminate, each calling the fmi3 function):
 *   cs <token> / me <token>     fmi3InstantiateCoSimulation / ModelExchange   prints I ok|NULL
 *   setup <tolerance> <start>   kept for init (FMI 3.0 has no fmi3SetupExperiment)
 *   init                        fmi3EnterInitializationMode with them         prints S <status>
 *   get <vr>                    fmi3GetFloat64 of one variable      prints G <status> <bits>
 *   roundtrip                   the slot serialized, deserialized into a new FMU state, set,
 *                               and that state freed                          prints S <status>
 *                               (restore and roundtrip of an ME instance read its states anew)
 *   dd <unknown>... / <known>... fmi3GetDirectionalDerivative, one unit seed per known
 *                               prints D <status> <bits of each sensitivity>, per known
 *   events                      Event Mode: fmi3UpdateDiscreteStates until no update is needed,
 *                               fmi3EnterContinuousTimeMode   prints  E <status> <bits of t>
 *   euler <n> <h> / rk4 <n> <h> n integrator steps of the host (ME): per step fmi3SetTime,
 *                               fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives per
 *                               stage, fmi3CompletedIntegratorStep, fmi3GetEventIndicators; a
 *                               changed sign or enterEventMode: fmi3EnterEventMode and events.
 *                               prints T <status> <get status> <bits of t> <watched> <states>
 *                               <event indicators>; stops at the first failed call
 *   log                         fmi3SetDebugLogging on, all categories        prints S <status>
 *   getnull / setnull           fmi3GetFloat64 of the watched into NULL / fmi3SetFloat64 from
 *                               NULL (misuse)                                 prints S <status>
 * Every message the FMU logs is printed as  L <status> <category> <message>. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"
#include "plan_host.h"

#define MAXV 64

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    printf("L %d %s %s\n", status, category, message);
}

static int worse(int a, int b) { return a > b ? a : b; }

/* Value references from text, up to '/' or the end; returns how many, *rest after the '/'. */
static int refs(char *p, fmi3ValueReference *out, char **rest) {
    int n = 0;
    char *end;
    for (;;) {
        while (*p == ' ') p++;
        if (*p == '/') {
            p++;
            break;
        }
        unsigned long v = strtoul(p, &end, 10);
        if (end == p || n == MAXV) break;
        out[n++] = (fmi3ValueReference)v;
        p = end;
    }
    if (rest) *rest = p;
    return n;
}

int main(int argc, char **argv) {
    void *lib = NULL;
    FILE *plan = open_plan(argc, argv, &lib);
    if (!plan) return 2;
    LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3InstantiateModelExchange) LOAD(fmi3FreeInstance)
    LOAD(fmi3EnterInitializationMode) LOAD(fmi3ExitInitializationMode) LOAD(fmi3DoStep)
    LOAD(fmi3GetFloat64) LOAD(fmi3SetFloat64) LOAD(fmi3Terminate) LOAD(fmi3Reset)
    LOAD(fmi3GetFMUState) LOAD(fmi3SetFMUState) LOAD(fmi3FreeFMUState)
    LOAD(fmi3SerializedFMUStateSize) LOAD(fmi3SerializeFMUState) LOAD(fmi3DeserializeFMUState)
    LOAD(fmi3GetDirectionalDerivative) LOAD(fmi3UpdateDiscreteStates)
    LOAD(fmi3EnterContinuousTimeMode) LOAD(fmi3EnterEventMode) LOAD(fmi3SetTime)
    LOAD(fmi3SetContinuousStates) LOAD(fmi3GetContinuousStates)
    LOAD(fmi3GetContinuousStateDerivatives) LOAD(fmi3CompletedIntegratorStep)
    LOAD(fmi3GetEventIndicators) LOAD(fmi3GetNumberOfContinuousStates)
    LOAD(fmi3GetNumberOfEventIndicators) LOAD(fmi3SetDebugLogging)

    fmi3Instance c = NULL;
    fmi3FMUState slot = NULL;
    fmi3ValueReference watch[MAXV];
    int n_watch = 0;
    double t = 0.0, slot_t = 0.0, tol = 0.0;
    int tol_defined = 0;
    /* Model Exchange: the host's states and the event indicators after the last step. */
    size_t nx = 0, nz = 0;
    double x[MAXV], z0[MAXV];
    int me = 0;
    char line[4096], cmd[32], arg[4000];
    while (fgets(line, sizeof line, plan)) {
        arg[0] = 0;
        if (sscanf(line, "%31s %3999[^\n]", cmd, arg) < 1) continue;
        if (!strcmp(cmd, "inst") || !strcmp(cmd, "cs")) {
            c = fmi3InstantiateCoSimulation("trajectory3", arg, NULL, fmi3False, fmi3False,
                                            fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
            printf("I %s\n", c ? "ok" : "NULL");
            if (!c) return 1;
        } else if (!strcmp(cmd, "me")) {
            c = fmi3InstantiateModelExchange("trajectory3", arg, NULL, fmi3False, fmi3False, NULL,
                                             logger);
            me = 1;
            printf("I %s\n", c ? "ok" : "NULL");
            if (!c) return 1;
        } else if (!strcmp(cmd, "set")) {
            unsigned vr;
            char value[64];
            if (sscanf(arg, "%u %63s", &vr, value) != 2) return 3;
            fmi3ValueReference r = vr;
            fmi3Float64 x = strtod(value, NULL);
            printf("S %d\n", fmi3SetFloat64(c, &r, 1, &x, 1));
        } else if (!strcmp(cmd, "get")) {
            unsigned vr;
            if (sscanf(arg, "%u", &vr) != 1) return 3;
            fmi3ValueReference r = vr;
            fmi3Float64 x = 0.0;
            fmi3Status st = fmi3GetFloat64(c, &r, 1, &x, 1);
            printf("G %d %016llx\n", st, bits(x));
        } else if (!strcmp(cmd, "setup")) {
            if (sscanf(arg, "%lf %lf", &tol, &t) != 2) return 3;
            tol_defined = 1;
        } else if (!strcmp(cmd, "init")) {
            printf("S %d\n", fmi3EnterInitializationMode(c, tol_defined, tol, t, fmi3False, 0.0));
        } else if (!strcmp(cmd, "exit")) {
            printf("S %d\n", fmi3ExitInitializationMode(c));
        } else if (!strcmp(cmd, "watch")) {
            n_watch = refs(arg, watch, NULL);
        } else if (!strcmp(cmd, "steps")) {
            int n = 0;
            double h = 0.0;
            if (sscanf(arg, "%d %lf", &n, &h) != 2) return 3;
            for (int i = 0; i < n; i++) {
                fmi3Boolean event = 0, terminate = 0, early = 0;
                fmi3Float64 last = 0.0;
                fmi3Status st = fmi3DoStep(c, t, h, fmi3True, &event, &terminate, &early, &last);
                if (st <= fmi3Warning) t += h;
                double v[MAXV];
                fmi3Status gs = fmi3GetFloat64(c, watch, (size_t)n_watch, v, (size_t)n_watch);
                printf("T %d %d %016llx", st, gs, bits(t));
                for (int k = 0; k < n_watch; k++) printf(" %016llx", bits(v[k]));
                printf("\n");
            }
        } else if (!strcmp(cmd, "save")) {
            printf("S %d\n", fmi3GetFMUState(c, &slot));
            slot_t = t;
        } else if (!strcmp(cmd, "restore")) {
            fmi3Status st = fmi3SetFMUState(c, slot);
            t = slot_t;
            if (me && st == fmi3OK && nx > 0)
                st = worse(fmi3GetContinuousStates(c, x, nx), fmi3GetEventIndicators(c, z0, nz));
            printf("S %d\n", st);
        } else if (!strcmp(cmd, "roundtrip")) {
            size_t size = 0;
            fmi3FMUState copy = NULL;
            fmi3Status st = fmi3SerializedFMUStateSize(c, slot, &size);
            fmi3Byte *blob = malloc(size + 1);
            if (st == fmi3OK) st = fmi3SerializeFMUState(c, slot, blob, size);
            if (st == fmi3OK) st = fmi3DeserializeFMUState(c, blob, size, &copy);
            if (st == fmi3OK) st = fmi3SetFMUState(c, copy);
            if (st == fmi3OK) st = fmi3FreeFMUState(c, &copy);
            free(blob);
            if (st == fmi3OK) t = slot_t;
            if (me && st == fmi3OK && nx > 0)
                st = worse(fmi3GetContinuousStates(c, x, nx), fmi3GetEventIndicators(c, z0, nz));
            printf("S %d\n", st);
        } else if (!strcmp(cmd, "write")) {
            size_t size = 0;
            fmi3Status st = fmi3SerializedFMUStateSize(c, slot, &size);
            fmi3Byte *blob = malloc(size + 1);
            if (st == fmi3OK) st = fmi3SerializeFMUState(c, slot, blob, size);
            if (write_state(arg, slot_t, blob, size)) return 4;
            free(blob);
            printf("S %d\n", st);
        } else if (!strcmp(cmd, "read")) {
            static fmi3Byte blob[1 << 20];
            size_t size = read_state(arg, &slot_t, blob, sizeof blob);
            if (size == (size_t)-1) return 4;
            fmi3Status st = fmi3DeserializeFMUState(c, blob, size, &slot);
            printf("S %d\n", st);
            if (st == fmi3OK) {
                printf("S %d\n", fmi3SetFMUState(c, slot));
                t = slot_t;
            }
        } else if (!strcmp(cmd, "dd")) {
            fmi3ValueReference unknowns[MAXV], knowns[MAXV];
            char *rest;
            int nu = refs(arg, unknowns, &rest), nk = refs(rest, knowns, NULL);
            for (int j = 0; j < nk; j++) {
                double seed[MAXV] = {0}, out[MAXV] = {0};
                seed[j] = 1.0;
                fmi3Status st = fmi3GetDirectionalDerivative(c, unknowns, (size_t)nu, knowns,
                                                             (size_t)nk, seed, (size_t)nk, out,
                                                             (size_t)nu);
                printf("D %d", st);
                for (int k = 0; k < nu; k++) printf(" %016llx", bits(out[k]));
                printf("\n");
            }
        } else if (!strcmp(cmd, "events") || !strcmp(cmd, "euler") || !strcmp(cmd, "rk4")) {
            int n = 0, rk4 = !strcmp(cmd, "rk4");
            double h = 0.0;
            if (strcmp(cmd, "events") && sscanf(arg, "%d %lf", &n, &h) != 2) return 3;
            /* The counts of an ME instance (a CS one has none: these calls are its misuse). */
            fmi3Status st = fmi3OK;
            if (me) st = worse(fmi3GetNumberOfContinuousStates(c, &nx),
                               fmi3GetNumberOfEventIndicators(c, &nz));
            if (nx > MAXV || nz > MAXV) return 3;
            double z[MAXV], k[4][MAXV], y[MAXV];
            int event = !strcmp(cmd, "events");
            for (int i = 0; st <= fmi3Warning && (event || i < n); i++) {
                if (event) {
                    fmi3Boolean again = 1, term, nominals, values, defined;
                    fmi3Float64 next;
                    for (int it = 0; again && st <= fmi3Warning && it < 100; it++)
                        st = worse(st, fmi3UpdateDiscreteStates(c, &again, &term, &nominals,
                                                                &values, &defined, &next));
                    if (st <= fmi3Warning) st = worse(st, fmi3EnterContinuousTimeMode(c));
                    if (st <= fmi3Warning) st = worse(st, fmi3GetContinuousStates(c, x, nx));
                    if (st <= fmi3Warning) st = worse(st, fmi3GetEventIndicators(c, z0, nz));
                    printf("E %d %016llx\n", st, bits(t));
                    event = 0;
                    if (i >= n) break;
                }
                /* One step from (t, x): explicit Euler or the classical Runge-Kutta. */
                static const double at[4] = {0.0, 0.5, 0.5, 1.0}, weight[4] = {1, 2, 2, 1};
                int stages = rk4 ? 4 : 1;
                for (int s = 0; s < stages && st <= fmi3Warning; s++) {
                    for (size_t j = 0; j < nx; j++)
                        y[j] = s == 0 ? x[j] : x[j] + at[s] * h * k[s - 1][j];
                    st = worse(st, fmi3SetTime(c, t + at[s] * h));
                    if (st <= fmi3Warning) st = worse(st, fmi3SetContinuousStates(c, y, nx));
                    if (st <= fmi3Warning)
                        st = worse(st, fmi3GetContinuousStateDerivatives(c, k[s], nx));
                }
                if (st <= fmi3Warning) {
                    for (size_t j = 0; j < nx; j++) {
                        double sum = 0.0;
                        for (int s = 0; s < stages; s++)
                            sum += (rk4 ? weight[s] / 6.0 : 1.0) * k[s][j];
                        x[j] += h * sum;
                    }
                    t += h;
                    st = worse(st, fmi3SetTime(c, t));
                }
                if (st <= fmi3Warning) st = worse(st, fmi3SetContinuousStates(c, x, nx));
                fmi3Boolean enter = 0, terminate = 0;
                if (st <= fmi3Warning)
                    st = worse(st, fmi3CompletedIntegratorStep(c, fmi3True, &enter, &terminate));
                if (st <= fmi3Warning) st = worse(st, fmi3GetEventIndicators(c, z, nz));
                double v[MAXV];
                fmi3Status gs = fmi3GetFloat64(c, watch, (size_t)n_watch, v, (size_t)n_watch);
                printf("T %d %d %016llx", st, gs, bits(t));
                for (int j = 0; j < n_watch; j++) printf(" %016llx", bits(v[j]));
                for (size_t j = 0; j < nx; j++) printf(" %016llx", bits(x[j]));
                for (size_t j = 0; j < nz; j++) printf(" %016llx", bits(z[j]));
                printf("\n");
                for (size_t j = 0; j < nz; j++) event |= (z[j] > 0) != (z0[j] > 0);
                memcpy(z0, z, sizeof z[0] * nz);
                if (st <= fmi3Warning && (enter || event)) {
                    st = worse(st, fmi3EnterEventMode(c));
                    event = 1;
                }
            }
        } else if (!strcmp(cmd, "log")) {
            printf("S %d\n", fmi3SetDebugLogging(c, fmi3True, 0, NULL));
        } else if (!strcmp(cmd, "getnull")) {
            printf("S %d\n", fmi3GetFloat64(c, watch, (size_t)n_watch, NULL, (size_t)n_watch));
        } else if (!strcmp(cmd, "setnull")) {
            fmi3Float64 x = 1.0;
            printf("S %d\n", fmi3SetFloat64(c, NULL, 1, &x, 1));
        } else if (!strcmp(cmd, "reset")) {
            printf("S %d\n", fmi3Reset(c));
            t = 0.0;
            tol_defined = 0;
        } else if (!strcmp(cmd, "terminate")) {
            printf("S %d\n", fmi3Terminate(c));
        } else {
            printf("unknown command %s\n", cmd);
            return 3;
        }
        fflush(stdout);
    }
    fclose(plan);
    if (slot) fmi3FreeFMUState(c, &slot);
    fmi3FreeInstance(c);
    dlclose(lib);
    printf("END\n");
    return 0;
}
