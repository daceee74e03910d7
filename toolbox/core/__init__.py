"""The numerics core: compiled kernels with public names, shared by every package.

* :mod:`toolbox.core.quaternion`: quaternion product, conjugate, rotation matrix,
  kinematics (2.26)-(2.28), (2.82) and the Section 2.8.1 measurement model.
* :mod:`toolbox.core.laws`: the Chapter 3 laws' torques, tracking errors, Lyapunov
  functions, the Table 3.1 gain functions, reference rates and disturbances.
* :mod:`toolbox.core.vec3`: 3 x 3 matrix-vector products and 3-vector dot products,
  written out for the single-run loops (no BLAS call per product).

They take plain floats and arrays and validate nothing; the user-facing classes
in the other packages validate and then call them.
"""
