/* Interface between the shared FMI 2.0 Co-Simulation glue (fmi2_glue.c) and one model file.
 *
 * Call order (enforced by the glue's state machine, not by the model):
 *   instantiate -> [set parameters/inputs] -> model_initialize (at exitInitializationMode,
 *   and when outputs are read in initialization mode) -> (set inputs -> model_do_step ->
 *   model_update_outputs)* -> free.
 *
 * The model keeps all its data in `ModelData` (no pointers inside, no globals), so the glue can
 * snapshot an instance with memcpy for get/set FMU state.
 * Model functions return 0 on success; on failure they have logged why via model_log().
 */
#ifndef MODEL_H
#define MODEL_H

#include <stddef.h>
#include "model_vars.h"

typedef struct {
    double r[N_REAL + 1];
    int i[N_INTEGER + 1];
    int b[N_BOOLEAN + 1];
} Vars;

typedef struct ModelData ModelData;
typedef struct ModelEnv ModelEnv; /* the glue's instance; only used for logging */

enum { MODEL_LOG_INFO = 0, MODEL_LOG_WARNING = 1, MODEL_LOG_ERROR = 2 };

void model_log(const ModelEnv *env, int level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

size_t model_data_size(void);

/* Validate parameters, derive constants, set the initial state and compute outputs. */
int model_initialize(ModelData *m, Vars *v, const ModelEnv *env);

/* Advance from t to t + h (h > 0), then leave outputs to model_update_outputs. */
int model_do_step(ModelData *m, Vars *v, double t, double h, const ModelEnv *env);

/* Recompute outputs from the current state and inputs. */
int model_update_outputs(ModelData *m, Vars *v, const ModelEnv *env);

#endif
