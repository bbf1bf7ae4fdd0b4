"""What crosses between the cell's processes and into its bags: the topic table, sim-time
stamps and the ground-truth vector. Plain Python and numpy (no rclpy), usable offline."""
