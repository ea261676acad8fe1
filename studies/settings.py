"""What the studies of `flatquat figures` fly and how results.md names it: the seeds, the base commands, the rows the
README quotes, the sweeps and the Monte Carlo runs (studies/results.py flies them, studies/results_md.py writes them
up; one place for both)."""
from __future__ import annotations

PUSH_NOTE = ("pushes: 0.1 s rectangular horizontal forces at 8.11, 8.57, 14.19 s giving velocity changes of "
             "0.1 m/s (+x), 0.3 m/s (-y), 0.3 m/s (-x+y): 25, 75, 75 mN on the 25 g paper vehicle")

# -- the firmware path (the Crazyflie figures) and the core-level loop's label
CORE_LEVEL = "core-level loop, idealised vehicle: comparison only, not a Crazyflie figure"
SEED = 1                  # the firmware path's seed in every study (the vehicle's draws and its sensor noise)
SEEDS = tuple(range(10))  # the seed spread column of firmware_path()
FW_BASE = dict(profile="crazyflie", motor_lag=0.02, seed=SEED)   # + vehicle, scenario, ...
FW_CLI = "flatquat simulate --profile crazyflie --set motor_lag=0.02 --seed 1"  # the same, on the command line
FW_CLI_OWN_LAG = "flatquat simulate --profile crazyflie --seed 1"   # a vehicle with its own motors' lag
HEADLINE = "figure-8 T=4 s, crazyflie21"          # the README's Crazyflie headline (studies/readme.py)
HEADLINE_IDEAL = "figure-8 T=4 s, ideal"
PREVIOUS = "figure-8 T=4 s, core-level loop, idealised (previous headline)"

# -- the sweeps
ALONE = {"dob_bw": 0.0}   # the paper's laws alone: the core's acceleration feedback ('Disturbance estimate') off
DOB_SWEEP = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0)   # rad/s
DOB_NOISES = (0.1, 0.3, 1.0, 2.0)   # m/s^2 RMS per axis after the firmware's 30 Hz filter
DOB_BIASES = (0.0, 0.5)             # m/s^2 per axis
GAIN_SWEEP = ((2.5, 9.0, 0.9, 0.3), (4.0, 10.0, 0.5, 1.0), (5.0, 12.5, 0.5, 1.0), (6.0, 15.0, 0.5, 1.0),
              (7.0, 17.5, 0.5, 1.0), (8.0, 20.0, 0.5, 1.0), (10.0, 25.0, 0.5, 1.0))

# The Monte Carlo runs of `flatquat figures`: the firmware path's (the Crazyflie figure) and the core-level loop's
# on the paper scenario (the earlier one, a comparison).
MC_FIRMWARE = dict(vehicle="crazyflie21", scenario="figure8", period=4.0, motor_lag=0.02)
MC_CORE_LEVEL = dict(vehicle=None, scenario="paper")
MC_TARGETS = 200   # flights of each Monte Carlo of the targets table (studies/targets.py)


def paper_k_drag() -> float:
    """rho C_D A / (2 m) of the paper's drag (30) on the crazyflie plant's mass [1/m] (the value of
    --core drag_feedforward=on)."""
    from flatquat.sim.params import plant_profile
    p = plant_profile("crazyflie")
    return p.drag_k / p.mass
