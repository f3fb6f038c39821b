/* The aerodynamic wrench of a planar tail-sitter, written once (pure C, no MuJoCo).
 *
 * Used by the MuJoCo engine plugin (aero_plugin.c, inside every integrator stage) and by the
 * array functions that Python calls through ctypes (aero_api.c, tailsitter.envs.native_aero).
 *
 * Frames and units: the project frame of tailsitter/envs/frames.py, SI. World x forward, z up;
 * pitch theta nose-up positive (theta = pi/2 is hover); body x = nose = thrust direction
 * n = (cos theta, sin theta). Angle of attack alpha = wrap(theta - atan2(v_air_z, v_air_x)) in
 * [-pi, pi). Lift along v_air rotated +90 deg, drag along -v_air (Pucci et al. (2)). The moment
 * is about the centre of mass, nose-up positive.
 *
 * Coefficient models (dimensionless, per surface reference area):
 *   TS_MODEL_BLENDED_NACA  Pucci et al. (22): small-angle (19) blended into flat-plate-like (17)
 *                          with the smooth rectangle (21); params c0 c1 c2 c3 alpha_bar k_L k_D.
 *   TS_MODEL_BEARD_MCLAIN  Casau et al. Section V (Beard & McLain stall blend) with our full-range
 *                          drag; params M alpha0 C_L0 C_Lalpha C_D0 k.
 *   TS_MODEL_FLAT_PLATE    Pucci (17); params c0 c1.
 *   TS_MODEL_SMALL_ANGLE   Pucci (19), delta = 0; params c0 c2 c3.
 *
 * Parameters travel as one flat array of doubles (version TS_PARAMS_VERSION), the same in the
 * plugin's "params" attribute and in the ctypes calls:
 *   [0] version  [1] air density rho [kg/m^3]  [2] propeller disk area A_p [m^2] (0: none)
 *   [3] torque-force coupling epsilon [1/m] (used when the plugin applies the inputs itself)
 *   [4] number of surfaces S (0..TS_MAX_SURFACES)
 *   [5] elevator surface: -1 (the pitch input is a torque [N m]) or the index of the surface
 *       whose elevator the pitch input deflects [rad] (Casau (4))
 *   [6] elevator effectiveness tau_e = d alpha / d delta_e [-] (> 0 with an elevator, else 0)
 *   then per surface, TS_SURFACE_STRIDE doubles: area [m^2], x_ac [m] (from the CoM along the
 *   nose), slipstream area [m^2] (Casau (4)), model kind, TS_MODEL_NPARAM model parameters.
 *
 * The surface elevator (Casau (4)-(5)): a deflection delta [rad], positive nose-up (trailing edge
 * up: the sign of the torque input), shifts the elevator surface's angle of attack by -tau_e delta
 * in the free stream (alpha' = alpha - tau_e delta at the surface's own local flow, v + q x r -
 * wind), and the part of the surface in the propeller's slipstream, A_p,hs, meets the slipstream
 * u_p^2 = T / (rho A_p) along the body axis at -tau_e delta: lift (1/2) rho u_p^2 A_p,hs
 * c_L(-tau_e delta) along the body normal b = (-sin theta, cos theta), drag
 * (1/2) rho u_p^2 A_p,hs c_D(-tau_e delta) along -n. Its moment x_ac (n x F) follows; it vanishes
 * with the air (no free stream, no thrust). Without an elevator the slipstream meets the washed
 * areas at alpha = 0 (drag A_p,hs c_D(0) T / (2 A_p) along -n, no lift) and the pitch input is a
 * pure torque.
 */
#ifndef TAILSITTER_AERO_MODEL_H_
#define TAILSITTER_AERO_MODEL_H_

#include <math.h>
#include <stdio.h>
#include <string.h>

#define TS_PARAMS_VERSION 2
#define TS_MAX_SURFACES 4
#define TS_MODEL_NPARAM 8
#define TS_HEADER 7
#define TS_SURFACE_STRIDE (4 + TS_MODEL_NPARAM)
#define TS_MAX_PARAMS (TS_HEADER + TS_MAX_SURFACES * TS_SURFACE_STRIDE)
#define TS_MIN_AIRSPEED 1e-12 /* below this [m/s] a surface makes no force */

