"""Limits on what the tool accepts, shared by the input readers, the library's
entry points and the CLI.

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

#: Hard cap on the number of slits in one precursor, and on the ribbons a sheet
#: may ask for (absurd inputs are refused).
MAX_SLITS = 5000

#: Largest kerf and SVG stroke width (mm), and side of a reference square (mm).
MAX_KERF = 10.0
MAX_STROKE_WIDTH = 10.0
MAX_REFERENCE_SQUARE = 500.0

#: Largest laser bed side, ligament and grip-tab size (mm): beyond is a typo.
MAX_BED = 10_000.0
MAX_LIGAMENT = 50.0
MAX_TAB = 500.0

#: Largest ``auto`` tolerance and accepted shape error (% of target length).
MAX_TOLERANCE = 100.0
MAX_MAX_ERROR = 1000.0

#: Largest strain ``predict`` is asked for, and strains in one sweep.
MAX_STRAIN = 10.0
MAX_SWEEP = 1000

#: Boundary segments per half of the forward model that ``predict`` accepts.
MIN_BOUNDARY_SAMPLES = 8
MAX_BOUNDARY_SAMPLES = 1024

#: Resolution of a PNG (dots per inch; a 10x8 inch figure at 1200 dpi is ~115
#: megapixels).
MIN_DPI = 10
MAX_DPI = 1200
