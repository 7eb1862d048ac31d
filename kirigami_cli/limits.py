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

#: Boundary segments per half of the forward model that ``predict`` accepts; the
#: energy model's solver works on dense matrices of this size, O(N^3) a step.
MIN_BOUNDARY_SAMPLES = 8
MAX_BOUNDARY_SAMPLES = 1024

#: Largest ``--polish`` budget: energy-model solves of the surface-distance
#: search, each with a surface distance (about 0.1 s each here).
MAX_POLISH = 2000

#: Resolution of a PNG (dots per inch; a 10x8 inch figure at 1200 dpi is ~115
#: megapixels).
MIN_DPI = 10
MAX_DPI = 1200

#: Coordinates farther than this from the origin are refused (mm): the size
#: limit of a sheet (``MAX_SIZE``, 1.5 m) a thousand times over, so that
#: a drawing in mm read as metres is still read (and warned about), while the
#: coordinates keep a resolution far below :data:`JOIN_TOL_DXF`.
MAX_COORD = 1000.0 * MAX_SIZE

#: Blocks inserted in blocks are exploded down to this depth.
MAX_BLOCK_DEPTH = 16

#: Most entities a drawing may have, counting each copy a block insert makes:
#: a 64 MiB DXF holds about 400,000 LINEs; block references must not multiply
#: that without bound.
MAX_ENTITIES = 500_000

#: A sheet whose longest side (mm, after unit conversion) is outside this range
#: is probably read in the wrong units: a warning says so.
PLAUSIBLE_SIZE = (2.0, 2000.0)

#: Size limits of input files, bytes. A target is a few kB; a CSV curve of 10^5
#: points is ~3 MB; a DXF of 50,000 slits is ~8 MB.
MAX_TARGET_BYTES = 1 << 20
MAX_CSV_BYTES = 16 << 20
MAX_REPORT_BYTES = 4 << 20
MAX_DXF_BYTES = 64 << 20

#: Longest name, in characters and in UTF-8 bytes: output files add at most
#: ``-front.csv``, and their temporaries (a dot, the file name, a dot, eight
#: random characters, ``.tmp``) must stay within the 255-byte file-name limit of
#: common filesystems.
MAX_NAME_CHARS = 120
MAX_NAME_BYTES = 200

#: Largest mesh refinement of the 3D model: 6 makes a 30 mm circle about
#: 100,000 unknowns, minutes per strain on one core.
MAX_REFINEMENT = 6

#: Units of a multi-unit sheet.
MAX_UNITS = 64
