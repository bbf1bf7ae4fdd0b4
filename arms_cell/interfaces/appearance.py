"""How the meat looks to the cell's camera: the colours the renderer gives it, and the colour
model the image-based vision segments with (the contract between the two).

On real beef the aponeurosis between two muscles is a pearly, yellowish-white membrane against
the red muscle; the renderer draws every intact link as a strip of membrane between its two
nodes, so the valley shows from above as a light band at the top of the remaining links.
"""

from __future__ import annotations

#: Beef muscle, RGBA in [0, 1] (both muscles alike, as on the carcass).
MUSCLE_RGBA = (0.62, 0.13, 0.13, 1.0)
#: The aponeurosis membrane, RGBA in [0, 1].
APONEUROSIS_RGBA = (0.95, 0.92, 0.75, 1.0)
