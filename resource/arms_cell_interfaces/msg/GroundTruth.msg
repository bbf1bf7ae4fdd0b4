# What the simulator knows at the state of one control period (/sim/ground_truth, every
# period), for measuring a run, never for control. header.stamp is the state's time (step
# k = stamp / dt); frame_id is "world". Counts are totals since the run's start.

std_msgs/Header header

float64 guide_error      # m, the knife's signed xy distance to the true valley; NaN off the object
uint32 links_intact      # spring-damper links still joining the two muscles
float64 pulling_speed    # m/s, speed of the pulling tool
uint32 damage_events     # knife entries into a muscle
uint32 links_cut         # links cut by the knife
uint32 links_broken      # links torn by the pull (overstretched)
uint32 torque_clamps_cutting  # commands with a joint clamped to its torque limit, cutting arm
uint32 torque_clamps_pulling  # the same, pulling arm
float64 damage_max_depth      # m, deepest knife entry into a muscle
geometry_msgs/Point knife_position    # m, world: the knife's tool frame
geometry_msgs/Point pulling_position  # m, world: the pulling frame
uint32 limit_crossings_cutting  # periods with a joint beyond its position limit, cutting arm
uint32 limit_crossings_pulling  # the same, pulling arm
float64 face_clearance  # m, knife to the nearer muscle face where the valley is wider than 2d; else NaN
