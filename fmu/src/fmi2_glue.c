/* Shared FMI 2.0 Co-Simulation glue: state machine, variable access, FMU state, logging.
 *
 * In the pattern of the FMI Reference FMUs: this file knows nothing about the physics; each
 * model file implements model.h. Every FMI status check happens in check_call() (call order)
 * and check_vr() (value references / causality) below.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT_MODE = 1 << 1,
    ST_STEP_COMPLETE = 1 << 2,
    ST_TERMINATED = 1 << 3,
    ST_ERROR = 1 << 4
} State;

#define ST_ANY_ALIVE (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED)

struct ModelEnv {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *name;
    int log_on;
};

typedef struct {
    /* everything below `snap` is copied by get/set FMU state */
    struct ModelEnv e;
    State state;
    double start_time;
    double time;
    int outputs_dirty;
    int initialized; /* model_initialize succeeded at least once since instantiate/reset */
    Vars vars;
    /* ModelData follows, aligned */
} Instance;

typedef struct {
    size_t size;
    State state;
    double time;
    int outputs_dirty;
    int initialized;
    Vars vars;
} SnapHeader;

static size_t data_offset(void) { return (sizeof(Instance) + 15u) & ~(size_t)15u; }
static size_t snap_offset(void) { return (sizeof(SnapHeader) + 15u) & ~(size_t)15u; }
static ModelData *model_data(Instance *c) { return (ModelData *)((char *)c + data_offset()); }

void model_log(const ModelEnv *env, int level, const char *fmt, ...) {
    if (!env || !env->logger) return;
    if (level == MODEL_LOG_INFO && !env->log_on) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    fmi2Status st = level == MODEL_LOG_ERROR ? fmi2Error : level == MODEL_LOG_WARNING ? fmi2Warning : fmi2OK;
    const char *cat = level == MODEL_LOG_ERROR ? "logStatusError" : level == MODEL_LOG_WARNING ? "logStatusWarning" : "logAll";
    /* the message goes through "%s" so that '%' in it is never interpreted twice */
    env->logger(env->env, env->name, st, cat, "%s", buf);
}

/* Single place for call-order checks: logs and returns 0 if `fn` is not allowed now. */
static int check_call(Instance *c, unsigned allowed, const char *fn) {
    if (!c) return 0;
    if (!(c->state & allowed)) {
        model_log(&c->e, MODEL_LOG_ERROR, "%s: not allowed in the current state (%d)", fn, (int)c->state);
        return 0;
    }
    return 1;
}

static fmi2Status fail(Instance *c, fmi2Status st) {
    if (st >= fmi2Error && c) c->state = ST_ERROR;
    return st;
}

static void reset_vars(Instance *c) {
    for (int k = 0; k < N_REAL; k++) c->vars.r[k] = REAL_START[k];
    for (int k = 0; k < N_INTEGER; k++) c->vars.i[k] = INTEGER_START[k];
    for (int k = 0; k < N_BOOLEAN; k++) c->vars.b[k] = BOOLEAN_START[k];
    c->outputs_dirty = 1;
    c->initialized = 0;
}

/* Value-reference check for set/get: range and (for set) causality and state. */
static int check_vr(Instance *c, fmi2ValueReference vr, int n, const unsigned char *caus, const char *const *names,
                    int setting, const char *fn) {
    if ((int)vr >= n) {
        model_log(&c->e, MODEL_LOG_ERROR, "%s: unknown value reference %u", fn, (unsigned)vr);
        return 0;
    }
    if (setting) {
        if (caus[vr] == CAUS_OUTPUT) {
            model_log(&c->e, MODEL_LOG_ERROR, "%s: %s is an output and cannot be set", fn, names[vr]);
            return 0;
        }
        if (caus[vr] == CAUS_PARAMETER && !(c->state & (ST_INSTANTIATED | ST_INIT_MODE))) {
            model_log(&c->e, MODEL_LOG_ERROR, "%s: parameter %s is fixed after initialization", fn, names[vr]);
            return 0;
        }
    }
    return 1;
}

