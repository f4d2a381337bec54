/* A scripted C host for comparing platforms: loads an FMU's library, runs the plan read from a
 * file, and prints every result as the exact bits of the doubles, so that the outputs of the
 * linux64, win64 (under wine) and aarch64 (under qemu) binaries can be compared by
 * tests/python/test_platforms.py. Built from this one source for each platform.
 *
 *   trajectory <library> <plan>
 *
 * Plan lines (one command each; vr = value reference, h = step size):
 *   inst <guid>                 fmi2Instantiate (Co-Simulation, no logging)
 *   set <vr> <value|nan|inf>    fmi2SetReal of one variable           prints  S <status>
 *   setup <tolerance> <start>   fmi2SetupExperiment (tolerance defined, no stop time)
 *   init / exit                 fmi2Enter/ExitInitializationMode      prints  S <status>
 *   watch <vr>...               the variables printed after each step
 *   steps <n> <h>               n fmi2DoStep of h from the current time, each printing
 *                               T <status> <bits of t> <bits of each watched value>
 *   save / restore              fmi2GetFMUstate / fmi2SetFMUstate of one slot, with the time
 *   write <file> / read <file>  serialize the slot (and the time) to a file / deserialize and set it
 *   reset / terminate           fmi2Reset (time back to 0) / fmi2Terminate   prints  S <status>
 * Every message the FMU logs is printed as  L <status> <category> <message>. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "plan_host.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[4096];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    (void)env;
    (void)name;
    printf("L %d %s %s\n", status, category, text);
}

int main(int argc, char **argv) {
    void *lib = NULL;
    FILE *plan = open_plan(argc, argv, &lib);
    if (!plan) return 2;
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep)
    LOAD(fmi2GetReal) LOAD(fmi2SetReal) LOAD(fmi2Terminate) LOAD(fmi2Reset)
    LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2SerializedFMUstateSize)
    LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = NULL;
    fmi2FMUstate slot = NULL;
    fmi2ValueReference watch[64];
    int n_watch = 0;
    double t = 0.0, slot_t = 0.0;
    char line[4096], cmd[32], arg[4000];
    while (fgets(line, sizeof line, plan)) {
        arg[0] = 0;
        if (sscanf(line, "%31s %3999[^\n]", cmd, arg) < 1) continue;
        if (!strcmp(cmd, "inst")) {
            c = fmi2Instantiate("trajectory", fmi2CoSimulation, arg, NULL, &cb, fmi2False, fmi2False);
            printf("I %s\n", c ? "ok" : "NULL");
            if (!c) return 1;
        } else if (!strcmp(cmd, "set")) {
            unsigned vr;
            char value[64];
            if (sscanf(arg, "%u %63s", &vr, value) != 2) return 3;
            fmi2ValueReference r = vr;
            fmi2Real x = strtod(value, NULL);
            printf("S %d\n", fmi2SetReal(c, &r, 1, &x));
        } else if (!strcmp(cmd, "setup")) {
            double tol = 0.0, start = 0.0;
            if (sscanf(arg, "%lf %lf", &tol, &start) != 2) return 3;
            t = start;
            printf("S %d\n", fmi2SetupExperiment(c, fmi2True, tol, start, fmi2False, 0.0));
        } else if (!strcmp(cmd, "init")) {
            printf("S %d\n", fmi2EnterInitializationMode(c));
        } else if (!strcmp(cmd, "exit")) {
            printf("S %d\n", fmi2ExitInitializationMode(c));
        } else if (!strcmp(cmd, "watch")) {
            char *p = arg, *end;
            n_watch = 0;
            for (unsigned long v = strtoul(p, &end, 10); end != p && n_watch < 64;
                 p = end, v = strtoul(p, &end, 10))
                watch[n_watch++] = (fmi2ValueReference)v;
        } else if (!strcmp(cmd, "steps")) {
            int n = 0;
            double h = 0.0;
            if (sscanf(arg, "%d %lf", &n, &h) != 2) return 3;
            for (int i = 0; i < n; i++) {
                fmi2Status st = fmi2DoStep(c, t, h, fmi2True);
                if (st <= fmi2Warning) t += h;
                double v[64];
                fmi2Status gs = fmi2GetReal(c, watch, (size_t)n_watch, v);
                printf("T %d %d %016llx", st, gs, bits(t));
                for (int k = 0; k < n_watch; k++) printf(" %016llx", bits(v[k]));
                printf("\n");
            }
        } else if (!strcmp(cmd, "save")) {
            printf("S %d\n", fmi2GetFMUstate(c, &slot));
            slot_t = t;
        } else if (!strcmp(cmd, "restore")) {
            printf("S %d\n", fmi2SetFMUstate(c, slot));
            t = slot_t;
        } else if (!strcmp(cmd, "write")) {
            size_t size = 0;
            fmi2Status st = fmi2SerializedFMUstateSize(c, slot, &size);
            fmi2Byte *blob = malloc(size + 1);
            if (st == fmi2OK) st = fmi2SerializeFMUstate(c, slot, blob, size);
            if (write_state(arg, slot_t, blob, size)) return 4;
            free(blob);
            printf("S %d\n", st);
        } else if (!strcmp(cmd, "read")) {
            static fmi2Byte blob[1 << 20];
            size_t size = read_state(arg, &slot_t, blob, sizeof blob);
            if (size == (size_t)-1) return 4;
            fmi2Status st = fmi2DeSerializeFMUstate(c, blob, size, &slot);
            printf("S %d\n", st);
            if (st == fmi2OK) {
                printf("S %d\n", fmi2SetFMUstate(c, slot));
                t = slot_t;
            }
        } else if (!strcmp(cmd, "reset")) {
            printf("S %d\n", fmi2Reset(c));
            t = 0.0;
        } else if (!strcmp(cmd, "terminate")) {
            printf("S %d\n", fmi2Terminate(c));
        } else {
            printf("unknown command %s\n", cmd);
            return 3;
        }
        fflush(stdout);
    }
    fclose(plan);
    fmi2FreeInstance(c);
    dlclose(lib);
    printf("END\n");
    return 0;
}
