"""The live view of a running cell for Foxglove, with no ROS install (the Foxglove SDK's
WebSocket server; :mod:`arms_cell.view.server`)."""
