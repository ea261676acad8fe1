"""A simulated Crazyflie that cflib connects to: `flatquat sim-server`.

cflib's UDP driver (cflib/crtp/udpdriver.py) sends one CRTP packet per datagram: byte 0 the header (port << 4 |
0x0C | channel), then 0..30 bytes of payload; `cflib.crtp.scan_interfaces()` probes 127.0.0.1:19850..19859 with
the null packet 0xFF and takes any answer as a Crazyflie. This server answers on one such port and serves the
CRTP services of the firmware (bitcraze/crazyflie-firmware, src/modules/src/...) that cflib's connection set-up,
its examples and `flatquat fly` use, one module each (its docstring names the firmware files it follows and the
packet layouts):

  port 0xF  link (crtpservice.c), port 0xD platform (platformservice.c)          link_service.py
  port 2    parameters (param_logic.c, param_task.c)                             param_service.py
  port 5    log (log.c)                                                          log_service.py
  port 3    legacy setpoint (crtp_commander_rpyt.c), port 7 generic setpoints
            (crtp_commander_generic.c); the commander (commander.c) and its
            setpoint watchdog (supervisor.c)                                     commander_service.py
  port 8    high-level commander (crtp_commander_high_level.c, planner.c)        highlevel_service.py
  port 4    memory (crtp_mem.c): the trajectory memory                           memory_service.py
  port 9    supervisor (crtp_supervisor.c): arming, the emergency stop          supervisor_service.py
  port 6    localization (crtp_localization_service.c): external position and
            pose (the estimate takes them), the emergency stop                   localization_service.py
  (shared)  the ports (crtp.h), the malformed packet, the TOC of param and log    crtp_common.py

The server (server.py: the UDP link, the dispatch by port, the 10 ms loop, `serve`) holds one object per
service and the vehicle (vehicle.py): the firmware path of `flatquat simulate` (sim.firmware, sim/csrc/fqs_fw.h),
the out-of-tree app's controllerOutOfTree in the loop at 1 kHz on the vehicle (`crazyflie21` by default, or
`ideal`), fed the held setpoint of the commander in 10 ms chunks.

What the simulation adds that a firmware does not have: the ground (vehicle.py), the battery voltage pm.vbat (a
stand-in, log_service.py), the simulator's true state (the log group `sim`), and time: the vehicle's clock runs
`--speed` times the wall clock (1: real time), and every period, timeout and log timestamp is in the vehicle's
clock. An unknown or malformed packet is logged and ignored. One vehicle per process (the app is one global
instance, as on the Crazyflie). Its command line is `flatquat sim-server` (flatquat/cli.py), which runs
`serve`.
"""
from __future__ import annotations

from flatquat.crazyflie.simserver.commander_service import (LEGACY_MAX_THRUST, LEGACY_MIN_THRUST,
                                                            PRIORITY_CRTP, PRIORITY_DISABLE, PRIORITY_HIGHLEVEL,
                                                            WDT_SHUTDOWN_MS, WDT_STABILIZE_MS, Commander,
                                                            null_setpoint)
from flatquat.crazyflie.simserver.crtp_common import (CRTP_MAX_DATA, CRTP_PROTOCOL_VERSION, PORT_CONSOLE,
                                                      PORT_GENERIC, PORT_HL, PORT_LINK, PORT_LOC, PORT_LOG,
                                                      PORT_MEM, PORT_PARAM, PORT_PLATFORM, PORT_SETPOINT,
                                                      PORT_SUPERVISOR, Malformed, TocService, Var, log, toc_crc)
from flatquat.crazyflie.simserver.highlevel_service import (NUM_TRAJECTORY_DEFINITIONS, POLY4D_BYTES, Eval,
                                                            HighLevelCommander, Planner, plan_no_jerk)
from flatquat.crazyflie.simserver.link_service import LinkService
from flatquat.crazyflie.simserver.log_service import (LOG_MAX_BLOCKS, LOG_MAX_LEN, LOG_MAX_OPS, LOG_TYPES,
                                                      STANDIN_LOG_CTYPE, LogBlock, LogService, log_bytes)
from flatquat.crazyflie.simserver.memory_service import MEM_TYPE_TRAJ, TRAJECTORY_MEMORY_SIZE, MemoryService
from flatquat.crazyflie.simserver.param_service import (CONTROLLER_OOT, PARAM_CTYPE, PARAM_RONLY, PARAM_TYPES,
                                                        STANDIN_PARAM_TO_CRTP, ParamService)
from flatquat.crazyflie.simserver.server import DEFAULT_HOST, DEFAULT_PORT, SimServer, serve
from flatquat.crazyflie.simserver.supervisor_service import ESTOP_WATCHDOG_MS, Supervisor
from flatquat.crazyflie.simserver.vehicle import HL_PERIOD_MS, Vehicle

__all__ = [
    "CONTROLLER_OOT", "CRTP_MAX_DATA", "CRTP_PROTOCOL_VERSION", "DEFAULT_HOST", "DEFAULT_PORT", "ESTOP_WATCHDOG_MS",
    "HL_PERIOD_MS", "LEGACY_MAX_THRUST", "LEGACY_MIN_THRUST", "LOG_MAX_BLOCKS", "LOG_MAX_LEN", "LOG_MAX_OPS",
    "LOG_TYPES", "MEM_TYPE_TRAJ", "NUM_TRAJECTORY_DEFINITIONS", "PARAM_CTYPE", "PARAM_RONLY", "PARAM_TYPES",
    "POLY4D_BYTES", "PORT_CONSOLE", "PORT_GENERIC", "PORT_HL", "PORT_LINK", "PORT_LOC", "PORT_LOG", "PORT_MEM",
    "PORT_PARAM", "PORT_PLATFORM", "PORT_SETPOINT", "PORT_SUPERVISOR", "PRIORITY_CRTP", "PRIORITY_DISABLE",
    "PRIORITY_HIGHLEVEL", "STANDIN_LOG_CTYPE", "STANDIN_PARAM_TO_CRTP", "TRAJECTORY_MEMORY_SIZE",
    "WDT_SHUTDOWN_MS", "WDT_STABILIZE_MS",
    "Commander", "Eval", "HighLevelCommander", "LinkService", "LogBlock", "LogService", "Malformed",
    "MemoryService", "ParamService", "Planner", "SimServer", "Supervisor", "TocService", "Var", "Vehicle",
    "log", "log_bytes", "null_setpoint", "plan_no_jerk", "serve", "toc_crc",
]
