/* cffi declarations of fq_controller.h (plain C, no #include; fq_real is typedef'd by generated_c/flatquat.cdef).
 * Keep in sync with fq_controller.h: cffi checks every #define value and struct layout against the header
 * at build time, and tests/test_core.py checks that every function of the header is declared here. */
#define FQC_RATES_ANALYTIC 0
#define FQC_RATES_REFERENCE 1
#define FQC_RATES_NUMERICAL 2
#define FQC_Q3_FROM_YAW 0
#define FQC_Q3_DIRECT 1
#define FQC_ST_BAD_INPUT 1
#define FQC_ST_ACC_LIMITED 2
#define FQC_ST_DOMAIN 4
#define FQC_ST_TORQUE_SAT 8
#define FQC_ST_CLAMPED_INPUT 16
#define FQC_ST_RECENTRED 32
#define FQC_ST_INT_RESET 64
#define FQC_ST_NO_REFERENCE 128
#define FQC_ST_BAD_PARAMS 256
typedef struct fqc_params_s {
  fq_real mass;
  fq_real g;
  fq_real J[3];
  fq_real kp_xi[3];
  fq_real kd_xi[3];
  fq_real ki_xi[3];
  fq_real kp_q[3];
  fq_real kd_q[3];
  fq_real ki_q[3];
  fq_real k_drag;
  fq_real dob_bw;
  fq_real dob_max;
  fq_real thrust_max;
  fq_real acc_z_min;
  fq_real tilt_max;
  fq_real torque_max[3];
  fq_real int_xi_max[3];
  fq_real int_xi_band;
  fq_real int_q_max[3];
  fq_real pos_err_max;
  fq_real vel_err_max;
  fq_real vel_ref_max;
  fq_real acc_ref_max;
  fq_real jerk_ref_max;
  fq_real snap_ref_max;
  fq_real omega_max;
  fq_real yaw_acc_max;
  fq_real thrust_ground;
  fq_real chart_band;
  fq_real dt_pos;
  fq_real dt_att;
  fq_real att_phase;
  uint8_t rate_source;
  uint8_t q3_source;
  uint8_t extrapolate;
} fqc_params_t;

typedef struct fqc_reference_s {
  fq_real pos[3];
  fq_real vel[3];
  fq_real acc[3];
  fq_real jerk[3];
  fq_real snap[3];
  fq_real yaw;
  fq_real yaw_rate;
  fq_real yaw_acc;
  fq_real q3;
  fq_real q3_dot;
  fq_real q3_ddot;
  uint8_t mode;
} fqc_reference_t;

typedef struct fqc_measurement_s {
  fq_real pos[3];
  fq_real vel[3];
  fq_real q[4];
  fq_real omega[3];
  fq_real acc[3];
} fqc_measurement_t;

typedef struct fqc_output_s {
  fq_real thrust;
  fq_real torque[3];
  uint32_t status;
} fqc_output_t;

typedef struct fqc_work_s {
  union {
    struct {
      union {
        struct {
          fq_real a_r[3], j_r[3], s_r[3], v_r[3];
        };
        struct {
          fq_real ac[3], ac_dot[3], ac_ddot[3];
        };
      };
      fq_real acc_dot[3], acc_ddot[3];
      fq_real q[4];
      fq_real q3, q3_dot, q3_ddot, thrust;
    };
    struct {
      fq_real qc[4];
      fq_real omega[3];
      fq_real qv_r[3], qv_r_dot[3];
      fq_real tau[3];
    };
  };
} fqc_work_t;

typedef struct fqc_derived_s {
  fq_real a_max;
  fq_real tan_tilt;
  fq_real k_e, k_ed, k_v, k_a, k_j, k_s, k_om, k_ya;
  fq_real fast_max;
  fq_real omega_max_sq;
  uint8_t rate_source;
  uint8_t params_ok;
} fqc_derived_t;

typedef struct fqc_state_s {
  fqc_params_t p;
  fqc_derived_t d;
  fq_real int_xi[3];
  fq_real int_q[3];
  fq_real dist[3];
  fq_real chart_yaw;
  fq_real chart_q[4];
  fq_real chart_cos;
  fq_real chart_sin;
  fq_real q_ref[4];
  fq_real qv_ref_dot[3];
  fq_real qv_ref_ddot[3];
  fq_real q_hist[2][4];
  fq_real thrust;
  fq_real t_since_pos;
  fq_real pos_err[3];
  fq_real vel_err[3];
  fq_real acc_cmd[3];
  fq_real qv_err[3];
  uint32_t status_pos;
  uint32_t status_att;
  int16_t flags_flat;
  int16_t flags_rates;
  int16_t flags_ctc;
  uint8_t n_hist;
  uint8_t have_ref;
  uint8_t mode;
  uint8_t limited;
  fqc_work_t w;
} fqc_state_t;

void fqc_params_paper(fqc_params_t *p);
void fqc_params_crazyflie(fqc_params_t *p);
int fqc_params_valid(const fqc_params_t *p);

void fqc_init(fqc_state_t *s, const fqc_params_t *p);
uint32_t fqc_set_params(fqc_state_t *s, const fqc_params_t *p);
void fqc_reset(fqc_state_t *s);
void fqc_reset_integrators(fqc_state_t *s);

uint32_t fqc_position_step(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m);
uint32_t fqc_attitude_step(fqc_state_t *s, const fqc_measurement_t *m, fqc_output_t *out);
uint32_t fqc_set_attitude_reference(fqc_state_t *s, const fq_real q_world[4], fq_real thrust,
                                    const fqc_measurement_t *m);

fq_real fqc_twist_yaw(const fq_real q[4]);
fq_real fqc_yaw_to_q3(fq_real yaw, const fq_real acc[3], fq_real g);
void fqc_reference_world(const fqc_state_t *s, fq_real q_world[4]);
void fqc_sincos(fq_real x, fq_real *s, fq_real *c);
void fqc_quat_from_rpy(fq_real roll, fq_real pitch, fq_real yaw, fq_real q[4]);
