"""Numerical tolerances and resolution defaults, kept in one place.

Lengths in mm.
"""

import math

#: Consecutive curve segments must join within this distance (mm); smaller gaps are
#: closed by starting each segment where the last one ended. Loose enough for
#: hand-typed decimals, far below a laser's kerf.
JOIN_TOL = 1e-3

#: Geometry closer than this is treated as touching (mm).
GEOM_TOL = 1e-9

#: Two mesh vertices within this share of the sheet's size of each other's mirror
#: image across Y = 0 are mirror images: both sides are laid out alike, so they
#: differ by rounding only (up to 2e-9 of the size, on a vase's straight grip
#: edges), and no two vertices are this close otherwise.
MIRROR_RTOL = 1e-6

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

#: Spacing (mm) of the points the surface distance between a prediction and its
#: target is measured on: the nearest-point distance of the samples is within
#: about half of it of the distance between the surfaces themselves.
SURFACE_SPACING = 0.25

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

#: Smallest ribbon chord / length the design accepts: below it the ribbon's ends
#: nearly touch (rho = 0 at m = 0.8261) and the loops of neighbouring ribbons collide.
MIN_CHORD_RATIO = 0.1

#: A fitted geodesic may miss the given cross-section by at most this fraction of
#: its chord; beyond, straight ribbons cannot make the shape. (A semicircle, the
#: round cross-section of the paper's droplet and vase, is missed by 3.1 %; the tent
#: of a standing cone with h/c = 1/2 by 4.6 %.)
MAX_FIT_RESIDUAL = 0.04

#: Curves are flattened to polylines within this chordal deviation (mm).
FLATTEN_TOL = 0.005

#: Open pieces whose end points are closer than this join into one chain (mm);
#: CAD exports often round coordinates to 1e-4..1e-3 mm.
JOIN_TOL_DXF = 1e-3

#: Slits whose directions differ by more than this (rad) are not parallel.
PARALLEL_TOL = math.radians(0.05)

#: A closed piece is a slot (a slit with width) if it is this many times longer
#: than wide and fills its minimum rotated rectangle to within the area of
#: rounded ends.
SLOT_ASPECT = 4.0

#: A ribbon counts as buckled iff its chord is shorter than its length by more
#: than this relative amount (below it the elastica is flat to ~1e-4 of l in
#: apex height, and the solver's constraint tolerance is ~1e-12).
BUCKLED_RTOL = 1e-8

#: |K| R^2 (R = X_span / 2) below this counts as zero Gaussian curvature (a
#: cylinder): the geometric-mean radius of curvature is then above ~3.2 R, where
#: a sphere of the sheet's size has |K| R^2 = 1.
K_ZERO_TOL = 0.1

#: An end edge may lean from the Y direction by this slope (dx/dy) and still count
#: as perpendicular to X: hand-drawn or rotated DXF outlines carry such noise
#: (0.02 mm over a 20 mm edge), while a round end within it would need a radius
#: of curvature above ``w_b / (2 * slope)`` along the whole edge, i.e. be flat.
END_EDGE_SLOPE = 1e-3

#: A target end whose backbone drops by more than this share of its height within
#: ``CAP_WINDOW`` of the length from the end is a flat cap (a wall across X): a
#: round end of radius R drops only sqrt(2 R window) there (a third of the
#: height for the droplet's), a cap all of it.
CAP_DROP = 0.5
CAP_WINDOW = 0.01

#: Strain above which a design gets a warning: the paper's sheets reach 1.47 (the
#: biconcave one), the mapping and the models are checked to about there.
MAX_VALID_STRAIN = 1.5

#: Fewest ribbons a design may have without a warning: with fewer, straight
#: ribbons sample the surface too coarsely to stand for it.
MIN_RIBBONS = 5

#: A search's candidate counts as better than another only by more than this
#: relative margin: a gain of 1e-15 is rounding, and which way rounding falls
#: differs between machines' BLAS kernels (one found the vase "improved" by
#: 4e-15 where another found nothing).
IMPROVEMENT_RTOL = 1e-9

#: A lower bound computed with other arithmetic than the quantity it bounds (the
#: surface distance's bound, numpy's sums against scipy's compiled search) is
#: rounded down by this relative margin, many times any rounding between them.
BOUND_RTOL = 1e-9

#: Peak strains within this relative difference are the same peak (the mirror
#: images on a symmetric sheet, apart by the solver's rounding): the one reported
#: is the lowest in x, then y, so that rounding cannot move it to the other side.
PEAK_TIE_RTOL = 1e-6
