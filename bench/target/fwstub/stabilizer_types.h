/* Bench stand-in for the firmware's stabilizer types (see README.md): the names and units the app uses. */
#ifndef BENCH_FW_STABILIZER_TYPES_H
#define BENCH_FW_STABILIZER_TYPES_H
#include <stdbool.h>
#include <stdint.h>

#define RATE_MAIN_LOOP 1000 /* Hz, the stabilizer loop */
#define ATTITUDE_RATE 500   /* Hz */
#define POSITION_RATE 100   /* Hz */
#define RATE_DO_EXECUTE(RATE_HZ, TICK) ((TICK % (RATE_MAIN_LOOP / RATE_HZ)) == 0)

typedef uint32_t stabilizerStep_t; /* ticks of the 1 kHz loop */

typedef union {
  struct {
    float q0, q1, q2, q3;
  };
  struct {
    float x, y, z, w; /* scalar last: q0 aliases x */
  };
} quaternion_t;

typedef union {
  struct {
    float x, y, z;
  };
  float axis[3];
} Axis3f;

typedef struct attitude_s { uint32_t timestamp; float roll, pitch, yaw; } attitude_t; /* deg (legacy pitch) */
/* One 3-vector struct for positions (m), velocities (m/s), accelerations (m/s^2; state: G), jerks (m/s^3). */
struct vec3_s { uint32_t timestamp; float x, y, z; };
typedef struct vec3_s vector_t;
typedef struct vec3_s point_t;
typedef struct vec3_s velocity_t;
typedef struct vec3_s acc_t;
typedef struct vec3_s jerk_t;
typedef struct { float pressure, temperature, asl; } baro_t;

typedef struct {
  attitude_t attitude;             /* deg, legacy frame (pitch inverted) */
  quaternion_t attitudeQuaternion; /* body to world, {x, y, z, w} */
  point_t position;                /* m, world */
  velocity_t velocity;             /* m/s, world */
  acc_t acc;                       /* G, world, z without gravity */
} state_t;

typedef struct {
  Axis3f acc;  /* G */
  Axis3f gyro; /* deg/s, body */
  Axis3f mag;
  baro_t baro;
} sensorData_t;

typedef enum { modeDisable = 0, modeAbs, modeVelocity } stab_mode_t;

typedef struct {
  stab_mode_t x, y, z, roll, pitch, yaw, quat;
} setpoint_mode_t;

typedef struct {
  uint32_t timestamp;
  attitude_t attitude;             /* deg */
  attitude_t attitudeRate;         /* deg/s */
  quaternion_t attitudeQuaternion;
  float thrust;                    /* legacy 0..65535 */
  point_t position;                /* m */
  velocity_t velocity;             /* m/s */
  acc_t acceleration;              /* m/s^2 */
  jerk_t jerk;                     /* m/s^3 */
  bool velocity_body;
  setpoint_mode_t mode;
} setpoint_t;

typedef enum { controlModeLegacy = 0, controlModeForceTorque, controlModeForce } control_mode_t;

typedef struct {
  union {
    struct {
      int16_t roll, pitch, yaw;
      float thrust;
    };
    struct {
      float thrustSi; /* N */
      union {
        float torque[3]; /* N m */
        struct {
          float torqueX, torqueY, torqueZ;
        };
      };
    };
    float normalizedForces[4];
  };
  control_mode_t controlMode;
} control_t;

#endif
