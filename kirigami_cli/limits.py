"""Limits on what the tool accepts, shared by the input readers and the CLI.

Sizes in mm. Values beyond these are refused as absurd input, not as infeasible
designs.
"""

#: Sizes beyond this (mm) are refused as absurd: no laser bed is a metre and a half.
MAX_SIZE = 1500.0
MAX_SAMPLES = 100_000
#: Sheet thickness range (mm): below a micrometre the bending stiffness underflows
#: the model's scales; beyond 50 mm nothing is a sheet.
MIN_THICKNESS = 1e-3
MAX_THICKNESS = 50.0