enum {
  TS_MODEL_BLENDED_NACA = 1,
  TS_MODEL_BEARD_MCLAIN = 2,
  TS_MODEL_FLAT_PLATE = 3,
  TS_MODEL_SMALL_ANGLE = 4,
};

/* The parsed parameters (the plugin keeps them per instance, out of plugin_state: plugin_registry.h). */
typedef struct {
  int kind;
  double p[TS_MODEL_NPARAM];
  double norm_lift, norm_drag; /* blended NACA: 1 + tanh(k alpha_bar^2) of (21) */
} ts_coefficient_model;

typedef struct {
  double area;            /* [m^2] */
  double half_rho_area;   /* 0.5 rho A [kg/m] */
  double x_ac;            /* [m] */
  ts_coefficient_model model;
} ts_surface;

typedef struct {
  int nsurface;
  double slip_drag_per_thrust; /* Casau (4)-(5): sum A_p,hs c_D(0) / (2 A_p) [-] (not the elevator's) */
  double coupling;             /* Hauser's epsilon [1/m] */
  int elevator;                /* the surface the pitch input deflects, or -1 (a torque input) */
  double elevator_effectiveness; /* tau_e [-] */
  double elevator_slip_per_thrust; /* its A_p,hs / (2 A_p) [-]: (1/2) rho u_p^2 A_p,hs = T times this */
  double elevator_slip_cl0;    /* c_L(0) of its section (the slipstream's lift without deflection) */
  ts_surface surface[TS_MAX_SURFACES];
} ts_airframe;

/* Aerodynamic state of one surface (world frame). */
typedef struct {
  double alpha;      /* [rad] */
  double airspeed;   /* [m/s] */
  double lift[2];    /* [N] */
  double drag[2];    /* [N] */
} ts_surface_state;

static const double TS_PI = 3.14159265358979323846;
static const double TS_TWO_PI = 6.28318530717958647692;

/* Angle wrapped to [-pi, pi), as Python's (a + pi) % (2 pi) - pi. */
static inline double ts_wrap(double a) {
  double r = fmod(a + TS_PI, TS_TWO_PI);
  if (r < 0) r += TS_TWO_PI;
  return r - TS_PI;
}

/* 1 if v is an integer in [lo, hi] (no conversion before the check: (int) of an out-of-range or NaN
 * double is undefined behaviour). */
static inline int ts_is_int_in(double v, int lo, int hi) {
  return v >= lo && v <= hi && v == floor(v);
}

static inline int ts_model_nparam(int kind) {
  switch (kind) {
    case TS_MODEL_BLENDED_NACA: return 7;
    case TS_MODEL_BEARD_MCLAIN: return 6;
    case TS_MODEL_FLAT_PLATE: return 2;
    case TS_MODEL_SMALL_ANGLE: return 3;
    default: return -1;
  }
}

/* Fill a coefficient model from kind + parameters; 0 on success, -1 with a message otherwise. */
static inline int ts_model_init(ts_coefficient_model* model, int kind, const double* p, char* err, int errsz) {
  int n = ts_model_nparam(kind);
  if (n < 0) {
    snprintf(err, errsz, "unknown coefficient model kind %d (expected 1..4)", kind);
    return -1;
  }
  model->kind = kind;
  for (int i = 0; i < TS_MODEL_NPARAM; i++) {
    model->p[i] = i < n ? p[i] : 0.0;
    if (!isfinite(model->p[i])) {
      snprintf(err, errsz, "coefficient model parameter %d is not finite", i);
      return -1;
    }
  }
  model->norm_lift = model->norm_drag = 1.0;
  if (kind == TS_MODEL_BLENDED_NACA) {
    double ab2 = p[4] * p[4];
    model->norm_lift = 1.0 + tanh(p[5] * ab2);
    model->norm_drag = 1.0 + tanh(p[6] * ab2);
  }
  if (kind == TS_MODEL_SMALL_ANGLE || kind == TS_MODEL_BLENDED_NACA) {
    double c2 = p[kind == TS_MODEL_SMALL_ANGLE ? 1 : 2], c3 = p[kind == TS_MODEL_SMALL_ANGLE ? 2 : 3];
    if (!(c2 > 0 && c3 > 0)) {
      snprintf(err, errsz, "small-angle model needs c2 > 0 and c3 > 0 (got %g, %g)", c2, c3);
      return -1;
    }
  }
  return 0;
}

