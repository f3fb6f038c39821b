/* Array functions over the one aerodynamic wrench of aero_model.h, for Python (ctypes).
 *
 * Functions that can fail return 0 on success, or -1 and write a message to err (errsz bytes).
 * Arrays are C-ordered float64: states (n, 6) = (x, z, theta, vx, vz, q), wind (n, 2), thrust (n),
 * deflection (n) (of a surface elevator [rad]), scale (n), outputs (n, 3) = (F_x, F_z, M) and
 * (n, S, 6) = per surface (alpha, airspeed, lift_x, lift_z, drag_x, drag_z), elevator moments (n);
 * plugin_state blocks (n, TS_NSTATE). Units SI, project frame (see
 * aero_model.h). The counts and sizes passed are checked here; that each array holds what its
 * count says is checked by the Python side (tailsitter/envs/physics/native_aero.py), which also
 * broadcasts and documents. The layout (sizes, strides, slot offsets, field names) is exported
 * here so that Python reads it instead of typing it again.
 */
#include <string.h>

#include "actuators.h"
#include "aero_model.h"
#include "plugin_state.h"

#define TS_ERROR(...)                                 \
  do {                                                \
    if (err && errsz > 0) snprintf(err, errsz, __VA_ARGS__); \
    return -1;                                        \
  } while (0)

int ts_params_version(void) { return TS_PARAMS_VERSION; }
int ts_max_surfaces(void) { return TS_MAX_SURFACES; }
int ts_max_gusts(void) { return TS_MAX_GUSTS; }
int ts_max_delay(void) { return TS_MAX_DELAY; }
int ts_plugin_nstate(void) { return TS_NSTATE; }
double ts_state_tag(void) { return TS_STATE_TAG; }

/* A size or stride of the layouts, by name, or -1. */
int ts_layout(const char* name) {
  static const struct {
    const char* name;
    int value;
  } sizes[] = {
      {"state_size", TS_NSTATE},
      {"max_gusts", TS_MAX_GUSTS},
      {"gust_stride", TS_GUST_STRIDE},
      {"max_surfaces", TS_MAX_SURFACES},
      {"surface_out_stride", TS_SURFACE_OUT_STRIDE},
      {"params_version", TS_PARAMS_VERSION},
      {"params_header", TS_HEADER},
      {"params_surface_stride", TS_SURFACE_STRIDE},
      {"params_max", TS_MAX_PARAMS},
      {"model_nparam", TS_MODEL_NPARAM},
      {"max_delay", TS_MAX_DELAY},
  };
  if (!name) return -1;
  for (size_t i = 0; i < sizeof(sizes) / sizeof(sizes[0]); i++) {
    if (strcmp(sizes[i].name, name) == 0) return sizes[i].value;
  }
  return -1;
}

/* Name of field i of a per-surface output row (0 <= i < TS_SURFACE_OUT_STRIDE), or NULL. */
const char* ts_surface_out_field(int i) {
  static const char* const fields[TS_SURFACE_OUT_STRIDE] = {"alpha", "airspeed", "lift_x",
                                                            "lift_z", "drag_x", "drag_z"};
  return i >= 0 && i < TS_SURFACE_OUT_STRIDE ? fields[i] : NULL;
}

