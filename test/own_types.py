"""rosbags' type store of ROS 2 Jazzy with the package's own messages (arms_cell_interfaces)
registered from the .msg files `make setup` installs: an independent reader of our types."""

from __future__ import annotations

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

OWN_PACKAGE = "arms_cell_interfaces"


def typestore() -> Typestore:
    """Jazzy's types and every message of arms_cell_interfaces."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for path in sorted((Path(get_package_share_directory(OWN_PACKAGE)) / "msg").glob("*.msg")):
        store.register(get_types_from_msg(path.read_text(), f"{OWN_PACKAGE}/msg/{path.stem}"))
    return store
