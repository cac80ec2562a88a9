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
CIRCLE_MARGIN = 1e-9                   # a Delaunay circumdisk counts as inside a strip (its centre off a cut) by this x the chart size
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}   # --units: metres per unit
WALL_MAX_SPAN = 30.0                   # a wall wider or taller than this warns about --units, m
WALL_MAX_DEPTH = 5.0                   # ... or deeper than this in its thinnest extent, m
WALL_MIN_SPAN = 0.05                   # ... or smaller than this across, m
WALL_TYPICAL_SPAN = 2.0                # the --units suggested first gives the size nearest this, m
# where the drawing lies: σ1/σ2 p95 or an area ratio outside this band warns (visible distortion)
DRAWING_CONFORMAL_P95 = 1.05
DRAWING_AREA_RATIO = (0.95, 1.05)

# --- robot ------------------------------------------------------------------------------
IK_POSITION_TOLERANCE = 2e-3           # metres
IK_ANGLE_TOLERANCE_DEG = 2.0           # pen axis error, degrees
REACH_RESOLUTION = 0.05                # metres, paper VI-B
PEN_LENGTH = 0.12                      # flange to pen tip, metres

# --- simulation -------------------------------------------------------------------------
PEN_FORCE = 2.5                        # newtons, paper VII-A

# --- re-localisation (sim/localize) ------------------------------------------------------
SCAN_NOISE = 1e-3                      # m, std of a simulated range reading (industrial 3-D laser)
LOCALIZE_MIN_POINTS = 200              # scan points on the wall model below which it is refused
LOCALIZE_OBSERVABLE = 0.05             # RMS normal component of a unit motion a constrained direction must show
LOCALIZE_MAX_CORRECTION = (0.3, 0.35)  # m, rad: a match farther than this from odometry is refused
LOCALIZE_FLOOR_BAND = 0.05             # m: scan points below this height are the floor (drop them)
LOCALIZE_ODOMETRY = (0.03, 2.0)       # m, deg: odometry's std assumed where none is given (the search around the plan)
LOCALIZE_SEARCH_SIGMAS = 2.0           # other matches are sought this many odometry stds from the plan
LOCALIZE_AMBIGUOUS = 2.0               # a second match whose robust cost is within this factor of the best: ambiguous
LOCALIZE_DISTINCT = (0.005, 0.005)     # m, rad: two matches farther apart than this (in fixed directions) are distinct
LOCALIZE_EDGE_GATE = 0.02              # m: a reading this far beyond the model wall along its ray was not blocked by it
LOCALIZE_EDGE_WIDTH = 0.002            # m: an edge bracket at most this wide fixes a slide (error <= half of it)
LOCALIZE_FLOOR_MIN = 200               # floor readings needed to measure the sensor's height and tilt from the floor
LOCALIZE_FLOOR_LEVEL = 10.0            # deg: a floor reading's local patch is this level (the wall's foot is not)
LOCALIZE_MOUNT_SIGMA = (0.001, 0.00087)  # m, rad: a calibrated mount's height and tilt (1 mm, 0.05 deg)
LOCALIZE_FLOOR_TRUST = (0.05, 0.05)    # m, rad: a floor fit farther than this from the declared mount is not the floor's
LOCALIZE_FLOOR_SPREAD = 0.2            # m: RMS extent of those readings along each floor direction (else tilt and height mix)
SEAM_WINDOW = 0.01                     # m of path on each side of a split the seam error averages over

# --- limits on what is read and made (hostile or mistaken input; raise with the named option) ---
MAX_INPUT_BYTES = 2_000_000_000        # largest input file read, bytes
ARTIFACT_MAX_VALUES = 60_000_000       # numbers one artifact file may declare (about 480 MB of float64)
ARTIFACT_MAX_CHUNK_BYTES = 64_000_000   # one HDF5 chunk, decompressed whole whatever is read of it
ARTIFACT_MAX_COMPRESSION = 2000.0      # declared bytes per stored byte a dataset may claim (gzip tops out near 1000)
PLAUSIBLE_COORDINATE = 1e4             # |coordinate| above this many metres is not a wall or a drawing
PLAUSIBLE_AREA = PLAUSIBLE_COORDINATE ** 2  # m^2: an area above this is not a wall's
RAW_COORDINATE_LIMIT = 1e9             # |coordinate| of a mesh/scan file, in whatever unit it uses
UNIT_TOLERANCE = 1e-6                  # |norm - 1| allowed of stored unit normals and quaternions
MAX_POINTS = 2_000_000                 # drawing points / poses a stage may make (--max-points)
MAX_CANDIDATES = 200_000               # cover: candidate base circles (--candidates)
MAX_CANVAS_POINTS = 5_000_000          # canvas: simulated scan points (--points)
MAX_USE_ELEMENTS = 200_000             # SVG: element instances drawn, counting each <use> copy
MAX_SVG_SEGMENTS = 1_000_000           # SVG: path segments after <use> expansion