/* Index of a named plugin_state slot, or -1. Names: see plugin_state.h. */
int ts_state_slot(const char* name) {
  static const struct {
    const char* name;
    int slot;
  } slots[] = {
      {"tag", TS_S_TAG},
      {"aero_scale", TS_S_AERO_SCALE},
      {"local_time", TS_S_LOCAL_TIME},
      {"step_start", TS_S_STEP_START},
      {"outputs_at", TS_S_OUTPUTS_AT},
      {"wind_x", TS_S_WIND_X},
      {"wind_z", TS_S_WIND_Z},
      {"turbulence_t0", TS_S_TURB_T0},
      {"turbulence_t1", TS_S_TURB_T1},
      {"turbulence_x0", TS_S_TURB_X0},
      {"turbulence_z0", TS_S_TURB_Z0},
      {"turbulence_x1", TS_S_TURB_X1},
      {"turbulence_z1", TS_S_TURB_Z1},
      {"ngust", TS_S_NGUST},
      {"gust", TS_S_GUST},
      {"actuator_delay", TS_S_ACT_DELAY},
      {"thrust_lag", TS_S_ACT_LAG},
      {"pitch_lag", TS_S_ACT_LAG + 1},
      {"thrust_rate", TS_S_ACT_RATE},
      {"pitch_rate", TS_S_ACT_RATE + 1},
      {"actuator_primed", TS_S_ACT_PRIMED},
      {"actuator_value", TS_S_ACT_VALUE},
      {"actuator_head", TS_S_ACT_HEAD},
      {"actuator_queue", TS_S_ACT_QUEUE},
      {"contact_speed", TS_S_CONTACT_SPEED},
      {"out_time", TS_S_OUT_TIME},
      {"out_thrust", TS_S_OUT_THRUST},
      {"out_pitch", TS_S_OUT_PITCH},
      {"out_elevator_moment", TS_S_OUT_ELEVATOR_MOMENT},
      {"out_wind_x", TS_S_OUT_WIND_X},
      {"out_wind_z", TS_S_OUT_WIND_Z},
      {"out_force_x", TS_S_OUT_FORCE_X},
      {"out_force_z", TS_S_OUT_FORCE_Z},
      {"out_moment", TS_S_OUT_MOMENT},
      {"out_surface", TS_S_OUT_SURFACE},
  };
  if (!name) return -1;
  for (size_t i = 0; i < sizeof(slots) / sizeof(slots[0]); i++) {
    if (strcmp(slots[i].name, name) == 0) return slots[i].slot;
  }
  return -1;
}

/* Parse params (nparams entries) into af; the count is checked before anything is read. */
static int ts_airframe_of(ts_airframe* af, const double* params, int nparams, char* err, int errsz) {
  if (!params || nparams < 0 || nparams > TS_MAX_PARAMS) {
    TS_ERROR("parameter array has %d entries; expected %d..%d", nparams, TS_HEADER, TS_MAX_PARAMS);
  }
  return ts_airframe_init(af, params, nparams, err, errsz);
}

/* The full check of a parameter array (what the plugin's init accepts). The array functions below
 * parse and check its structure only: Python gives them arrays that passed this check. */
int ts_check_params(const double* params, int nparams, char* err, int errsz) {
  ts_airframe af;
  if (ts_airframe_of(&af, params, nparams, err, errsz) != 0) return -1;
  return ts_airframe_check_range(&af, err, errsz);
}

/* 0 if kind and its TS_MODEL_NPARAM parameters make a model with finite coefficients for every alpha. */
int ts_check_model(int kind, const double* model_params, char* err, int errsz) {
  ts_coefficient_model model;
  if (!model_params) TS_ERROR("no parameters");
  if (ts_model_init(&model, kind, model_params, err, errsz) != 0) return -1;
  return ts_model_check_range(&model, err, errsz);
}

int ts_coefficients_array(int kind, const double* model_params, long n, const double* alpha, double* cl,
                          double* cd, char* err, int errsz) {
  ts_coefficient_model model;
  if (n < 0 || !model_params || (n > 0 && (!alpha || !cl || !cd))) TS_ERROR("bad arrays (n = %ld)", n);
  if (ts_model_init(&model, kind, model_params, err, errsz) != 0) return -1;
  for (long i = 0; i < n; i++) ts_coefficients(&model, alpha[i], cl + i, cd + i);
  return 0;
}

/* surfaces: NULL, or room for n rows of nsurface_out surfaces, which must be the airframe's number.
 * deflection: the elevator's [rad] (used by an airframe with a surface elevator). elevator_moment:
 * NULL, or room for n elevator moments [N m]. */
