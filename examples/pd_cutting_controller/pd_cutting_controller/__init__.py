"""A Cartesian PD cutting controller for the arms_cell graph's cutting_controller role."""
