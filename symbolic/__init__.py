"""flatquat.symbolic: the paper's equations as exact SymPy expressions (no CasADi, nothing evaluated at import).

- quaternion: R(q) (2), the product and kinematics (3), Q(qv) (4)-(6), its closed-form inverse, the Jacobian term
  of (18)/(26), Euler angles (11).
- dynamics: (9)-(10) and the drag (29)-(30).
- flat: the flat maps (16)-(17) via (A.3)-(A.8), their domain and flag bits, and the exact reference rates.
- control: the position law (19)-(20) and the computed-torque law (26)-(27).
"""
