/* Array functions over the one aerodynamic wrench of aero_model.h, for Python (ctypes).
 *
 * Every function returns 0 on success, or -1 and writes a message to err. Arrays are C-ordered
 * float64: states (n, 6) = (x, z, theta, vx, vz, q), wind (n, 2), thrust (n), scale (n), outputs
 * (n, 3) = (F_x, F_z, M) and (n, S, 6) = per surface (alpha, airspeed, lift_x, lift_z, drag_x,
 * drag_z). Units SI, project frame (see aero_model.h). Python-side broadcasting, validation and
 * documentation: tailsitter/envs/native_aero.py.
 */
#include <string.h>

#include "aero_model.h"
#include "plugin_state.h"

int ts_params_version(void) { return TS_PARAMS_VERSION; }
int ts_max_surfaces(void) { return TS_MAX_SURFACES; }
int ts_max_gusts(void) { return TS_MAX_GUSTS; }
int ts_plugin_nstate(void) { return TS_NSTATE; }

/* Index of a named plugin_state slot, or -1. Names: see plugin_state.h. */
int ts_state_slot(const char* name) {
  static const struct {
    const char* name;
    int slot;
  } slots[] = {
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
      {"contact_speed", TS_S_CONTACT_SPEED},
      {"out_time", TS_S_OUT_TIME},
      {"out_wind_x", TS_S_OUT_WIND_X},
      {"out_wind_z", TS_S_OUT_WIND_Z},
      {"out_force_x", TS_S_OUT_FORCE_X},
      {"out_force_z", TS_S_OUT_FORCE_Z},
      {"out_moment", TS_S_OUT_MOMENT},
      {"out_surface", TS_S_OUT_SURFACE},
      {"binding", TS_S_BINDING},
      {"airframe", TS_S_AIRFRAME},
  };
  for (size_t i = 0; i < sizeof(slots) / sizeof(slots[0]); i++) {
    if (strcmp(slots[i].name, name) == 0) return slots[i].slot;
  }
  return -1;
}

int ts_check_params(const double* params, int nparams, char* err, int errsz) {
  ts_airframe af;
  return ts_airframe_init(&af, params, nparams, err, errsz);
}

int ts_coefficients_array(int kind, const double* model_params, long n, const double* alpha, double* cl,
                          double* cd, char* err, int errsz) {
  ts_coefficient_model model;
  if (ts_model_init(&model, kind, model_params, err, errsz) != 0) return -1;
  for (long i = 0; i < n; i++) ts_coefficients(&model, alpha[i], cl + i, cd + i);
  return 0;
}

int ts_wrench_array(const double* params, int nparams, long n, const double* states, const double* wind,
                    const double* thrust, const double* scale, double* wrench, double* surfaces, char* err,
                    int errsz) {
  ts_airframe af;
  if (ts_airframe_init(&af, params, nparams, err, errsz) != 0) return -1;
  ts_surface_state out[TS_MAX_SURFACES];
  for (long i = 0; i < n; i++) {
    const double* s = states + 6 * i;
    ts_wrench(&af, s[2], s[3], s[4], s[5], wind[2 * i], wind[2 * i + 1], thrust[i], scale[i], wrench + 3 * i,
              surfaces ? out : NULL);
    if (surfaces) ts_store_surfaces(surfaces + i * (int)af.nsurface * TS_SURFACE_OUT_STRIDE, out, (int)af.nsurface);
  }
  return 0;
}

/* The outputs of n aircraft at their current state, as the plugin writes them after a step:
 * plugin_state (n, TS_NSTATE) blocks, qpos and qvel (n, 3) = (x, z, theta), (vx, vz, q), thrust (n),
 * at the aircraft's own clock. For an aircraft just reset outside mj_resetData. */
void ts_refresh_outputs(long n, double* plugin_state, const double* qpos, const double* qvel, const double* thrust) {
  for (long i = 0; i < n; i++) {
    double* st = plugin_state + i * TS_NSTATE;
    ts_airframe af;
    memcpy(&af, st + TS_S_AIRFRAME, sizeof(af));
    double t = st[TS_S_LOCAL_TIME], wx, wz, wrench[3];
    ts_wind_at(st, t, &wx, &wz);
    ts_surface_state surfaces[TS_MAX_SURFACES];
    const double* q = qpos + 3 * i;
    const double* v = qvel + 3 * i;
    ts_wrench(&af, q[2], v[0], v[1], v[2], wx, wz, thrust[i], st[TS_S_AERO_SCALE], wrench, surfaces);
    ts_write_outputs(st, t, wx, wz, wrench, surfaces, (int)af.nsurface);
  }
}

/* Wind (n, 2) at times t (n) from one plugin_state block (TS_NSTATE slots). */
void ts_wind_array(const double* plugin_state, long n, const double* t, double* wind) {
  for (long i = 0; i < n; i++) ts_wind_at(plugin_state, t[i], wind + 2 * i, wind + 2 * i + 1);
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
