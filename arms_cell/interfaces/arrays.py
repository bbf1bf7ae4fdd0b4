"""The cell's message fields as numpy arrays, read from the messages the nodes receive and from
those a bag reader decodes alike (only the fields are used, not the ROS classes)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: sensor_msgs/Image encodings of the camera's images, by numpy dtype and channel count.
IMAGE_ENCODINGS = {(np.dtype(np.uint8), 3): "rgb8", (np.dtype(np.float32), 1): "32FC1"}
IMAGE_DTYPES = {encoding: (dtype, channels) for (dtype, channels), encoding in IMAGE_ENCODINGS.items()}


def points_of_path(msg: Any) -> np.ndarray | None:
    """(M, 3) points of a nav_msgs/Path; None for an empty one."""
    if not msg.poses:
        return None
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in msg.poses])


#: The fields of a plain point cloud, and of /sim/link_nodes: every link's two nodes, with
#: ``intact`` 1.0 for a link neither cut nor broken, else 0.0.
XYZ_FIELDS = ("x", "y", "z")
LINK_NODE_FIELDS = ("x", "y", "z", "intact")


def points_of_cloud(msg: Any, fields: tuple[str, ...] = XYZ_FIELDS) -> np.ndarray:
    """(N, F) points of a sensor_msgs/PointCloud2 of the float64 ``fields`` (F of them), in that
    order; ValueError for another layout."""
    names = [f.name for f in msg.fields]
    if names != list(fields) or msg.point_step != 8 * len(fields):
        raise ValueError(f"expected a float64 {', '.join(fields)} cloud, got fields {names}")
    return np.frombuffer(bytes(msg.data), dtype="<f8").reshape(-1, len(fields)).copy()


def pixels_of_image(msg: Any) -> np.ndarray:
    """The pixels of an rgb8 or 32FC1 sensor_msgs/Image: (H, W, 3) uint8 or (H, W) float32.

    Raises ValueError on another encoding or a size that does not match."""
    if msg.encoding not in IMAGE_DTYPES:
        raise ValueError(f"image encoding {msg.encoding!r}: expected one of {sorted(IMAGE_DTYPES)}")
    dtype, channels = IMAGE_DTYPES[msg.encoding]
    if msg.step != msg.width * channels * dtype.itemsize or len(msg.data) != msg.step * msg.height:
        raise ValueError(f"image of {len(msg.data)} bytes for {msg.width} x {msg.height} {msg.encoding}, "
                         f"step {msg.step}")
    pixels = np.frombuffer(bytes(msg.data), dtype=dtype.newbyteorder(">" if msg.is_bigendian else "<"))
    shape = (msg.height, msg.width) if channels == 1 else (msg.height, msg.width, channels)
    return pixels.astype(dtype, copy=False).reshape(shape)
