/* fq_fuzz.c - randomized robustness campaign for the controller core and the Crazyflie adapter.
 *
 * Built on the host with AddressSanitizer and UndefinedBehaviorSanitizer (tests/test_fuzz_core.py, `make fuzz`),
 * against the firmware stand-in headers for the adapter part. Usage:
 *   fq_fuzz <core|adapter> <iterations> <seed> <profile: 0 paper, 1 crazyflie>
 * Every iteration draws a reference and a measurement (or firmware structs) from a mixture of ordinary values,
 * NaN, +-Inf, huge (+-1e30, +-FLT_MAX), denormal and signed zeros, random and non-unit quaternions, random mode
 * tags, and occasionally perturbs a parameter (also to invalid values) or resets. After every step it checks:
 * every output finite, 0 <= thrust <= thrust_max, |torque_i| <= torque_max_i, the stored state finite. A
 * violation prints the iteration and exits 1; the sanitizers abort on their own findings. The summary line
 * "fq_fuzz ok <iterations> <inputs> <deep position steps> <deep attitude steps>" counts the generated scalar
 * inputs and the steps that got past the input and parameter checks into the laws. `fq_fuzz selftest` checks
 * that the output checks catch a bad command.
 */
#include <float.h>
#include <stddef.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fq_controller.h"

#ifdef FQ_FUZZ_ADAPTER
#include "autoconf.h"
#include "controller.h"
#endif

static uint64_t rng_state;
static unsigned long long n_inputs;
static unsigned long n_pos_deep; /* position steps that ran the whole law (no bad input / bad parameters) */
static unsigned long n_att_deep; /* attitude steps that ran fq_ctc_torque */

static uint64_t next_u64(void)
{
  /* xorshift64* */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 2685821657736338717ULL;
}

static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

