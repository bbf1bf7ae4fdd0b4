"""Parameters of the passage supervisor (§III-A, Table II)."""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, param


@dataclass(frozen=True)
class SupervisorParams(ParamGroup):
    """The passages: their depths and how the knife moves between and along them."""

    depths: tuple[float, ...] = param([0.35, 0.33, 0.31, 0.29, 0.27], "passage depths z_k (Table II), m", 0.0, 1.0)
    max_passages: int = param(7, "passages at most (the last depth repeats)", 1, 100)
    cut_clearance: float = param(0.001, "knife runs this far below each depth, m", 0.0, 0.02)
    table_clearance: float = param(0.0005, "knife never goes closer to the table top, m", 0.0, 0.02)
    table_height: float = param(0.27, "table top z, m", 0.0, 1.0)
    approach_height: float = param(0.38, "knife height between passages, m", 0.0, 1.0)
    retreat_clearance: float = param(0.01, "a cut's retreat lifts the knife this far above the shallowest passage "
                                     "depth (the meat's top), or to approach_height if that is lower: above the "
                                     "passage's far end the cutting arm is at the edge of its workspace, and with the "
                                     "knife down its joint 6 reaches its limit near 0.38 m, m", 1e-3, 1.0)
    move_speed: float = param(0.15, "speed of approach/descent/retreat moves, m/s", 1e-3, 2.0)
    min_move_duration: float = param(0.4, "shortest approach/descent/retreat move, s", 0.01, 10.0)
    cut_speed: float = param(0.08, "mean knife speed along the curve while cutting, m/s", 1e-3, 1.0)
    fit_level_band: float = param(0.005, "the curve (7) is fitted to the guide-line points within this height of "
                                  "the passage's depth, the guide line at that depth (to all of them when fewer than 3 "
                                  "are); 0: to every point, m",
                                  0.0, 1.0)
    end_margin: float = param(0.006, "passage runs this far beyond the line's ends (in x), m", 0.0, 0.1)
    retreat: str = param("auto", "after a cut the knife goes up out of the valley, along the cutting surface's lean to "
                         "the first passage's curve (up), or up and then back "
                         "above the passage's start (to_start: the cutting arm leaves the eye-in-hand camera's view of "
                         "the valley before the next line is taken); auto: to_start with vision.source camera, else up",
                         choices=("auto", "up", "to_start"))
    passage_span: str = param("auto", "each passage runs over its own guide line's extent in x (line), or over the "
                              "widest extent of the lines of the passages so far (widest: the eye-in-hand camera does "
                              "not see the deep levels' ends, hidden under the muscles' leaning faces, though the valley "
                              "is as long as at the top); auto: widest with vision.source camera, else line",
                              choices=("auto", "line", "widest"))
    acquire_timeout: float = param(1.0, "give up when no guide line comes for this long, s", 0.01, 60.0)
    start_delay: float = param(0.3, "time for the pull to build up before the first passage, s", 0.0, 60.0)

    @property
    def retreat_height(self) -> float:
        """z (m) a cut's retreat lifts the knife to: retreat_clearance above the shallowest depth, at
        most approach_height."""
        return min(max(self.depths) + self.retreat_clearance, self.approach_height)

    def depth_of(self, passage: int) -> float:
        """Nominal depth z_k (m) of 1-based passage ``passage`` (the last depth repeats)."""
        return float(self.depths[min(passage, len(self.depths)) - 1])
