/* FMPy-style load/unload of the HypersonicLPV FMU's shared library, N times in one process
 * (tests only; issue 6 item 4). Compiled by tests/fmu_threads.rs and scripts/memcheck.sh
 * against the cbindgen-generated HypersonicLPV_fmi2.h.
 *
 * Each cycle: dlopen, dlsym, fmi2Instantiate (with a logger, debug logging on every other
 * cycle), setup + initialization, 20 steps of the Fig. 9 scenario (0.1 rad elevon step,
 * temperature ramp), all outputs read, a saved state taken, serialized, deserialized, restored
 * and freed, one refused call (wrong communication point: fmi2Error, logged), terminate, free,
 * dlclose. Every cycle must give the same outputs, bit for bit, as the first.
 * Prints "unloaded <yes|no>" (whether dlclose really unmapped the library: RTLD_NOLOAD
 * finds it or not; both are allowed by POSIX) and "cycles N ok".
 *
 * usage: dlopen_loop LIB.so RESOURCE_URI GUID N
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "HypersonicLPV_fmi2.h"

#define F(name) typedef __typeof__(name) name##TYPE;
F(fmi2GetVersion) F(fmi2Instantiate) F(fmi2FreeInstance) F(fmi2SetupExperiment)
F(fmi2EnterInitializationMode) F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2GetReal)
F(fmi2SetReal) F(fmi2DoStep) F(fmi2GetFMUstate) F(fmi2SetFMUstate) F(fmi2FreeFMUstate)
F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
#undef F

static int n_logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
  char buf[2048];
  va_list ap;
  va_start(ap, message);
  vsnprintf(buf, sizeof buf, message, ap);
  va_end(ap);
  (void)env; (void)name; (void)status; (void)category;
  n_logged++;
}

#define LOAD(name)                                                            \
  name##TYPE *p_##name = (name##TYPE *)dlsym(lib, #name);                     \
  if (!p_##name) {                                                            \
    fprintf(stderr, "FAIL cycle %d: missing symbol %s\n", cycle, #name);      \
    return 2;                                                                 \
  }

#define CHECK(cond, what)                                                     \
  if (!(cond)) {                                                              \
    fprintf(stderr, "FAIL cycle %d: %s (line %d)\n", cycle, what, __LINE__);  \
    return 3;                                                                 \
  }

#define NOUT 11
#define NSTEPS 20

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: dlopen_loop LIB.so RESOURCE_URI GUID N\n");
    return 1;
  }
  const char *so = argv[1], *uri = argv[2], *guid = argv[3];
  int n = atoi(argv[4]);
  const fmi2ValueReference vr_in[2] = {0, 1};
  const fmi2ValueReference vr_out[NOUT] = {10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20};
  double first[NSTEPS][NOUT];
  int unloaded = -1;
  for (int cycle = 0; cycle < n; cycle++) {
    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      fprintf(stderr, "FAIL cycle %d: dlopen: %s\n", cycle, dlerror());
      return 2;
    }
    LOAD(fmi2GetVersion) LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate)
    LOAD(fmi2GetReal) LOAD(fmi2SetReal) LOAD(fmi2DoStep) LOAD(fmi2GetFMUstate)
    LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize)
    LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)
    CHECK(strcmp(p_fmi2GetVersion(), "2.0") == 0, "fmi2GetVersion");

    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
    char name[32];
    snprintf(name, sizeof name, "cycle%d", cycle);
    fmi2Component c = p_fmi2Instantiate(name, fmi2CoSimulation, guid, uri, &cb, fmi2False,
                                        cycle % 2 ? fmi2True : fmi2False);
    CHECK(c != NULL, "instantiate");
    CHECK(p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
    CHECK(p_fmi2EnterInitializationMode(c) == fmi2OK, "enter init");
    CHECK(p_fmi2ExitInitializationMode(c) == fmi2OK, "exit init");
    const double h = 1e-3;
    fmi2FMUstate saved = NULL;
    for (int k = 0; k < NSTEPS; k++) {
      double t = k * h, v[2] = {500.0 * t, 0.1}, y[NOUT];
      CHECK(p_fmi2SetReal(c, vr_in, 2, v) == fmi2OK, "set inputs");
      CHECK(p_fmi2DoStep(c, t, h, fmi2True) == fmi2OK, "step");
      CHECK(p_fmi2GetReal(c, vr_out, NOUT, y) == fmi2OK, "get outputs");
      for (int j = 0; j < NOUT; j++) {
        CHECK(isfinite(y[j]), "finite output");
        if (cycle == 0)
          first[k][j] = y[j];
        else
          CHECK(memcmp(&first[k][j], &y[j], sizeof(double)) == 0, "same outputs as cycle 0");
      }
      if (k == NSTEPS / 2) CHECK(p_fmi2GetFMUstate(c, &saved) == fmi2OK, "get state");
    }
    /* serialize, deserialize, restore, free both saved states */
    size_t size = 0;
    CHECK(p_fmi2SerializedFMUstateSize(c, saved, &size) == fmi2OK && size > 0, "state size");
    fmi2Byte *bytes = malloc(size);
    CHECK(bytes != NULL, "malloc");
    CHECK(p_fmi2SerializeFMUstate(c, saved, bytes, size) == fmi2OK, "serialize");
    fmi2FMUstate restored = NULL;
    CHECK(p_fmi2DeSerializeFMUstate(c, bytes, size, &restored) == fmi2OK, "deserialize");
    free(bytes);
    CHECK(p_fmi2SetFMUstate(c, restored) == fmi2OK, "set state");
    CHECK(p_fmi2FreeFMUstate(c, &restored) == fmi2OK, "free restored state");
    CHECK(p_fmi2FreeFMUstate(c, &saved) == fmi2OK, "free saved state");
    /* a refused call, logged: communication point far from the FMU time */
    CHECK(p_fmi2DoStep(c, 1000.0, h, fmi2True) == fmi2Error, "wrong communication point refused");
    CHECK(p_fmi2Terminate(c) == fmi2OK, "terminate");
    p_fmi2FreeInstance(c);
    CHECK(dlclose(lib) == 0, "dlclose");
    void *still = dlopen(so, RTLD_NOW | RTLD_NOLOAD);
    if (unloaded < 0) unloaded = still == NULL;
    if (still) dlclose(still);
  }
  printf("unloaded %s\nlogged %d\ncycles %d ok\n", unloaded ? "yes" : "no", n_logged, n);
  return 0;
}