/* (c_L, c_D) at angle of attack a [rad] in [-pi, pi), given s = sin a and c = cos a. */
static inline void ts_coefficients_sc(const ts_coefficient_model* model, double a, double s, double c, double* cl,
                                      double* cd) {
  const double* p = model->p;
  double s2 = s * s, sin2a = 2.0 * s * c;
  switch (model->kind) {
    case TS_MODEL_BLENDED_NACA: {
      double c0 = p[0], c1 = p[1], c2 = p[2], c3 = p[3], ab = p[4], kl = p[5], kd = p[6];
      double d = (c2 - c3) * c * c + c3;
      double cl_small = 0.5 * c2 * c2 * sin2a / d;
      double cd_small = c0 + c2 * c3 * s2 / d;
      double cl_large = c1 * sin2a;
      double cd_large = c0 + 2.0 * c1 * s2;
      double a2 = a * a, ab2 = ab * ab;
      double sig_l = (1.0 + tanh(kl * (ab2 - a2))) / model->norm_lift;
      double sig_d = (1.0 + tanh(kd * (ab2 - a2))) / model->norm_drag;
      *cl = cl_large + (cl_small - cl_large) * sig_l;
      *cd = cd_large + (cd_small - cd_large) * sig_d;
      return;
    }
    case TS_MODEL_BEARD_MCLAIN: {
      double M = p[0], a0 = p[1], cl0 = p[2], cla = p[3], cd0 = p[4], k = p[5];
      double e_minus = exp(-M * (a - a0));
      double e_plus = exp(M * (a + a0));
      double chi = (1.0 + e_minus + e_plus) / ((1.0 + e_minus) * (1.0 + e_plus));
      double linear = cl0 + cla * a;
      double sign = copysign(1.0, a);
      *cl = (1.0 - chi) * linear + chi * 2.0 * sign * s2 * c;
      *cd = cd0 + (1.0 - chi) * k * linear * linear + chi * 2.0 * s2 * fabs(s);
      return;
    }
    case TS_MODEL_FLAT_PLATE:
      *cl = p[1] * sin2a;
      *cd = p[0] + 2.0 * p[1] * s2;
      return;
    case TS_MODEL_SMALL_ANGLE: {
      double c0 = p[0], c2 = p[1], c3 = p[2];
      double d = (c2 - c3) * c * c + c3;
      *cl = 0.5 * c2 * c2 * sin2a / d;
      *cd = c0 + c2 * c3 * s2 / d;
      return;
    }
    default:
      *cl = *cd = NAN;
  }
}

/* (c_L, c_D) at angle of attack alpha [rad] (any real; wrapped to [-pi, pi)). */
static inline void ts_coefficients(const ts_coefficient_model* model, double alpha, double* cl, double* cd) {
  double a = ts_wrap(alpha);
  ts_coefficients_sc(model, a, sin(a), cos(a), cl, cd);
}

/* 0 if the model's (c_L, c_D) are finite over the whole range of alpha (checked every half degree
 * on [-pi, pi]), -1 with a message otherwise: finite parameters can still overflow (exp, tanh). */
static inline int ts_model_check_range(const ts_coefficient_model* model, char* err, int errsz) {
  for (int i = 0; i <= 720; i++) {
    double a = -TS_PI + i * (TS_TWO_PI / 720.0), cl, cd;
    ts_coefficients(model, a, &cl, &cd);
    if (!(isfinite(cl) && isfinite(cd))) {
      snprintf(err, errsz, "coefficient model kind %d gives non-finite coefficients at alpha = %.4g rad", model->kind,
               a);
      return -1;
    }
  }
  return 0;
}

