#ifndef FMUFUZZ_HARNESS_H
#define FMUFUZZ_HARNESS_H

#include "common.h"

/* `cycles` times for each spec: instantiate, initialize, `steps` steps,
 * get every value, get/serialize/deserialize/set/free FMU states, one error,
 * reset, run again, terminate, free. Exit status 0 when all went as expected. */
int mode_cycles(const Lib *L, const Spec *specs, int nspecs, int cycles, int steps);

/* For each spec: `ninst` instances run one after another, then the same
 * `ninst` spread over `nthreads` threads stepping at once; the outputs after
 * every step must be bit-identical. Prints one JSON line per spec. */
int mode_threads(const Lib *L, const Spec *specs, int nspecs, int ninst, int nthreads, int steps);

/* Runs `before` steps, serializes the state to blob_path, runs `after` more
 * steps and writes their outputs (hex bits, one row per step) to rows_path. */
int mode_save(const Lib *L, const Spec *sp, const char *blob_path, const char *rows_path, int before, int after);
/* A fresh instance restores blob_path and writes `after` rows the same way. */
int mode_load(const Lib *L, const Spec *sp, const char *blob_path, const char *rows_path, int after);

/* One step of size h from t = 0 after a default initialization, killed
 * (exit status 3) if it takes longer than `seconds`. */
int mode_step(const Lib *L, const Spec *sp, double h, int seconds);

#endif