# --- plan (ssk cover): the defaults of plan/options.CoverOptions ---------------------------
COVER_CANDIDATES = 2000                # random candidate base circles sampled before topping up
COVER_TIME_LIMIT = 60.0                # s, the ILP's time limit
COVER_SPEED_FRACTION = 0.2             # share of the joint speed limits for the time estimate (paper: 20 %)
BASE_SPEED = 0.3                       # m/s, the mobile base's driving speed
BASE_CLEARANCE = 0.25                  # m, the base backs off this far from the wall before driving
DRAW_SPEED = 0.05                      # m/s, drawing speed along the path
MODEL_ERROR = 0.05                     # m, the wall lies within ± this of its model (paper: 5 cm)
PEN_CHANGE_TIME = 60.0                 # s an operator needs to change the pen
FACING_DEG = 60.0                      # deg, a wall point is covered only with the base heading this near -normal
MARGIN_CLEARANCE = 0.02               # m, the default pen lift clears the model-error margin by this much
SESSION_CLOSE_TIME = 120.0             # s to end a work session: arm tucked, pen capped, base parked (plus the lift down)
REPARK_ERROR = (0.05, 2.0)             # m, deg (1 sigma): a base driven away overnight and parked at the wall again by an operator on floor marks (an assumption: a hand-driven holonomic base stops within a few cm and degrees of a taped mark; twice the xy of LOCALIZE_ODOMETRY, a mobile base's odometry over a short drive)
SESSION_OPEN_TIME = 120.0              # s to open the next one: the base back at the wall, scanned and re-localised

# --- run (ssk simulate): the defaults and bounds of sim/options.SimOptions ------------------
SIM_OFFSET = 0.08                      # m, γz: the virtual target's depth beyond the modelled surface (Eq. 7)
SIM_RATE = 1000.0                      # Hz, physics and control (below 400 Hz the pen bounces off the wall)
SIM_RATE_RANGE = (400.0, 10000.0)      # Hz, the rates simulate accepts
SIM_WORKERS = 2                        # processes drawing the plan's pieces (the run does not depend on it)
SIM_MAX_FORCE = 50.0                   # N, beyond it a felt pen crushes (the paper draws at about 2.5 N)
SIM_MAX_SPEED = 0.5                    # m/s, the largest drawing speed simulate accepts
SIM_MAX_OFFSET = 0.5                   # m, the largest γz simulate accepts

# --- reach map (ssk reach): the defaults of robot/options.ReachOptions ----------------------
REACH_CONE_DEG = 15.0                  # deg, half-angle of the pen-axis cone every cell must reach
REACH_Z_RANGE = (0.75, 1.25)           # m, the height slab of the canvas (world z)
REACH_SAFETY = 0.05                    # m, margin added to the base bounding circle B
COVER_WORKERS = 2                      # processes verifying a facade's poses by IK (the plan does not depend on it)
REACH_WORKERS = 2                      # worker processes (the map does not depend on it)

# --- plausible values inside artifacts (validate(): beyond these a file is crafted or damaged) ---
PLAUSIBLE_DURATION = 1e8               # s (3 years): |time| of a plan, a run or a pen change
PLAUSIBLE_FORCE = 1e6                  # N: pen forces of a run (a physics blow-up stays far below)
PLAUSIBLE_SPEED = 100.0                # m/s: drawing and base speeds of a plan
PLAUSIBLE_LIFT = 10.0                  # m: a plan's lift travel and heights, the pen-up hop and travel
PLAUSIBLE_RATIO = 1e6                  # distortion ratios (sigma1/sigma2, area ratios), rates, factors
SENSOR_POSE_MAX_OFFSET = 10.0          # m: |x|, |y|, |z| of --sensor-pose in the base frame (a sensor on the robot)
SENSOR_POSE_MAX_ANGLE = 100.0          # rad: |roll|, |pitch|, |yaw| of --sensor-pose
BASE_ERROR_MAX_XY = 1.0                # m: --base-error's x/y standard deviation (odometry, not teleportation)
BASE_ERROR_MAX_YAW = 90.0              # deg: --base-error's yaw standard deviation
FIT_MIN_SIZE = 1e-3                    # m: place --fit refuses a drawing it could fit only smaller than this (centre on the edge)

# --- raster images to strokes (drawing/raster) ---------------------------------------------
# 2 mm: the line of a bullet-tip paint marker (Posca PC-5M class, 1.8-2.5 mm), the pen a wall
# robot holds; finer pens make a mural of millions of strokes, broader ones lose a face's detail
RASTER_PEN_WIDTH = 0.002               # --pen-width default, metres
RASTER_DPI = 96.0                      # pixels per inch of an image that states none (CSS px, as SVG)
RASTER_MAX_PIXELS = 40_000_000         # width x height of an image decoded (--max-pixels; ~0.5 GB of float32 RGB)
RASTER_MAX_GRID = 6_000_000            # cells of a style's working grid (coarser cells beyond, still per pen width)
RASTER_MAX_STIPPLES = 300_000          # stipple-tsp dots (more: fewer dots, each standing for more tone; warned)
RASTER_MIN_DARKNESS = 1.0 / 64.0       # tone below this is paper (hatch and flow draw nothing there)
RASTER_BLANK = 1.0 / 255.0             # an image whose darkness never exceeds this is blank
RASTER_VIEWING_PEN_WIDTHS = 10000.0    # tone fidelity seen from this many pen widths away (20 m for 2 mm:
                                       # 1 arcmin spans 2.9 pen widths, hatches of coverage >= 1/3 fuse) ...