/* Parse the flat parameter array into an airframe; 0 on success, -1 with a message otherwise. */
static inline int ts_airframe_init(ts_airframe* af, const double* p, int n, char* err, int errsz) {
  if (n < TS_HEADER) {
    snprintf(err, errsz, "parameter array too short: %d < %d", n, TS_HEADER);
    return -1;
  }
  if (p[0] != TS_PARAMS_VERSION) {
    snprintf(err, errsz, "parameter array version %g, expected %d", p[0], TS_PARAMS_VERSION);
    return -1;
  }
  double rho = p[1], disk = p[2], coupling = p[3];
  if (!(isfinite(rho) && rho >= 0)) {
    snprintf(err, errsz, "air density must be finite and >= 0 kg/m^3, got %g", rho);
    return -1;
  }
  if (!(isfinite(disk) && disk >= 0)) {
    snprintf(err, errsz, "propeller disk area must be finite and >= 0 m^2, got %g", disk);
    return -1;
  }
  if (!isfinite(coupling)) {
    snprintf(err, errsz, "torque-force coupling must be finite, got %g", coupling);
    return -1;
  }
  if (!ts_is_int_in(p[4], 0, TS_MAX_SURFACES)) {
    snprintf(err, errsz, "number of surfaces must be an integer in [0, %d], got %g", TS_MAX_SURFACES, p[4]);
    return -1;
  }
  int ns = (int)p[4];
  if (!ts_is_int_in(p[5], -1, ns - 1)) {
    snprintf(err, errsz, "elevator surface must be -1 (a torque input) or a surface index in [0, %d], got %g",
             ns - 1, p[5]);
    return -1;
  }
  int elevator = (int)p[5];
  double effectiveness = p[6];
  if (elevator >= 0 ? !(isfinite(effectiveness) && effectiveness > 0) : effectiveness != 0.0) {
    snprintf(err, errsz,
             elevator >= 0 ? "elevator effectiveness must be a positive finite number, got %g"
                           : "elevator effectiveness must be 0 without an elevator surface, got %g",
             effectiveness);
    return -1;
  }
  if (n != TS_HEADER + ns * TS_SURFACE_STRIDE) {
    snprintf(err, errsz, "parameter array has %d entries, expected %d for %d surfaces", n,
             TS_HEADER + ns * TS_SURFACE_STRIDE, ns);
    return -1;
  }
  memset(af, 0, sizeof(*af));
  af->nsurface = ns;
  af->coupling = coupling;
  af->slip_drag_per_thrust = 0.0;
  af->elevator = elevator;
  af->elevator_effectiveness = effectiveness;
  af->elevator_slip_per_thrust = 0.0;
  af->elevator_slip_cl0 = 0.0;
  for (int i = 0; i < ns; i++) {
    const double* q = p + TS_HEADER + i * TS_SURFACE_STRIDE;
    double area = q[0], x_ac = q[1], slip_area = q[2];
    if (!(isfinite(area) && area > 0)) {
      snprintf(err, errsz, "surface %d: area must be a positive finite number of m^2, got %g", i, area);
      return -1;
    }
    if (!isfinite(x_ac)) {
      snprintf(err, errsz, "surface %d: x_ac must be finite, got %g", i, x_ac);
      return -1;
    }
    if (!(slip_area >= 0 && slip_area <= area)) {
      snprintf(err, errsz, "surface %d: slipstream area must be in [0, area], got %g", i, slip_area);
      return -1;
    }
    if (!ts_is_int_in(q[3], 1, 4)) {
      snprintf(err, errsz, "surface %d: model kind must be an integer in [1, 4] (1 blended NACA, 2 Beard-McLain, 3 flat plate, 4 small angle), got %g", i, q[3]);
      return -1;
    }
    if (ts_model_init(&af->surface[i].model, (int)q[3], q + 4, err, errsz) != 0) {
      char why[200];
      snprintf(why, sizeof(why), "%s", err);
      snprintf(err, errsz, "surface %d: %s", i, why);
      return -1;
    }
    af->surface[i].area = area;
    af->surface[i].half_rho_area = 0.5 * rho * area;
    if (!isfinite(af->surface[i].half_rho_area)) {
      snprintf(err, errsz, "surface %d: 0.5 rho area overflows (rho = %g, area = %g)", i, rho, area);
      return -1;
    }
    af->surface[i].x_ac = x_ac;
    if (slip_area > 0) {
      if (!(disk > 0)) {
        snprintf(err, errsz, "surface %d: a slipstream area needs a propeller disk area > 0", i);
        return -1;
      }
      double cl0, cd0;
      ts_coefficients(&af->surface[i].model, 0.0, &cl0, &cd0);
      if (i == elevator) {
        af->elevator_slip_per_thrust = slip_area / (2.0 * disk);
        af->elevator_slip_cl0 = cl0;
      } else {
        af->slip_drag_per_thrust += slip_area * cd0 / (2.0 * disk);
      }
      if (!(isfinite(af->slip_drag_per_thrust) && isfinite(af->elevator_slip_per_thrust))) {
        snprintf(err, errsz, "surface %d: the slipstream drag per thrust is not finite", i);
        return -1;
      }
    }
  }
  return 0;
}