static fmi2Status refresh_outputs(Instance *c, const char *fn) {
    if (!c->outputs_dirty) return fmi2OK;
    int rc;
    if (c->state & ST_INIT_MODE) {
        rc = model_initialize(model_data(c), &c->vars, &c->e);
        if (rc == 0) c->initialized = 1;
    } else if (c->initialized) {
        rc = model_update_outputs(model_data(c), &c->vars, &c->e);
    } else {
        return fmi2OK; /* before initialization outputs hold their start values */
    }
    if (rc != 0) {
        model_log(&c->e, MODEL_LOG_ERROR, "%s: computing outputs failed", fn);
        return fmi2Error;
    }
    c->outputs_dirty = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    (void)n;
    (void)cats;
    c->e.log_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resourceLocation,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)resourceLocation;
    (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (!name || !name[0]) name = "?";
    if (type != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: %s supports Co-Simulation only", MODEL_IDENTIFIER);
        return NULL;
    }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: GUID %s does not match %s", guid ? guid : "(null)", MODEL_GUID);
        return NULL;
    }
    Instance *c = (Instance *)calloc(1, data_offset() + model_data_size());
    if (!c) return NULL;
    c->e.logger = cb->logger;
    c->e.env = cb->componentEnvironment;
    c->e.log_on = loggingOn ? 1 : 0;
    c->e.name = (char *)malloc(strlen(name) + 1);
    if (!c->e.name) {
        free(c);
        return NULL;
    }
    strcpy(c->e.name, name);
    c->state = ST_INSTANTIATED;
    reset_vars(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return;
    free(c->e.name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!check_call(c, ST_INSTANTIATED, "fmi2SetupExperiment")) return fail(c, fmi2Error);
    if (!isfinite(startTime)) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetupExperiment: startTime is not finite");
        return fmi2Error;
    }
    c->start_time = startTime;
    c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_INSTANTIATED, "fmi2EnterInitializationMode")) return fail(c, fmi2Error);
    c->state = ST_INIT_MODE;
    c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_INIT_MODE, "fmi2ExitInitializationMode")) return fail(c, fmi2Error);
    if (model_initialize(model_data(c), &c->vars, &c->e) != 0) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2ExitInitializationMode: initialization failed (see previous messages)");
        return fail(c, fmi2Error);
    }
    c->initialized = 1;
    c->outputs_dirty = 0;
    c->state = ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_STEP_COMPLETE | ST_ERROR, "fmi2Terminate")) return fail(c, fmi2Error);
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_ANY_ALIVE | ST_ERROR, "fmi2Reset")) return fmi2Error;
    memset(model_data(c), 0, model_data_size());
    reset_vars(c);
    c->time = c->start_time = 0.0;
    c->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ get / set */

