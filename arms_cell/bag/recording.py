"""What the cell's recorder records, and its parameters (no ROS needed to read them)."""

from __future__ import annotations

from arms_cell.interfaces.topics import ALL_TOPICS
from arms_cell.params import ParamSpec

#: The metadata.yaml custom_data key holding the run's parameter file.
PARAMS_KEY = "arms_cell.params_yaml"

TOPIC_TYPES = {topic.name: topic.msg_type for topic in ALL_TOPICS}
RECORDER_SPECS = [
    ParamSpec("recorder.output", "", "bag directory to create (required); must not hold a bag"),
    ParamSpec("recorder.topics", list(TOPIC_TYPES), "topics to record, from the cell's topic table",
              choices=tuple(TOPIC_TYPES)),
    ParamSpec("recorder.compression", "zstd", "chunk compression",
              choices=("zstd", "lz4", "none")),
    ParamSpec("recorder.qos_depth", 10000, "keep-last depth of each subscription", low=1),
    ParamSpec("recorder.chunk_size", 1 << 20, "uncompressed bytes per MCAP chunk", low=1),
    ParamSpec("recorder.flush_period", 1.0,
              "longest wall-clock time (s) a message waits in an unfinished chunk", low=0.001),
    ParamSpec("recorder.params_file", "", "parameter file of the run, kept in the bag's metadata "
              f"(custom_data '{PARAMS_KEY}') so the bag alone can be analysed; empty: none"),
]