int ts_wrench_array(const double* params, int nparams, long n, const double* states, const double* wind,
                    const double* thrust, const double* deflection, const double* scale, double* wrench,
                    double* surfaces, int nsurface_out, double* elevator_moment, char* err, int errsz) {
  ts_airframe af;
  if (ts_airframe_of(&af, params, nparams, err, errsz) != 0) return -1;
  if (n < 0 || (n > 0 && (!states || !wind || !thrust || !deflection || !scale || !wrench))) {
    TS_ERROR("bad arrays (n = %ld)", n);
  }
  if (surfaces && nsurface_out != af.nsurface) {
    TS_ERROR("the per-surface output has room for %d surfaces, the airframe has %d", nsurface_out, af.nsurface);
  }
  ts_surface_state out[TS_MAX_SURFACES];
  for (long i = 0; i < n; i++) {
    const double* s = states + 6 * i;
    ts_wrench(&af, s[2], s[3], s[4], s[5], wind[2 * i], wind[2 * i + 1], thrust[i], deflection[i], scale[i],
              wrench + 3 * i, surfaces ? out : NULL, elevator_moment ? elevator_moment + i : NULL);
    if (surfaces) ts_store_surfaces(surfaces + i * af.nsurface * TS_SURFACE_OUT_STRIDE, out, af.nsurface);
  }
  return 0;
}

/* d/dt (x, z, theta, vx, vz, q) (n, 6) of n states (n, 6) under thrust (n) [N], torque (n) [N m],
 * elevator deflection (n) [rad] (an airframe with a surface elevator) and wind (n, 2) [m/s]: the
 * generalized force the plugin applies (ts_applied_wrench) over mass [kg] and pitch inertia
 * [kg m^2], gravity g [m/s^2] along -z. */
int ts_derivative_array(const double* params, int nparams, double mass, double inertia, double gravity, long n,
                        const double* states, const double* wind, const double* thrust, const double* torque,
                        const double* deflection, double* out, char* err, int errsz) {
  ts_airframe af;
  if (ts_airframe_of(&af, params, nparams, err, errsz) != 0) return -1;
  if (!(isfinite(mass) && mass > 0 && isfinite(inertia) && inertia > 0 && isfinite(gravity))) {
    TS_ERROR("mass (%g kg) and inertia (%g kg m^2) must be positive and finite, gravity (%g) finite", mass,
             inertia, gravity);
  }
  if (n < 0 || (n > 0 && (!states || !wind || !thrust || !torque || !deflection || !out))) {
    TS_ERROR("bad arrays (n = %ld)", n);
  }
  for (long i = 0; i < n; i++) {
    const double* s = states + 6 * i;
    double* o = out + 6 * i;
    double aero[3], total[3];
    ts_wrench(&af, s[2], s[3], s[4], s[5], wind[2 * i], wind[2 * i + 1], thrust[i], deflection[i], 1.0, aero, NULL,
              NULL);
    ts_applied_wrench(&af, s[2], thrust[i], torque[i], aero, total);
    o[0] = s[3];
    o[1] = s[4];
    o[2] = s[5];
    o[3] = total[0] / mass;
    o[4] = total[1] / mass - gravity;
    o[5] = total[2] / inertia;
  }
  return 0;
}

/* Reset n plugin_state blocks (n, TS_NSTATE) as the plugin's reset does, with step_start (n) [s]
 * (mjData.time of each aircraft's simulation, or NULL for 0): for an aircraft reset outside
 * mj_resetData (one of many in a model). */
int ts_reset_states(long n, double* plugin_state, const double* step_start, char* err, int errsz) {
  if (n < 0 || (n > 0 && !plugin_state)) TS_ERROR("bad arrays (n = %ld)", n);
  for (long i = 0; i < n; i++) {
    double* st = plugin_state + i * TS_NSTATE;
    ts_state_reset(st);
    if (step_start) st[TS_S_STEP_START] = step_start[i];
  }
  return 0;
}