static double normal(void)
{
  const double u = uniform() + 1e-300;
  const double v = uniform();
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* One scalar: mostly ordinary, sometimes special. */
static double value(double scale)
{
  n_inputs++;
  const double r = uniform();
  if (r < 0.80) return scale * normal();
  if (r < 0.83) return NAN;
  if (r < 0.86) return (next_u64() & 1) ? INFINITY : -INFINITY;
  if (r < 0.89) return ((next_u64() & 1) ? 1.0 : -1.0) * 1e30;
  if (r < 0.91) return ((next_u64() & 1) ? 1.0 : -1.0) * (double)FLT_MAX;
  if (r < 0.94) return ((next_u64() & 1) ? 1.0 : -1.0) * 1e-40; /* float denormal */
  if (r < 0.96) return (next_u64() & 1) ? 0.0 : -0.0;
  return scale * 1e3 * normal();
}

/* A scalar that is special only rarely (so most steps reach deep into the laws). */
static double mostly(double scale, double p_special)
{
  if (uniform() < p_special) return value(scale);
  n_inputs++;
  return scale * normal();
}

static void quaternion(fq_real *q, double p_special)
{
  const double r = uniform();
  double v[4];
  double n = 0.0;
  for (int i = 0; i < 4; i++) {
    v[i] = normal();
    n += v[i] * v[i];
  }
  n = sqrt(n) + 1e-300;
  for (int i = 0; i < 4; i++) {
    double x = v[i] / n;
    if (r < 0.15) x *= 1.0 + 0.5 * normal(); /* non-unit */
    if (r < 0.05) x = value(1.0);           /* garbage */
    if (r > 0.6 && r < 0.7 && i > 0) x *= 0.05; /* near level */
    if (uniform() < p_special) x = value(1.0);
    q[i] = (fq_real)x;
    n_inputs++;
  }
}

static int check_finite(const char *what, const fq_real *x, int n, unsigned long it)
{
  for (int i = 0; i < n; i++) {
    if (!isfinite(x[i])) {
      printf("FAIL iteration %lu: %s[%d] = %g\n", it, what, i, (double)x[i]);
      return 1;
    }
  }
  return 0;
}

static int check_output(const fqc_params_t *p, fq_real thrust, const fq_real *torque, unsigned long it)
{
  int bad = check_finite("thrust", &thrust, 1, it) | check_finite("torque", torque, 3, it);
  /* the limits are those of a valid parameter set; with invalid parameters the command is zero */
  const int valid = fqc_params_valid(p);
  const fq_real tmax = valid ? p->thrust_max : FQ_C(0.0);
  if (!(thrust >= FQ_C(0.0) && thrust <= tmax)) {
    printf("FAIL iteration %lu: thrust %g outside [0, %g]\n", it, (double)thrust, (double)tmax);
    bad = 1;
  }
  for (int i = 0; i < 3; i++) {
    const fq_real lim = valid ? p->torque_max[i] : FQ_C(0.0);
    if (!(torque[i] <= lim && torque[i] >= -lim)) {
      printf("FAIL iteration %lu: torque[%d] %g beyond %g\n", it, i, (double)torque[i], (double)lim);
      bad = 1;
    }
  }
  return bad;
}

static int check_state(const fqc_state_t *s, unsigned long it)
{
  return check_finite("int_xi", s->int_xi, 3, it) | check_finite("int_q", s->int_q, 3, it) |
         check_finite("q_ref", s->q_ref, 4, it) | check_finite("qv_ref_dot", s->qv_ref_dot, 3, it) |
         check_finite("qv_ref_ddot", s->qv_ref_ddot, 3, it) | check_finite("thrust", &s->thrust, 1, it) |
         check_finite("chart_q", s->chart_q, 4, it) | check_finite("chart_yaw", &s->chart_yaw, 1, it) |
         check_finite("dist", s->est.dist, 3, it);
}

/* Occasionally change one parameter (to a random, extreme or invalid value), or restore the profile. */
static void perturb(fqc_params_t *p, const fqc_params_t *base)
{
  const double r = uniform();
  if (r < 0.002) {
    *p = *base;
    return;
  }
  if (r > 0.004) return;
  fq_real *f = (fq_real *)p;
  const int nf = (int)(offsetof(fqc_params_t, rate_source) / sizeof(fq_real));
  const int k = (int)(next_u64() % (uint64_t)nf);
  f[k] = (fq_real)(uniform() < 0.5 ? f[k] * (fq_real)(1.0 + normal()) : value(10.0));
  if (uniform() < 0.3) p->rate_source = (uint8_t)(next_u64() % 4);
  if (uniform() < 0.3) p->q3_source = (uint8_t)(next_u64() % 3);
  if (uniform() < 0.3) p->extrapolate = (uint8_t)(next_u64() % 2);
}

static int fuzz_core(unsigned long iterations, int profile)
{
  static fqc_state_t s;
  fqc_params_t base;
  if (profile == 0) fqc_params_paper(&base); else fqc_params_crazyflie(&base);
  fqc_init(&s, &base);
  fqc_reference_t ref;
  fqc_measurement_t m;
  fqc_output_t out;
  memset(&ref, 0, sizeof(ref));
  memset(&m, 0, sizeof(m));
  for (unsigned long it = 0; it < iterations; it++) {
    const double ps = (uniform() < 0.5) ? 0.0 : 0.05; /* half of the steps carry no special value */
    for (int i = 0; i < 3; i++) {
      ref.pos[i] = (fq_real)mostly(1.0, ps);
      ref.vel[i] = (fq_real)mostly(1.0, ps);
      ref.acc[i] = (fq_real)mostly(3.0, ps);
      ref.jerk[i] = (fq_real)mostly(10.0, ps);
      ref.snap[i] = (fq_real)mostly(30.0, ps);
      m.pos[i] = (fq_real)(ref.pos[i] + mostly(0.3, ps));
      m.vel[i] = (fq_real)mostly(1.0, ps);
      m.omega[i] = (fq_real)mostly(3.0, ps);
      m.acc[i] = (fq_real)mostly(5.0, ps); /* m/s^2: the acceleration feedback's measurement */
    }
    ref.yaw = (fq_real)mostly(4.0, ps);
    ref.yaw_rate = (fq_real)mostly(2.0, ps);
    ref.yaw_acc = (fq_real)mostly(5.0, ps);
    ref.q3 = (fq_real)mostly(0.5, ps);
    ref.q3_dot = (fq_real)mostly(1.0, ps);
    ref.q3_ddot = (fq_real)mostly(3.0, ps);
    if (uniform() < 0.01) ref.mode = (uint8_t)next_u64();
    quaternion(m.q, ps);
    perturb(&s.p, &base);
    fqc_set_params(&s, &s.p); /* the contract for a change in place (it validates and derives once) */
    const double r = uniform();
    if (r < 0.001) {
      fqc_reset(&s);
    } else if (r < 0.003) {
      fqc_reset_integrators(&s);
    }
    if (r < 0.05) {
      fq_real q[4];
      quaternion(q, ps);
      fqc_set_attitude_reference(&s, q, (fq_real)mostly(0.3, ps), &m);
    } else if (r < 0.3) {
      const uint32_t st = fqc_position_step(&s, &ref, &m);
      n_pos_deep += (st & (FQC_ST_BAD_INPUT | FQC_ST_BAD_PARAMS)) ? 0u : 1u;
    }
    const uint32_t sa = fqc_attitude_step(&s, &m, &out);
    n_att_deep += (sa & (FQC_ST_BAD_INPUT | FQC_ST_BAD_PARAMS | FQC_ST_NO_REFERENCE)) ? 0u : 1u;
    if (check_output(&s.p, out.thrust, out.torque, it) || check_state(&s, it)) return 1;
  }
  return 0;
}

#ifdef FQ_FUZZ_ADAPTER
static int fuzz_adapter(unsigned long iterations)
{
  static control_t control;
  static setpoint_t sp;
  static sensorData_t sensors;
  static state_t state;
  controllerOutOfTreeInit();
  fqc_params_t base;
  fqc_params_crazyflie(&base);
  for (unsigned long it = 0; it < iterations; it++) {
    const double ps = (uniform() < 0.5) ? 0.0 : 0.05;
    float *f = (float *)&sp.attitude.roll;
    const int nsp = (int)((offsetof(setpoint_t, velocity_body) - offsetof(setpoint_t, attitude.roll)) / sizeof(float));
    for (int i = 0; i < nsp; i++) {
      f[i] = (float)mostly(2.0, ps);
    }
    sp.thrust = (float)(uniform() * 65535.0);
    sp.velocity_body = (next_u64() & 1) != 0;
    if (uniform() < 0.02) {
      stab_mode_t *md = &sp.mode.x;
      for (int i = 0; i < 7; i++) md[i] = (stab_mode_t)(next_u64() % 3);
    }
    state.position.x = (float)mostly(1.0, ps);
    state.position.y = (float)mostly(1.0, ps);
    state.position.z = (float)mostly(1.0, ps);
    state.velocity.x = (float)mostly(1.0, ps);
    state.velocity.y = (float)mostly(1.0, ps);
    state.velocity.z = (float)mostly(1.0, ps);
    state.acc.x = (float)mostly(0.5, ps); /* G */
    state.acc.y = (float)mostly(0.5, ps);
    state.acc.z = (float)mostly(0.5, ps);
    fq_real q[4];
    quaternion(q, ps);
    state.attitudeQuaternion.w = q[0];
    state.attitudeQuaternion.x = q[1];
    state.attitudeQuaternion.y = q[2];
    state.attitudeQuaternion.z = q[3];
    sensors.gyro.x = (float)mostly(200.0, ps);
    sensors.gyro.y = (float)mostly(200.0, ps);
    sensors.gyro.z = (float)mostly(200.0, ps);
    memset(&control, 0, sizeof(control));
    const uint32_t tick = (uint32_t)next_u64();
    controllerOutOfTree(&control, &sp, &sensors, &state, tick);
    if (control.controlMode == controlModeForceTorque) {
      base.thrust_max = 4.0f * 0.12f; /* the adapter sets its own limits from the platform: check the hardware's */
      base.torque_max[0] = base.torque_max[1] = 0.0039f * 1.001f;
      base.torque_max[2] = 0.00084f * 1.001f;
      if (check_output(&base, control.thrustSi, control.torque, it)) return 1;
    }
  }
  return 0;
}
#endif

int main(int argc, char **argv)
{
  if (argc != 5) {
    fprintf(stderr, "usage: %s <core|adapter> <iterations> <seed> <profile 0|1>\n", argv[0]);
    return 2;
  }
  const unsigned long iterations = strtoul(argv[2], 0, 10);
  rng_state = strtoull(argv[3], 0, 10) * 0x9E3779B97F4A7C15ULL + 1;
  const int profile = atoi(argv[4]);
  int rc;
  if (strcmp(argv[1], "selftest") == 0) {
    /* the checks must catch a bad command */
    fqc_params_t p;
    fqc_params_crazyflie(&p);
    const fq_real tq[3] = {FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
    const fq_real big[3] = {FQ_C(1.0), FQ_C(0.0), FQ_C(0.0)};
    const int caught = check_output(&p, (fq_real)NAN, tq, 0) && check_output(&p, FQ_C(1e3), tq, 1) &&
                       check_output(&p, FQ_C(0.1), big, 2) && !check_output(&p, FQ_C(0.1), tq, 3);
    printf("fq_fuzz selftest %s\n", caught ? "ok" : "FAILED");
    return caught ? 0 : 1;
  }
  if (strcmp(argv[1], "core") == 0) {
    rc = fuzz_core(iterations, profile);
  } else {
#ifdef FQ_FUZZ_ADAPTER
    rc = fuzz_adapter(iterations);
#else
    fprintf(stderr, "built without the adapter\n");
    return 2;
#endif
  }
  if (rc == 0) printf("fq_fuzz ok %lu %llu %lu %lu\n", iterations, n_inputs, n_pos_deep, n_att_deep);
  return rc;
}
