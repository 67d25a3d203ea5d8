/* Noop: an FMU that does nothing but copy its input to its output.
 * Built from the same glue as the vehicle model, it measures the cost of the FMI calls alone.
 */
#include "model.h"

struct ModelData {
    double unused;
};

size_t model_data_size(void) { return sizeof(struct ModelData); }

int model_initialize(ModelData *m, Vars *v, const ModelEnv *env) {
    (void)m;
    (void)env;
    v->r[VR_y] = v->r[VR_u];
    return 0;
}

int model_do_step(ModelData *m, Vars *v, double t, double h, const ModelEnv *env) {
    (void)m;
    (void)v;
    (void)t;
    (void)h;
    (void)env;
    return 0;
}

int model_update_outputs(ModelData *m, Vars *v, const ModelEnv *env) {
    (void)m;
    (void)env;
    v->r[VR_y] = v->r[VR_u];
    return 0;
}
