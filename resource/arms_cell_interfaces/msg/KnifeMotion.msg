# The knife's desired motion from sim time t0 on: a straight move or a passage along the guide
# line. Both are at rest at their ends (quintic timing over the duration). The fields of the
# other kind are zero.

uint8 KIND_MOVE=0     # start -> end in a straight line, the rotation along the shortest arc
uint8 KIND_PASSAGE=1  # along y = a0 + a1 x + a2 x^2 at z = knife_height, from x_start to x_end

uint8 kind
float64 t0        # s, sim time at which the motion starts
float64 duration  # s, > 0

# KIND_MOVE: the tool frame's origin (m, world) and rotation (world from tool, row-major) at
# the start and at the end of the move.
geometry_msgs/Point start
geometry_msgs/Point end
float64[9] start_rotation
float64[9] end_rotation

# KIND_PASSAGE: the guide line's coefficients [a0 (m), a1 (1), a2 (1/m)] in the world's xy
# plane, the passage's ends along x (m, either direction) and the knife's height z (m, world).
# The knife's x axis is tangent to the line, its z axis points down (see docs/model.md).
float64[3] line_coefficients
float64 x_start
float64 x_end
float64 knife_height
