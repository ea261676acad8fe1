"""flatquat.codegen: the registry of exported functions, SymPy -> CasADi, CasADi -> C, and the cffi bindings."""

# An editable install's compiled modules (setup.py BuildExt): build/ext/flatquat/codegen/ of the checkout.
from pathlib import Path as _Path

_EXT = _Path(__file__).resolve().parent.parent / "build" / "ext" / "flatquat" / "codegen"
if _EXT.is_dir():
    __path__.append(str(_EXT))
