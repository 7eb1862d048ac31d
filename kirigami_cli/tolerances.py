"""Numerical tolerances and resolution defaults, kept in one place.

Lengths in mm.
"""

from kirigami_cli.limits import MAX_SLITS  # noqa: F401  (a limit; read here by geometry.precursor)

#: Consecutive curve segments must join within this distance (mm); smaller gaps are
#: closed by starting each segment where the last one ended. Loose enough for
#: hand-typed decimals, far below a laser's kerf.
JOIN_TOL = 1e-3

#: Geometry closer than this is treated as touching (mm).
GEOM_TOL = 1e-9

#: Relative tolerance of scalar root solves (eta_x, m from ratios).
ROOT_RTOL = 1e-13

#: Default number of arc-length samples per curve.
CURVE_SAMPLES = 801

#: Coordinates written to DXF/SVG/JSON are rounded to this many decimals (mm):
#: 1e-6 mm is far below any laser's resolution and makes output byte-stable.
OUTPUT_DECIMALS = 6

# ------------------------------------------------------------- target files

#: A sampled curve "turns back in x" only where x decreases by more than this
#: share of its x-extent (sampling noise of a vertical piece is not a turn).
GRAPH_RTOL = 1e-9

#: A geodesic end lies on the sheet plane within this share of its apex height.
GEODESIC_END_RTOL = 1e-3

#: An open boundary and the backbone must share this share of their x-extent.
SPAN_OVERLAP = 0.99

# ------------------------------------------------------------------- design

#: Grip travel (mm) below which a stretch cannot be applied with control: a
#: nearly flat target needs almost no strain, and a few hundredths of a millimetre
#: of slack in the grips would decide the shape.
MIN_GRIP_TRAVEL = 0.2

# ------------------------------------------------------------- fabrication

#: Mitre limit of kerf offsets (shapely ``buffer``): sharper corners are bevelled.
KERF_MITRE_LIMIT = 5.0

#: Geometric slack of the fabrication checks (mm): output coordinates are rounded
#: to 1e-6 mm and kerf offsets are polygonal, so exact equalities come out a hair
#: short; 1 micrometre is far below any laser's resolution.
FAB_TOL = 1e-3

#: Grip-tab material added beside a tapering end is reported above this area (mm^2).
ADDED_AREA_TOL = 1e-2