#define GETTABLE (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED | ST_ERROR)
#define SETTABLE (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE)

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, GETTABLE, "fmi2GetReal")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    if (!(c->state & ST_ERROR) && refresh_outputs(c, "fmi2GetReal") != fmi2OK) return fail(c, fmi2Error);
    for (size_t k = 0; k < nvr; k++) {
        if (!check_vr(c, vr[k], N_REAL, REAL_CAUSALITY, REAL_NAME, 0, "fmi2GetReal")) return fmi2Error;
        value[k] = c->vars.r[vr[k]] * REAL_SCALE[vr[k]]; /* interface units (1 for the project's FMU) */
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, GETTABLE, "fmi2GetInteger")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    if (!(c->state & ST_ERROR) && refresh_outputs(c, "fmi2GetInteger") != fmi2OK) return fail(c, fmi2Error);
    for (size_t k = 0; k < nvr; k++) {
        if (!check_vr(c, vr[k], N_INTEGER, INTEGER_CAUSALITY, INTEGER_NAME, 0, "fmi2GetInteger")) return fmi2Error;
        value[k] = c->vars.i[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, GETTABLE, "fmi2GetBoolean")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    if (!(c->state & ST_ERROR) && refresh_outputs(c, "fmi2GetBoolean") != fmi2OK) return fail(c, fmi2Error);
    for (size_t k = 0; k < nvr; k++) {
        if (!check_vr(c, vr[k], N_BOOLEAN, BOOLEAN_CAUSALITY, BOOLEAN_NAME, 0, "fmi2GetBoolean")) return fmi2Error;
        value[k] = c->vars.b[vr[k]] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!check_call(c, GETTABLE, "fmi2GetString")) return fmi2Error;
    if (nvr > 0) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2GetString: the model has no string variables");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, SETTABLE, "fmi2SetReal")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    /* validate all first, so that a rejected call changes nothing */
    for (size_t k = 0; k < nvr; k++) {
        if (!check_vr(c, vr[k], N_REAL, REAL_CAUSALITY, REAL_NAME, 1, "fmi2SetReal")) return fmi2Error;
        double x = value[k] / REAL_SCALE[vr[k]]; /* the model's (SI) units */
        if (!isfinite(x)) {
            model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetReal: %s = %g rejected (not finite)", REAL_NAME[vr[k]], x);
            return fmi2Error;
        }
        if (x < REAL_MIN[vr[k]] || x > REAL_MAX[vr[k]]) {
            model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetReal: %s = %g rejected (allowed range [%g, %g])",
                      REAL_NAME[vr[k]], x, REAL_MIN[vr[k]], REAL_MAX[vr[k]]);
            return fmi2Error;
        }
    }
    for (size_t k = 0; k < nvr; k++) c->vars.r[vr[k]] = value[k] / REAL_SCALE[vr[k]];
    if (nvr > 0) c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, SETTABLE, "fmi2SetInteger")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        if (!check_vr(c, vr[k], N_INTEGER, INTEGER_CAUSALITY, INTEGER_NAME, 1, "fmi2SetInteger")) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) c->vars.i[vr[k]] = value[k];
    if (nvr > 0) c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, SETTABLE, "fmi2SetBoolean")) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        if (!check_vr(c, vr[k], N_BOOLEAN, BOOLEAN_CAUSALITY, BOOLEAN_NAME, 1, "fmi2SetBoolean")) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) c->vars.b[vr[k]] = value[k] ? 1 : 0;
    if (nvr > 0) c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!check_call(c, SETTABLE, "fmi2SetString")) return fmi2Error;
    if (nvr > 0) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetString: the model has no string variables");
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU state */

static size_t snap_size(void) { return snap_offset() + model_data_size(); }

static void snap_take(const Instance *c, unsigned char *buf) {
    SnapHeader h;
    memset(&h, 0, sizeof h);
    h.size = snap_size();
    h.state = c->state;
    h.time = c->time;
    h.outputs_dirty = c->outputs_dirty;
    h.initialized = c->initialized;
    h.vars = c->vars;
    memcpy(buf, &h, sizeof h);
    memcpy(buf + snap_offset(), (const char *)c + data_offset(), model_data_size());
}

