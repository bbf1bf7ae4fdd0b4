"""Parameters of the recorder (the cell's MCAP bag)."""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, param
from arms_cell.interfaces.topics import ALL_TOPICS

#: The metadata.yaml custom_data key holding the run's parameter file.
PARAMS_KEY = "arms_cell.params_yaml"

TOPIC_NAMES = [topic.name for topic in ALL_TOPICS]


@dataclass(frozen=True)
class RecorderParams(ParamGroup):
    """What the recorder writes, and how."""

    output: str = param("", "bag directory to create (required); must not hold a bag")
    topics: tuple[str, ...] = param(list(TOPIC_NAMES), "topics to record, from the cell's topic table",
                                    choices=tuple(TOPIC_NAMES))
    compression: str = param("zstd", "chunk compression", choices=("zstd", "lz4", "none"))
    qos_depth: int = param(10000, "keep-last depth of each subscription", low=1)
    chunk_size: int = param(1 << 20, "uncompressed bytes per MCAP chunk", low=1)
    flush_period: float = param(1.0, "longest wall-clock time (s) a message waits in an unfinished chunk", low=0.001)
    params_file: str = param("", "parameter file of the run, kept in the bag's metadata "
                             f"(custom_data '{PARAMS_KEY}') so the bag alone can be analysed; empty: none")
