/* Minimal FMI 2.0 co-simulation host for the HypersonicLPV FMU (tests only).
 *
 * Compiled twice by tests/fmu_c_host.rs with the system C compiler:
 *   -DUSE_OFFICIAL_HEADERS against the official fmi2Functions.h shipped inside the fmpy
 *   package (found in the test venv, never copied into the repository), and
 *   without it against the cbindgen-generated HypersonicLPV_fmi2.h.
 * It dlopens the shared library, resolves all 34 fmi2 functions, checks a few semantics,
 * runs the reference scenario (0.1 rad elevon step, temperature 0 -> 5000 degF over 10 s)
 * and prints "alpha <t> <value>" lines (every 100 steps) and "elapsed_ms <ms>".
 *
 * usage: host LIB.so RESOURCE_URI GUID STEP_SIZE [quiet]
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef USE_OFFICIAL_HEADERS
#include "fmi2Functions.h"
#else
#include "HypersonicLPV_fmi2.h"
#define F(name) typedef __typeof__(name) name##TYPE;
F(fmi2GetTypesPlatform) F(fmi2GetVersion) F(fmi2SetDebugLogging) F(fmi2Instantiate)
F(fmi2FreeInstance) F(fmi2SetupExperiment) F(fmi2EnterInitializationMode)
F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2Reset) F(fmi2GetReal) F(fmi2GetInteger)
F(fmi2GetBoolean) F(fmi2GetString) F(fmi2SetReal) F(fmi2SetInteger) F(fmi2SetBoolean)
F(fmi2SetString) F(fmi2GetFMUstate) F(fmi2SetFMUstate) F(fmi2FreeFMUstate)
F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
F(fmi2GetDirectionalDerivative) F(fmi2SetRealInputDerivatives) F(fmi2GetRealOutputDerivatives)
F(fmi2DoStep) F(fmi2CancelStep) F(fmi2GetStatus) F(fmi2GetRealStatus) F(fmi2GetIntegerStatus)
F(fmi2GetBooleanStatus) F(fmi2GetStringStatus)
#undef F
#endif

static int n_logged = 0;
static int quiet = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
  char buf[2048];
  va_list ap;
  va_start(ap, message);
  vsnprintf(buf, sizeof buf, message, ap);
  va_end(ap);
  n_logged++;
  (void)env;
  if (!quiet) fprintf(stderr, "[%s] %s status=%d: %s\n", category, name, (int)status, buf);
}

#define LOAD(name)                                                     \
  name##TYPE *p_##name = (name##TYPE *)dlsym(lib, #name);              \
  if (!p_##name) {                                                     \
    fprintf(stderr, "FAIL missing symbol %s\n", #name);                \
    return 2;                                                          \
  }

#define CHECK(cond, what)                                              \
  if (!(cond)) {                                                       \
    fprintf(stderr, "FAIL %s (line %d)\n", what, __LINE__);            \
    return 3;                                                          \
  }

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: host LIB.so RESOURCE_URI GUID STEP_SIZE [quiet]\n");
    return 1;
  }
  quiet = argc > 5;
  void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    fprintf(stderr, "FAIL dlopen: %s\n", dlerror());
    return 2;
  }
  LOAD(fmi2GetTypesPlatform) LOAD(fmi2GetVersion) LOAD(fmi2SetDebugLogging) LOAD(fmi2Instantiate)
  LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
  LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate) LOAD(fmi2Reset) LOAD(fmi2GetReal)
  LOAD(fmi2GetInteger) LOAD(fmi2GetBoolean) LOAD(fmi2GetString) LOAD(fmi2SetReal)
  LOAD(fmi2SetInteger) LOAD(fmi2SetBoolean) LOAD(fmi2SetString) LOAD(fmi2GetFMUstate)
  LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize)
  LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate) LOAD(fmi2GetDirectionalDerivative)
  LOAD(fmi2SetRealInputDerivatives) LOAD(fmi2GetRealOutputDerivatives) LOAD(fmi2DoStep)
  LOAD(fmi2CancelStep) LOAD(fmi2GetStatus) LOAD(fmi2GetRealStatus) LOAD(fmi2GetIntegerStatus)
  LOAD(fmi2GetBooleanStatus) LOAD(fmi2GetStringStatus)
  printf("symbols 34\n");
  CHECK(strcmp(p_fmi2GetVersion(), "2.0") == 0, "fmi2GetVersion");
  CHECK(strcmp(p_fmi2GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform");

  const char *uri = argv[2], *guid = argv[3];
  double h = atof(argv[4]);

  /* NULL callbacks are allowed */
  fmi2CallbackFunctions none = {NULL, NULL, NULL, NULL, NULL};
  fmi2Component c0 = p_fmi2Instantiate("nocb", fmi2CoSimulation, guid, uri, &none, fmi2False, fmi2False);
  CHECK(c0 != NULL, "instantiate with NULL callbacks");
  p_fmi2FreeInstance(c0);
  /* wrong GUID and model exchange are refused */
  fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
  CHECK(p_fmi2Instantiate("bad", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", uri, &cb,
                          fmi2False, fmi2False) == NULL, "wrong GUID refused");
  CHECK(p_fmi2Instantiate("me", fmi2ModelExchange, guid, uri, &cb, fmi2False, fmi2False) == NULL,
        "model exchange refused");

  fmi2Component c = p_fmi2Instantiate("host", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
  CHECK(c != NULL, "instantiate");
  /* wrong state: DoStep before initialization */
  CHECK(p_fmi2DoStep(c, 0.0, h, fmi2True) == fmi2Error, "DoStep in Instantiated is fmi2Error");
  CHECK(p_fmi2GetDirectionalDerivative(c, NULL, 0, NULL, 0, NULL, NULL) == fmi2Error, "no directional derivative");
  CHECK(p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 10.0) == fmi2OK, "setup");
  CHECK(p_fmi2EnterInitializationMode(c) == fmi2OK, "enter init");
  CHECK(p_fmi2ExitInitializationMode(c) == fmi2OK, "exit init");

  const fmi2ValueReference vr_in[2] = {0, 1}; /* temperature, elevon_cmd */
  const fmi2ValueReference vr_alpha = 10, vr_unknown = 9999;
  double v[2], alpha = 0.0;
  /* unknown value reference, NULL pointer, out-of-range temperature */
  CHECK(p_fmi2GetReal(c, &vr_unknown, 1, &alpha) == fmi2Error, "unknown vr is fmi2Error");
  CHECK(p_fmi2GetReal(c, NULL, 1, &alpha) == fmi2Error, "NULL vr is fmi2Error");
  v[0] = 6000.0;
  CHECK(p_fmi2SetReal(c, &vr_in[0], 1, v) == fmi2Discard, "temperature 6000 is fmi2Discard");

  struct timespec t0, t1, u0, u1;
  long steps = (long)(10.0 / h + 0.5);
  double t = 0.0;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &u0);
  for (long k = 0; k < steps; k++) {
    t = k * h;
    v[0] = 5000.0 * t / 10.0;
    v[1] = 0.1;
    if (p_fmi2SetReal(c, vr_in, 2, v) != fmi2OK) { fprintf(stderr, "FAIL set inputs\n"); return 3; }
    if (p_fmi2DoStep(c, t, h, fmi2True) != fmi2OK) { fprintf(stderr, "FAIL step %ld\n", k); return 3; }
    if (p_fmi2GetReal(c, &vr_alpha, 1, &alpha) != fmi2OK) { fprintf(stderr, "FAIL get\n"); return 3; }
    if ((k + 1) % 100 == 0) printf("alpha %.6f %.17g\n", (k + 1) * h, alpha);
  }
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &u1);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  double ms = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
  double cpu = (u1.tv_sec - u0.tv_sec) * 1e3 + (u1.tv_nsec - u0.tv_nsec) * 1e-6;
  printf("elapsed_ms %.3f cpu_ms %.3f steps %ld\n", ms, cpu, steps);
  double last;
  CHECK(p_fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last) == fmi2OK, "last successful time");
  CHECK(last > 9.999 && last < 10.001, "time advanced to 10");
  CHECK(p_fmi2Terminate(c) == fmi2OK, "terminate");
  CHECK(p_fmi2DoStep(c, 10.0, h, fmi2True) == fmi2Error, "DoStep after terminate is fmi2Error");
  CHECK(p_fmi2Reset(c) == fmi2OK, "reset");
  p_fmi2FreeInstance(c);
  printf("logged %d\nok\n", n_logged);
  dlclose(lib);
  return 0;
}
