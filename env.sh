# Source me: `. ./env.sh` opens a shell where arms_cell's executables, rclpy and (where a
# ROS 2 command line is installed) `ros2 run arms_cell ...` work. Run `make setup` first.
ARMS_CELL_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$ARMS_CELL_ROOT/.venv/bin/python" ]; then
    echo "arms_cell: no environment yet; run 'make setup' in $ARMS_CELL_ROOT" >&2
    return 1 2>/dev/null || exit 1
fi
. "$ARMS_CELL_ROOT/.venv/bin/activate"
# The ROS wheels keep message definitions and an ament index in the venv prefix; colcon
# installs arms_cell (executables in lib/arms_cell, share data, ament index) into install/,
# and tf2_msgs where `make setup` built it (its C type supports in install/lib, which
# install/setup.sh puts on LD_LIBRARY_PATH; the wheels find their own libraries themselves).
if [ -f "$ARMS_CELL_ROOT/install/setup.sh" ]; then
    COLCON_CURRENT_PREFIX="$ARMS_CELL_ROOT/install" . "$ARMS_CELL_ROOT/install/setup.sh"
fi
# colcon's hooks leave an empty entry (the current directory, to the loader) when they start
# LD_LIBRARY_PATH: drop it.
case "${LD_LIBRARY_PATH:-}" in
    *:) export LD_LIBRARY_PATH="${LD_LIBRARY_PATH%:}" ;;
esac
case ":${AMENT_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$VIRTUAL_ENV" ;;
esac
# Without the ros2 command line, the executables are run directly from lib/arms_cell.
case ":$PATH:" in
    *":$ARMS_CELL_ROOT/install/lib/arms_cell:"*) ;;
    *) export PATH="$ARMS_CELL_ROOT/install/lib/arms_cell:$PATH" ;;
esac
# Keep DDS discovery on this machine unless the user asks otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# The arms' matrices are 7x7: BLAS threads only contend with the cell's other processes.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
