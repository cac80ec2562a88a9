"""Every default tolerance and physical constant of ssk, in one place (SI units)."""

# --- drawing (paper space, metres) -------------------------------------------------------
SVG_USER_UNIT = 0.0254 / 96.0          # one SVG px (CSS: 96 px per inch), metres
ARC_TOLERANCE = 1e-6                   # arcs -> cubic Beziers, max deviation, metres
SAMPLE_TOLERANCE = 1e-4                # de Casteljau flatness, metres (0.1 mm)
CLIP_MARGIN = 1e-9                     # clip regions and the page grown by this, metres (edges kept)
CLIP_TOLERANCE = 1e-5                  # curves flattened for clipping, fill areas and hatching, metres
SAMPLE_MAX_SPACING = 5e-3              # longest step between drawing points, metres (5 mm)
PEN_MEDIAN_WINDOW = 5                  # paper IV-A: median filter, five points
PEN_COLLINEAR_TOLERANCE = 2e-4         # a point within this of its neighbours' chord is dropped, m
PEN_SPATIAL_SIGMA = 1e-3               # bilateral filter, spatial kernel sigma, metres
PEN_PRESSURE_SIGMA = 0.1               # bilateral filter, pressure (range) kernel sigma
PEN_PRESSURE_TOLERANCE = 0.05          # a pressure change above this keeps a point in co-linear removal

# --- surface and mapping ----------------------------------------------------------------
MERGE_TOLERANCE = 1e-9                 # duplicate vertices, metres
CHORD_TOLERANCE = 5e-4                 # straight move between poses vs surface, metres
DEGENERATE_AREA = 1e-14                # triangle area below which a face is degenerate, m^2

# --- robot ------------------------------------------------------------------------------
IK_POSITION_TOLERANCE = 2e-3           # metres
IK_ANGLE_TOLERANCE_DEG = 2.0           # pen axis error, degrees
REACH_RESOLUTION = 0.05                # metres, paper VI-B
PEN_LENGTH = 0.12                      # flange to pen tip, metres

# --- simulation -------------------------------------------------------------------------
PEN_FORCE = 2.5                        # newtons, paper VII-A

# --- limits on what is read and made (hostile or mistaken input; raise with the named option) ---
MAX_INPUT_BYTES = 2_000_000_000        # largest input file read, bytes
ARTIFACT_MAX_VALUES = 60_000_000       # numbers one artifact file may declare (about 480 MB of float64)
ARTIFACT_MAX_CHUNK_BYTES = 64_000_000   # one HDF5 chunk, decompressed whole whatever is read of it
ARTIFACT_MAX_COMPRESSION = 2000.0      # declared bytes per stored byte a dataset may claim (gzip tops out near 1000)
PLAUSIBLE_COORDINATE = 1e4             # |coordinate| above this many metres is not a wall or a drawing
RAW_COORDINATE_LIMIT = 1e9             # |coordinate| of a mesh/scan file, in whatever unit it uses
UNIT_TOLERANCE = 1e-6                  # |norm - 1| allowed of stored unit normals and quaternions
MAX_POINTS = 2_000_000                 # drawing points / poses a stage may make (--max-points)
MAX_CANDIDATES = 200_000               # cover: candidate base circles (--candidates)
MAX_CANVAS_POINTS = 5_000_000          # canvas: simulated scan points (--points)
MAX_USE_ELEMENTS = 200_000             # SVG: element instances drawn, counting each <use> copy
MAX_SVG_SEGMENTS = 1_000_000           # SVG: path segments after <use> expansion