/* Check one block's inputs: reset by the plugin (the tag) and a gust count in range. */
static int ts_check_block(const double* st, long i, char* err, int errsz) {
  if (!ts_state_is_reset(st)) {
    TS_ERROR("plugin_state block %ld was not reset by the plugin (slot 'tag' is %g); reset it first "
             "(mj_resetData or reset_states)", i, st[TS_S_TAG]);
  }
  double ngust = st[TS_S_NGUST];
  if (!(ngust >= 0 && ngust <= TS_MAX_GUSTS && ngust == floor(ngust))) {
    TS_ERROR("plugin_state block %ld: 'ngust' must be an integer in [0, %d], got %g", i, TS_MAX_GUSTS, ngust);
  }
  return 0;
}

/* The outputs of n aircraft of the airframe params at their current state, as the plugin writes
 * them after a step: plugin_state (n, TS_NSTATE) blocks, qpos and qvel (n, 3) = (x, z, theta),
 * (vx, vz, q), thrust command (n) (the pitch command 0), through each block's actuators, at the
 * aircraft's own clock. For an aircraft reset outside mj_resetData. Every block is checked before
 * any is written. */
int ts_refresh_outputs(const double* params, int nparams, long n, double* plugin_state, const double* qpos,
                       const double* qvel, const double* thrust, char* err, int errsz) {
  ts_airframe af;
  if (ts_airframe_of(&af, params, nparams, err, errsz) != 0) return -1;
  if (n < 0 || (n > 0 && (!plugin_state || !qpos || !qvel || !thrust))) TS_ERROR("bad arrays (n = %ld)", n);
  for (long i = 0; i < n; i++) {
    if (ts_check_block(plugin_state + i * TS_NSTATE, i, err, errsz) != 0) return -1;
  }
  for (long i = 0; i < n; i++) {
    double* st = plugin_state + i * TS_NSTATE;
    const double* q = qpos + 3 * i;
    const double* v = qvel + 3 * i;
    double wrench[3], inputs[2], command[2] = {thrust[i], 0.0};
    ts_actuator_outputs(st, command, 0.0, inputs);
    ts_evaluate_block(&af, st, st[TS_S_LOCAL_TIME], q[2], v[0], v[1], v[2], inputs, 1, wrench);
  }
  return 0;
}

/* Wind (n, 2) at times t (n) from one plugin_state block (TS_NSTATE slots). */
int ts_wind_array(const double* plugin_state, long n, const double* t, double* wind, char* err, int errsz) {
  if (!plugin_state || n < 0 || (n > 0 && (!t || !wind))) TS_ERROR("bad arrays (n = %ld)", n);
  if (ts_check_block(plugin_state, 0, err, errsz) != 0) return -1;
  for (long i = 0; i < n; i++) ts_wind_at(plugin_state, t[i], wind + 2 * i, wind + 2 * i + 1);
  return 0;
}

/* A one-cosine gust as the row of TS_GUST_STRIDE the plugin reads: amplitude [m/s] along the unit
 * direction (dx, dz), start [s], duration [s] (> 0). */
int ts_gust_row(double amplitude, double dx, double dz, double start, double duration, double* row, char* err,
                int errsz) {
  if (!row) TS_ERROR("no row");
  if (!(isfinite(amplitude) && isfinite(dx) && isfinite(dz) && isfinite(start) && isfinite(duration) &&
        duration > 0)) {
    TS_ERROR("a gust needs a finite amplitude, direction and start and a positive finite duration");
  }
  row[0] = amplitude * dx;
  row[1] = amplitude * dz;
  row[2] = start;
  row[3] = duration;
  return 0;
}

/* One gust row's wind (wx, wz) [m/s] at time t [s], into out[2]: the plugin's own formula. */
void ts_gust_at(const double* row, double t, double* out) {
  double x = 0.0, z = 0.0;
  ts_gust_add(row, t, &x, &z);
  out[0] = x;
  out[1] = z;
}

/* (c_L, c_D) of one model at one alpha [rad], into out[2]; the parameters were checked before. */
void ts_coefficients_one(int kind, const double* model_params, double alpha, double* out) {
  ts_coefficient_model model;
  char err[8];
  if (ts_model_init(&model, kind, model_params, err, sizeof(err)) != 0) {
    out[0] = out[1] = NAN;
    return;
  }
  ts_coefficients(&model, alpha, out, out + 1);
}