RASTER_ACUITY = 1.0 / 60.0             # ... by an eye resolving 1 arcminute (degrees): 0.87 mm at 3 m
RASTER_KNN = 10                        # candidate neighbours of 2-opt / Or-opt moves

# --- the drawing side of a scan (surface/side.py) ---
SIDE_PATCHES = 8                       # the convexity guess fits one quadric per cube of side (bbox diagonal / this)
SIDE_CURVED_SHARE = 0.3                # the shape tells the side when at least this share of the area is in curved patches
SIDE_GUESS_AGREEMENT = 0.75            # ... and at least this share of that area bulges the same way
SIDE_STATION_AGREEMENT = 0.9           # under this share of the area facing the station that saw it: warn
SIDE_REFUSE_SHARE = 0.25               # stations decided, and at most this share of the area faces --viewpoint: refused
SIDE_GRAZING_COSINE = 0.1              # a station sees a point only under this |cos| of incidence or more (--scanner)
SITE_SHIFT = 1000.0                    # m: a wall beyond PLAUSIBLE_COORDINATE is moved by its centre rounded to this
VIEW_MAX_LAYERS = 64                   # ssk view: layers drawn as traces of their own; the rest merged into one (a page of 30,000 traces never loads)
CLOUD_MESH_POINTS = 600_000            # a cloud of more points is thinned to cubes leaving about this many before meshing
GHOST_MARGIN = 0.05                    # m: a point another station's nearest return lies this far beyond was seen through
SIM_MIN_FORCE = 0.01                   # N: simulate --force floor (k_z = force / offset: a subnormal force divides by 0)
SIM_MIN_OFFSET = 1e-3                  # m: simulate --offset floor (k_z = force / offset: a subnormal offset makes it inf)
SIM_MIN_SPEED = 1e-3                   # m/s: simulate --speed floor (control steps = path length / (speed dt))

# --- robot cells (robot/cell.py), defaults for what a cell file leaves out ----------------------
CELL_BASE_SPEED = 1.0                  # m/s, a holonomic base's top speed when its URDF joint gives none
CELL_YAW_SPEED = 1.5                   # rad/s, its turning speed likewise
CELL_LIFT_SPEED = 0.05                 # m/s, a lift column's travel (electric columns: 0.02-0.1 m/s)
#: the wall scanner's mount when a cell names none: a mast over the base centre's rear, 1.6 m up,
#: looking forward 20 deg down (x, y, z m, roll, pitch, yaw rad, base frame)
CELL_SCANNER_POSE = (-0.30, 0.0, 1.60, 0.0, 0.35, 0.0)
CELL_PEN_AXIS_DEG = 30.0               # deg, the tip frame's z may lean this far from the last-joint-to-tip line
CELL_MIN_PEN_OFFSET = 0.01             # m, a tip closer than this to the last joint has no pen
CELL_SHELL_MARGIN = 0.005              # m, the reach prefilter's shell: the refined sampled extremes widened by this
MIN_MODEL_ERROR = 0.02                 # m, cover refuses a pose that holds less model-error margin than this
#: bytes of a robot's own mesh files a reach map may carry (robot.embedded): above the meshes of public arm
#: descriptions (pybullet_data's xArm 6: 2.6 MB, Panda: 9 MB with its visuals) with room for fine visual
#: meshes, and small enough that every plan and run carrying the map stays quick to read and write
EMBED_MESH_MAX_BYTES = 64_000_000

# ---- defaults of the drawing, loading and placing options (drawing/options.py, surface/options.py) ----
HATCH_SPACING = 0.003                  # --hatch-spacing default, metres between hatch lines on the drawing as sized
HATCH_ANGLE = 45.0                     # --hatch-angle default, degrees counter-clockwise from paper +x
OUTLIER_NEIGHBORS = 16                 # --outlier-neighbors default: neighbours of the statistical outlier removal
OUTLIER_STD = 2.0                      # --outlier-std default: standard deviations past the mean neighbour distance
# ---- pen tilt (issue 22: cover tilts the pen within the reach cone to win a pose's margin) ----
MAX_TILT_DEG = REACH_CONE_DEG          # --max-tilt default, deg: the most cover tilts a pen from -normal
TILT_STEPS = 3                         # tilt angles tried, evenly up to --max-tilt (5, 10, 15 deg)
TILT_RATE = 200.0                      # deg/m: a tilted pen turns at most this fast along a stroke (2 deg per cm)
