/* Stand-in: the float 3-axis type of the firmware's src/hal/interface/imu_types.h. */
#ifndef FQ_STANDIN_IMU_TYPES_H
#define FQ_STANDIN_IMU_TYPES_H
/* CDEF-BEGIN */
typedef union {
  struct {
    float x;
    float y;
    float z;
  };
  float axis[3];
} Axis3f;
/* CDEF-END */
#endif
