"""generated_c/fq_vehicles.[ch]: every vehicle of vehicles/ as the C the controller core and the Crazyflie app
compile. For each vehicle: its controller profile (a `const fq_params_t` of the real fields, from
vehicles/profiles.py `profile`), its firmware platform constants (the values of platform_defaults_<platform>.h: a
firmware build takes them from its tree, the host stand-in from here) and the thrust reserve the app keeps; and
the choice of the vehicle a firmware build flies, by its Kconfig platform.
"""
from __future__ import annotations

from flatquat.codegen.emit_c import literal
from flatquat.codegen.types import PARAMS
from flatquat.vehicles import REGISTRY, design, paper, profiles
from flatquat.vehicles.model import Vehicle

# The platform constants of platform_defaults_<platform>.h, as the vehicle file holds them.
PLATFORM_CONSTANTS = (("CF_MASS", "mass", "kg"), ("ARM_LENGTH", "arm_length", "m"),
                      ("THRUST_MIN", "thrust_min", "N per motor"), ("THRUST_MAX", "thrust_max", "N per motor"),
                      ("THRUST2TORQUE", "thrust2torque", "m"))


def _id(v: Vehicle) -> str:
    return v.name.upper()


def _float(x: float) -> str:
    """A float literal (the firmware's constants are float: `0.029f`), repr digits."""
    return f"{float(x)!r}f"


def _initializer(name: str, prof: dict) -> list[str]:
    """The designated initializer of a `const fq_params_t`: every real field of prof (SI units)."""
    lines = []
    for f in PARAMS.fields:
        if not f.real:
            continue                      # the options: fqc_params_vehicle sets them (their names are the core's)
        val = prof[f.name]
        vals = val if f.size > 1 else [val]
        if len(vals) != f.size:
            raise ValueError(f"{name}: {f.name} has {len(vals)} values, fq_params_t holds {f.size}")
        text = ", ".join(literal(x) for x in vals)
        lines.append(f"    .{f.name} = {{{text}}}," if f.size > 1 else f"    .{f.name} = {text},")
    return lines


def header(banner: str) -> str:
    vs = list(REGISTRY.values())
    out = [banner.rstrip("\n"), "#ifndef FQ_VEHICLES_H", "#define FQ_VEHICLES_H", "", '#include "fq_steps.h"', "",
           "/* The vehicles of vehicles/ (one module each, every number with its source). */", "/* CDEF-BEGIN */"]
    out += [f"#define FQ_VEHICLE_{_id(v)} {i} /* {v.title}: vehicles/{v.name}.py, firmware platform "
            f"{v.platform.lower()} */" for i, v in enumerate(vs)]
    out += [f"#define FQ_VEHICLE_COUNT {len(vs)}", "/* CDEF-END */", "",
            "/* Each vehicle's firmware platform constants (platform_defaults_<platform>.h; the host stand-in's)",
            " * and the share of THRUST_MAX each motor keeps for the attitude loop (the worst steady torque at hover",
            " * over the arms, vehicles/profiles.py). */"]
    for v in vs:
        for macro, attr, unit in PLATFORM_CONSTANTS:
            out.append(f"#define FQ_VEHICLE_{_id(v)}_{macro} {_float(getattr(v, attr))} /* {unit} */")
        out.append(f"#define FQ_VEHICLE_{_id(v)}_THRUST_RESERVE "
                   f"{_float(profiles.profile(v)['thrust_reserve_frac'])} /* of THRUST_MAX */")
    out += [f"#define FQ_VEHICLE_TORQUE_SHARE {_float(design.TORQUE_SHARE)} /* of THRUST_MAX per motor per torque "
            "axis */", "",
            "/* The controller profiles (the options are fqc_params_vehicle's); a firmware image keeps only the one",
            " * its platform uses (the firmware links with --gc-sections). */",
            "/* CDEF-BEGIN */"]
    out += [f"extern const fq_params_t fq_vehicle_{v.name};" for v in vs]
    out += ["extern const fq_params_t *const fq_vehicle_params[FQ_VEHICLE_COUNT]; /* by FQ_VEHICLE_* */",
            "extern const fq_params_t fq_profile_paper; /* the paper's Section 4.1 and Table 1 (vehicles/paper.py) */",
            "/* CDEF-END */", "", "#endif /* FQ_VEHICLES_H */", ""]
    return "\n".join(out)


def platform_header(banner: str) -> str:
    """fq_platform.h: the vehicle a firmware build flies, chosen by its Kconfig platform (autoconf.h), as
    FQ_PLATFORM_* names; a host build that chooses at run time defines FQ_VEHICLE_OF_PLATFORM first."""
    vs = list(REGISTRY.values())
    out = [banner.rstrip("\n"), "#ifndef FQ_PLATFORM_H", "#define FQ_PLATFORM_H", "", '#include "fq_vehicles.h"', "",
           "#ifndef FQ_VEHICLE_OF_PLATFORM"]
    for i, v in enumerate(vs):
        out.append(f"{'#if' if i == 0 else '#elif'} defined(CONFIG_PLATFORM_{v.platform})")
        out += [f"#define FQ_VEHICLE_OF_PLATFORM FQ_VEHICLE_{_id(v)}",
                f"#define FQ_PLATFORM_PROFILE fq_vehicle_{v.name}"]
        out += [f"#define FQ_PLATFORM_{m} FQ_VEHICLE_{_id(v)}_{m}" for m, _, _ in PLATFORM_CONSTANTS]
        out.append(f"#define FQ_PLATFORM_THRUST_RESERVE FQ_VEHICLE_{_id(v)}_THRUST_RESERVE")
    out += ["#else", '#error "flatquat has no vehicle for this platform: add one to vehicles/"', "#endif",
            "#endif", "", "#endif /* FQ_PLATFORM_H */", ""]
    return "\n".join(out)


def source(banner: str) -> str:
    vs = list(REGISTRY.values())
    out = [banner.rstrip("\n"), '#include "fq_vehicles.h"']
    for v in vs:
        sp, sa = profiles.profile(v)["pole_scales"]
        out += ["", f"/* {v.title} (vehicles/{v.name}.py): mass, J and the limits from the vehicle, the gains of",
                f" * vehicles/design.py with its bandwidth scales {sp:g} (position) and {sa:g} (attitude). */",
                f"const fq_params_t fq_vehicle_{v.name} = {{"]
        out += _initializer(v.name, profiles.profile(v)["params"])
        out.append("};")
    out += ["", "/* The paper's profile (vehicles/paper.py): its Section 4.1 vehicle, Table 1's gains, limits that never act. */",
            "const fq_params_t fq_profile_paper = {"]
    out += _initializer("paper", paper.PROFILE)
    out.append("};")
    out += ["", "const fq_params_t *const fq_vehicle_params[FQ_VEHICLE_COUNT] = {"]
    out += [f"    [FQ_VEHICLE_{_id(v)}] = &fq_vehicle_{v.name}," for v in vs]
    out += ["};", ""]
    return "\n".join(out)
