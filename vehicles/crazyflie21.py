"""Crazyflie 2.1 / 2.1+ (Bitcraze), crazyflie-firmware platform cf2: the vehicle every Crazyflie figure is flown on.

Sources: the firmware is bitcraze/crazyflie-firmware 2026.08 (src/platform/interface/platform_defaults_cf2.h with
the default 2.1+ propellers, src/hal/src/sensors_bmi088_bmp3xx.c); the IMU is the Bosch BMI088 (datasheet
BST-BMI088-DS001); the inertia is Foerster's identification (J. Foerster, "System Identification of the Crazyflie
2.0 Nano Quadrocopter", BSc thesis, ETH Zurich 2015), the J the firmware's controller_lee.c uses. Where no
measurement is at hand the value is an assumption and says so.
"""
from flatquat.vehicles.model import DEG, Realism, Vehicle

VEHICLE = Vehicle(
    name="crazyflie21",
    title="Crazyflie 2.1",
    platform="CF2",
    defconfig="cf2_defconfig",
    mass=0.029,
    J=(16.571710e-6, 16.655602e-6, 29.261652e-6),
    arm_length=0.046,
    thrust_min=0.012817578393224994,
    thrust_max=0.12,
    thrust2torque=0.0069928948992470565,
    motor_lag=0.02,
    motor_lag_worst=0.05,
    realism=Realism(
        acc_lpf_hz=30.0, gyro_lpf_hz=80.0,
        acc_noise=0.3, acc_bias=0.1,
        gyro_noise=0.5 * DEG, gyro_bias=0.5 * DEG,
        estimate="mocap", pos_noise=0.0, vel_noise=0.0, att_noise=0.0, est_delay=0,
        cg_offset=(0.002, 0.001, 0.0), motor_spread=0.05,
        sag_frac=0.10, sag_time=300.0,
    ),
    sources={
        "mass": "CF_MASS, platform_defaults_cf2.h (0.0325 kg with the thrust upgrade kit)",
        "J": "Foerster 2015 (ETH Zurich), as in the firmware's controller_lee.c",
        "arm_length": "ARM_LENGTH, platform_defaults_cf2.h",
        "thrust_min": "THRUST_MIN, platform_defaults_cf2.h (2.1+ propellers)",
        "thrust_max": "THRUST_MAX, platform_defaults_cf2.h (2.1+ propellers, battery-compensated)",
        "thrust2torque": "THRUST2TORQUE, platform_defaults_cf2.h (2.1+ propellers)",
        "motor_lag": "assumption: no identification of the command-to-thrust lag of the 2.1+ motors is at hand "
                     "(the published ones differ widely: utiasDSL/drone-models cf2x_L250 fits 1/6.9 s = 145 ms "
                     "to its whole attitude-command path); the design is checked up to motor_lag_worst",
        "motor_lag_worst": "design requirement: stable and damped with motors 2.5 times slower than nominal",
        "acc_lpf_hz": "ACCEL_LPF_CUTOFF_FREQ, sensors_bmi088_bmp3xx.c (lpf2p of filter.c at 1 kHz)",
        "gyro_lpf_hz": "GYRO_LPF_CUTOFF_FREQ, sensors_bmi088_bmp3xx.c",
        "acc_noise": "assumption: propeller vibration left after the 30 Hz filter (the BMI088's own noise, "
                     "175 ug/sqrt(Hz), is 0.01 m/s^2 in that band)",
        "acc_bias": "assumption: half the BMI088's typical zero-g offset (20 mg) left after the firmware's "
                    "calibration",
        "gyro_noise": "assumption: the BMI088's 0.014 deg/s/sqrt(Hz) over 500 Hz (0.31 deg/s) plus vibration",
        "gyro_bias": "assumption: what the firmware's bias estimate at rest (sensors_bmi088_bmp3xx.c) leaves",
        "estimate": "the error of the firmware's own filter (kalman_core.c, 2026.08) fed by a motion-capture pose "
                    "(cflib's extpose at 100 Hz), fitted to flights with it in the loop "
                    "(vehicles/estimates/crazyflie21-mocap.json says the command). Motion capture because it is "
                    "what trajectory-tracking research on Crazyflies flies with (Crazyswarm2 and the labs behind "
                    "the firmware's Mellinger, Brescianini and Lee controllers), and it is the one positioning "
                    "system here that gives the filter the full pose: the Lighthouse one here is the deck's "
                    "crossing-beam position, without the yaw its sweep-angle model gives (set estimate=lighthouse, "
                    "lps-twr, lps-tdoa or flow for the others)",
        "pos_noise": "in the fitted estimate model (white noise on top of it: none)",
        "vel_noise": "as pos_noise",
        "att_noise": "as pos_noise",
        "est_delay": "in the fitted estimate model (its error is against the truth of the same tick)",
        "cg_offset": "assumption: the battery a few millimetres off centre",
        "motor_spread": "assumption: motor-to-motor thrust tolerance",
        "sag_frac": "assumption: what the battery compensation (CONFIG_ENABLE_THRUST_BAT_COMPENSATED) leaves",
        "sag_time": "assumption: one battery's flight time",
        "drag": "the paper's (30): C_D 0.8, rho 1.225 kg/m^3, A 0.01425 m^2 (not identified on this vehicle)",
    },
)