static int snap_restore(Instance *c, const unsigned char *buf, size_t size) {
    SnapHeader h;
    if (size < sizeof h) return 0;
    memcpy(&h, buf, sizeof h);
    if (h.size != snap_size() || size < h.size) return 0;
    c->state = h.state;
    c->time = h.time;
    c->outputs_dirty = h.outputs_dirty;
    c->initialized = h.initialized;
    c->vars = h.vars;
    memcpy((char *)c + data_offset(), buf + snap_offset(), model_data_size());
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_TERMINATED, "fmi2GetFMUstate"))
        return fmi2Error;
    if (!s) return fmi2Error;
    unsigned char *buf = (unsigned char *)(*s ? *s : malloc(snap_size()));
    if (!buf) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    snap_take(c, buf);
    *s = buf;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate s) {
    Instance *c = (Instance *)comp;
    if (!check_call(c, ST_ANY_ALIVE | ST_ERROR, "fmi2SetFMUstate")) return fmi2Error;
    if (!s || !snap_restore(c, (const unsigned char *)s, snap_size())) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetFMUstate: invalid state");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    (void)comp;
    if (s) {
        free(*s);
        *s = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate s, size_t *size) {
    (void)comp;
    (void)s;
    if (!size) return fmi2Error;
    *size = snap_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate s, fmi2Byte data[], size_t size) {
    Instance *c = (Instance *)comp;
    if (!c || !s || !data || size < snap_size()) return fmi2Error;
    memcpy(data, s, snap_size());
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte data[], size_t size, fmi2FMUstate *s) {
    Instance *c = (Instance *)comp;
    if (!c || !data || !s) return fmi2Error;
    SnapHeader h;
    if (size < sizeof h) return fmi2Error;
    memcpy(&h, data, sizeof h);
    if (h.size != snap_size() || size < h.size) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2DeSerializeFMUstate: data of size %zu does not fit this FMU", size);
        return fmi2Error;
    }
    unsigned char *buf = (unsigned char *)(*s ? *s : malloc(snap_size()));
    if (!buf) return fmi2Error;
    memcpy(buf, data, snap_size());
    *s = buf;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    Instance *c = (Instance *)comp;
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)dv;
    (void)dz;
    if (c) model_log(&c->e, MODEL_LOG_ERROR, "fmi2GetDirectionalDerivative: not provided");
    return fmi2Error;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)order;
    (void)value;
    if (c && nvr > 0) model_log(&c->e, MODEL_LOG_ERROR, "fmi2SetRealInputDerivatives: not supported");
    return nvr > 0 ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)order;
    (void)value;
    if (c && nvr > 0) model_log(&c->e, MODEL_LOG_ERROR, "fmi2GetRealOutputDerivatives: not supported");
    return nvr > 0 ? fmi2Error : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = (Instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!check_call(c, ST_STEP_COMPLETE, "fmi2DoStep")) return fail(c, fmi2Error);
    if (!isfinite(t) || !isfinite(h) || h < 0.0) {
        model_log(&c->e, MODEL_LOG_ERROR, "fmi2DoStep: bad communication point %g or step size %g", t, h);
        return fmi2Error;
    }
    if (fabs(t - c->time) > 1e-9 * (1.0 + fabs(t))) {
        model_log(&c->e, MODEL_LOG_WARNING, "fmi2DoStep: communication point %.17g differs from FMU time %.17g", t,
                  c->time);
    }
    if (h > 0.0) {
        if (model_do_step(model_data(c), &c->vars, t, h, &c->e) != 0) {
            model_log(&c->e, MODEL_LOG_ERROR, "fmi2DoStep: step from t = %g failed (see previous messages)", t);
            return fail(c, fmi2Error);
        }
    }
    c->time = t + h;
    c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c) model_log(&c->e, MODEL_LOG_ERROR, "fmi2CancelStep: doStep is synchronous, nothing to cancel");
    return fmi2Error;
}

static fmi2Status no_async_status(fmi2Component comp, const char *fn) {
    Instance *c = (Instance *)comp;
    if (c) model_log(&c->e, MODEL_LOG_ERROR, "%s: doStep is synchronous, no pending status", fn);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return no_async_status(comp, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = (Instance *)comp;
    if (c && s == fmi2LastSuccessfulTime && value) {
        *value = c->time;
        return fmi2OK;
    }
    return no_async_status(comp, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return no_async_status(comp, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *c = (Instance *)comp;
    if (c && s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_async_status(comp, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return no_async_status(comp, "fmi2GetStringStatus");
}