/* 0 if every surface's coefficients are finite over the whole range of alpha, -1 with a message:
 * the check of an accepted configuration (the plugin's init, ts_check_params), too slow (1442
 * coefficient evaluations per surface) for every parse of the array. */
static inline int ts_airframe_check_range(const ts_airframe* af, char* err, int errsz) {
  for (int i = 0; i < af->nsurface; i++) {
    if (ts_model_check_range(&af->surface[i].model, err, errsz) != 0) {
      char why[200];
      snprintf(why, sizeof(why), "%s", err);
      snprintf(err, errsz, "surface %d: %s", i, why);
      return -1;
    }
  }
  return 0;
}

/* The force (world) of a surface with coefficients (cl, cd) in the air-relative velocity (ax, az)
 * [m/s], k = (1/2) rho A |v_air| scale: lift along v_air turned +90 deg, drag along -v_air. */
static inline void ts_surface_force(double k, double cl, double cd, double ax, double az, double* lx, double* lz,
                                    double* dx, double* dz) {
  *lx = -k * cl * az;
  *lz = k * cl * ax;
  *dx = -k * cd * ax;
  *dz = -k * cd * az;
}

/* Aerodynamic force (world) and nose-up moment about the CoM, for one state.
 *
 * theta [rad], (vx, vz) world CoM velocity [m/s], q pitch rate [rad/s], (wx, wz) wind [m/s],
 * thrust [N] (for the slipstream), deflection [rad] of the elevator (surface elevator only; else
 * unused), scale: multiplier of every aerodynamic force [-]. out = (F_x, F_z, M) [N, N, N m].
 * surfaces: per-surface state, or NULL. elevator_moment: NULL, or where to write the elevator's
 * moment [N m]: the elevator surface's moment at this deflection minus at zero deflection (0
 * without an elevator).
 *
 * Each surface's force acts at its aerodynamic centre r = x_ac n, with the air-relative
 * velocity of that point v + q x r - wind; its moment r x F is added. The slipstream drag of
 * Casau (4)-(5) acts along -n on the thrust line through the CoM; on the elevator surface the
 * slipstream's lift and drag at the deflection act at its aerodynamic centre (and are part of its
 * per-surface lift and drag).
 */
