"""Defaults the command line and the library share: each value once.

The ``kirigami`` options take their ``default=`` (and the choices they offer)
from here, and so do the library's keyword defaults, so the two cannot drift
apart. Plain Python only: the command line reads this module before it imports
any numerics. Lengths in mm.
"""

# ------------------------------------------------------------------ design

#: Inverse methods, cheapest first; ``auto`` tries the others in this order.
METHODS = ("affine", "local", "optimize", "auto")
#: The methods that search (their summary says how long they took).
SEARCHING_METHODS = ("optimize", "auto")

#: Default inverse method: the paper's affine map (Eq. 8).
METHOD = "affine"

#: Shape tolerance of ``auto``: the surface distance between prediction and
#: target (both ways, the whole sheet), % of target length.
TOLERANCE = 3.0

#: A verified design whose predicted surface misses the target's by more than this
#: (% of target length) is refused: the file would not make the shape.
MAX_ERROR = 20.0

#: Boundary segments per half in the energy-based forward model (verification,
#: refinement and ``kirigami predict``).
BOUNDARY_SAMPLES = 128

#: Stations of the outline's half-width profile that ``optimize`` adjusts. More,
#: up to one per ribbon, found no sheet closer to the target on the bundled and
#: bench targets (``bench/stations_table.py``): the distance left sits at the
#: sheet's ends.
OPTIMIZE_STATIONS = 6

#: Energy-model solves ``optimize`` spends on the surface distance itself after
#: its least squares (``--polish``): none by default, since each costs about
#: five of the least squares' trials for tenths of a % of length (README).
POLISH = 0

#: Slits shorter than this many ribbon widths are not cut when the sheet gives no
#: ``min_slit_length`` (target and ``[precursor]`` files alike,
#: docs/target-format.md): a ribbon shorter than about four widths is a plate,
#: not a slender elastica.
MIN_SLIT_LENGTH_WIDTHS = 4.0

#: Narrowest ribbon of the graded ends ``optimize`` tries where the target file
#: sets no ``end_ribbon_width``, as a share of the ribbon width.
GRADED_END_SHARE = 0.5

# ------------------------------------------------------------- the laser job

#: How slits are cut: single centre lines (the beam's kerf is the cut) or closed
#: slots of the cut width.
SLIT_STYLES = ("line", "slot")
SLIT_STYLE = "line"

#: Laser kerf (mm); 0 leaves compensation to the laser software.
KERF = 0.0

#: SVG stroke width (mm): a hairline, which laser software reads as "cut".
STROKE_WIDTH = 0.01

#: Blank border around an SVG drawing (mm).
SVG_MARGIN = 1.0

#: Smallest ligament (mm). 0.5 mm is two thirds of the narrowest ribbons the
#: paper cut (0.75 mm, in 0.127 mm PET) and four thicknesses of that film:
#: narrower strips are fragile to handle, and a laser's melted edge takes a
#: noticeable share of them.
MIN_LIGAMENT = 0.5

#: Grip tab width along Y (mm) and pin-hole diameter (mm): a 3 mm hole takes an
#: M3 screw or a 3 mm dowel pin, and 10 mm leaves 3.5 mm of material on either
#: side of it.
GRIP_TAB_WIDTH = 10.0
GRIP_HOLE_DIAMETER = 3.0

# ------------------------------------------------------------------ outputs

#: What ``kirigami design`` can write, and writes unless told otherwise.
DESIGN_FORMATS = ("dxf", "svg", "json", "png")
DESIGN_OUTPUTS = ("dxf", "svg", "json")

#: What ``kirigami predict`` can write, and writes unless told otherwise.
PREDICT_FORMATS = ("ply", "obj", "stl", "csv", "png", "json")
PREDICT_OUTPUTS = ("ply", "csv", "png", "json")

# ------------------------------------------------------------------ predict

#: Forward models of ``kirigami predict``: the planar ones, whose boundary is an
#: inextensible elastic rod (energy) or the affine image of the flat one
#: (kinematic), and the 3D model of the whole sheet (shell).
MODELS = ("energy", "kinematic", "shell", "auto")
MODEL = "energy"

#: Each model's known error: the largest apex-height difference from the 3D
#: model at refinement 2, % of the sheet's length, over the three Fig. 1 sheets
#: and the bundled droplet and vase, measured by ``make fidelity`` (README, "The
#: fidelity ladder"); the 3D model's own is refinement 1 against 2 (the droplet's).
#: ``--model auto`` takes the cheapest model whose known error is within
#: ``--tolerance``, and the 3D model when none is.
KNOWN_ERROR = {"kinematic": 10.5, "energy": 9.8, "shell": 2.3}

#: Cheapest first.
LADDER = ("kinematic", "energy", "shell")

#: Models ``kirigami design --verify-model`` checks a design with: the planar
#: energy model (default), or the 3D model of the whole sheet (seconds to minutes).
VERIFY_MODELS = ("energy", "shell")
VERIFY_MODEL = "energy"

#: The 3D model's mesh refinement (each ribbon 2 x this many elements wide).
MESH_REFINEMENT = 1

#: How the 3D model's grips hold the sheet: ``point`` holds the material within
#: the grip size of each grip point (where the grip axis leaves the sheet)
#: rigidly, as the planar models hold a point and its tangent; ``jaw`` adds the
#: faces of a pair of jaws: everything within the grip size of an end stays in
#: the grip plane, free to slide in it (a sheet held so cannot roll about its
#: grip axis); ``clamp`` holds everything within the grip size of each
#: X-extreme rigidly.
GRIPS = ("point", "jaw", "clamp")

#: Where a sheet on a knee (a ``[knee]`` table) is bonded to the skin: its four
#: corners (the paper's heater), or the middles of its two ends.
KNEE_BONDS = ("corners", "ends")
GRIP = "point"
