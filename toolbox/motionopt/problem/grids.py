"""The fixed fine grid of the kinematic rows (light: the study schema takes its default from here)."""

# kinematic rows (ground clearance, half planes) also hold on a fixed grid this many times finer
# than the constraint points (1: the constraint points only): between-point dips need no round
GRID_FACTOR = 3
