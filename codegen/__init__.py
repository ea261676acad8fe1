"""flatquat.codegen: the registry of exported functions, SymPy -> CasADi, CasADi -> C, and the cffi bindings."""