static inline void ts_wrench(const ts_airframe* af, double theta, double vx, double vz, double q,
                             double wx, double wz, double thrust, double deflection, double scale, double out[3],
                             ts_surface_state* surfaces, double* elevator_moment) {
  double c = cos(theta), s = sin(theta);
  double slip = af->slip_drag_per_thrust * thrust * scale;
  double fx = -slip * c, fz = -slip * s, moment = 0.0, elevator_delta = 0.0;
  int nsurface = af->nsurface, elevator = af->elevator;
  double shift = 0.0, shift_s = 0.0, shift_c = 1.0;
  if (elevator >= 0) { /* the deflected section's angle of attack is alpha - tau_e delta */
    shift = ts_wrap(-af->elevator_effectiveness * deflection);
    shift_s = sin(shift);
    shift_c = cos(shift);
  }
  for (int i = 0; i < nsurface; i++) {
    const ts_surface* sf = af->surface + i;
    double x_ac = sf->x_ac;
    double ax = vx - q * x_ac * s - wx;
    double az = vz + q * x_ac * c - wz;
    double speed = sqrt(ax * ax + az * az);
    double alpha = 0.0, lx = 0.0, lz = 0.0, dx = 0.0, dz = 0.0;
    if (speed > TS_MIN_AIRSPEED) {
      double cl, cd;
      alpha = ts_wrap(theta - atan2(az, ax));
      /* sin and cos of alpha = theta - gamma from those of theta and of the air's direction */
      double inv = 1.0 / speed;
      double sa = (s * ax - c * az) * inv, ca = (c * ax + s * az) * inv;
      double k = sf->half_rho_area * speed * scale;
      if (i != elevator) {
        ts_coefficients_sc(&sf->model, alpha, sa, ca, &cl, &cd);
      } else {
        double a2 = ts_wrap(alpha + shift);
        ts_coefficients_sc(&sf->model, a2, sa * shift_c + ca * shift_s, ca * shift_c - sa * shift_s, &cl, &cd);
        if (elevator_moment) { /* minus the undeflected section's moment */
          double cl0, cd0, l0x, l0z, d0x, d0z;
          ts_coefficients_sc(&sf->model, alpha, sa, ca, &cl0, &cd0);
          ts_surface_force(k, cl0, cd0, ax, az, &l0x, &l0z, &d0x, &d0z);
          elevator_delta -= x_ac * (c * (l0z + d0z) - s * (l0x + d0x));
        }
      }
      ts_surface_force(k, cl, cd, ax, az, &lx, &lz, &dx, &dz);
    }
    if (i == elevator) { /* the slipstream on the deflected section: (1/2) rho u_p^2 A_p,hs = T A_p,hs / (2 A_p) */
      double ks = af->elevator_slip_per_thrust * thrust * scale, cls, cds;
      ts_coefficients_sc(&sf->model, shift, shift_s, shift_c, &cls, &cds);
      lx -= ks * cls * s;
      lz += ks * cls * c;
      dx -= ks * cds * c;
      dz -= ks * cds * s;
      elevator_delta -= x_ac * ks * af->elevator_slip_cl0;
    }
    if (speed > TS_MIN_AIRSPEED || i == elevator) {
      double sfx = lx + dx, sfz = lz + dz, m = x_ac * (c * sfz - s * sfx);
      fx += sfx;
      fz += sfz;
      moment += m;
      if (i == elevator) elevator_delta += m;
    }
    if (surfaces) {
      surfaces[i].alpha = alpha;
      surfaces[i].airspeed = speed;
      surfaces[i].lift[0] = lx;
      surfaces[i].lift[1] = lz;
      surfaces[i].drag[0] = dx;
      surfaces[i].drag[1] = dz;
    }
  }
  out[0] = fx;
  out[1] = fz;
  out[2] = moment;
  if (elevator_moment) *elevator_moment = elevator_delta;
}

/* The whole generalized force on the aircraft's (x, z, pitch) joints: the aerodynamic wrench aero
 * (ts_wrench), thrust [N] along the nose n = (cos theta, sin theta) through the CoM, the pitch
 * torque [N m] nose-up, and Hauser's torque-force coupling: the torque also pushes with
 * epsilon * torque along -b = (sin theta, -cos theta). out = (F_x [N], F_z [N], M [N m]). The plugin
 * adds this to qfrc_passive; the state derivative (aero_api.c) divides it by mass and inertia. */
static inline void ts_applied_wrench(const ts_airframe* af, double theta, double thrust, double torque,
                                     const double aero[3], double out[3]) {
  double c = cos(theta), s = sin(theta), eps = af->coupling;
  out[0] = aero[0] + thrust * c + eps * torque * s;
  out[1] = aero[1] + thrust * s - eps * torque * c;
  out[2] = aero[2] + torque;
}

#endif  /* TAILSITTER_AERO_MODEL_H_ */
