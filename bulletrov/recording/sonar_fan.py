"""The sonar fan PNG as a person reads it: the fan picture (:meth:`SonarSensor.fan_image`: time-varied
gain, dB) with the fan's outline, range rings labelled in metres and its dB scale drawn over it, in
colour. The overlay is drawn once per sonar (:class:`FanOverlay`) and blended into every ping's picture.

The picture's geometry is that of :func:`bulletrov.sensors.acoustics.fan_maps`: the sonar at the
bottom centre, forward up, starboard right, ``height`` pixels to the largest range.
"""

from __future__ import annotations

import math

import numpy as np

#: the overlay's colour (BGR, as OpenCV writes it): a soft green, apart from the grey echoes
COLOUR_BGR = (110, 215, 120)
#: ring spacings [m] to choose from (the first that gives at most MAX_RINGS rings)
RING_STEPS = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 500.0)
MAX_RINGS = 6
#: pictures this many pixels high or more carry text (ring labels, the dB scale)
TEXT_FROM_HEIGHT = 200
SUBPIXEL_BITS = 4  #: OpenCV's fixed-point shift for anti-aliased drawing at sub-pixel positions


def ring_step(r_max: float) -> float:
    """The spacing [m] of the range rings: the smallest of :data:`RING_STEPS` with at most
    :data:`MAX_RINGS` rings up to ``r_max``."""
    for step in RING_STEPS:
        if r_max / step <= MAX_RINGS:
            return step
    return RING_STEPS[-1]


def ring_ranges(r_min: float, r_max: float) -> np.ndarray:
    """Ranges [m] of the rings inside the fan (multiples of :func:`ring_step` strictly between r_min
    and r_max; the fan's own arcs at r_min and r_max are its outline)."""
    step = ring_step(r_max)
    k = np.arange(math.floor(r_min / step) + 1, math.ceil(r_max / step))
    rings = k * step
    return rings[(rings > r_min + 1e-9) & (rings < r_max - 1e-9)]


class FanOverlay:
    """Outline, rings, labels and scale of one sonar's fan picture ((height, width) pixels for ranges
    ``r_min``..``r_max`` [m] over ``fov_h`` [rad]), drawn once; :meth:`apply` blends it into a ping."""

    def __init__(self, height: int, width: int, r_min: float, r_max: float, fov_h: float,
                 dynamic_range_db: float) -> None:
        import cv2

        self.shape = (int(height), int(width))
        self.scale = height / r_max  #: pixels per metre
        self._bar: tuple[slice, slice, np.ndarray] | None = None  #: the dB scale's grey ramp (rows, cols, ramp)
        cover = np.zeros(self.shape, dtype=np.uint8)  # how much of each pixel the overlay covers (0-255)
        centre = (width / 2.0 - 0.5, height - 0.5)  # the sonar, in pixel coordinates (x right, y down)
        half = math.degrees(fov_h) / 2.0
        one = 1 << SUBPIXEL_BITS

        def px(x: float, y: float) -> tuple[int, int]:
            return int(round(x * one)), int(round(y * one))

        def arc(r: float, thickness: int = 1) -> None:
            rad = int(round(min(r * self.scale, height - 1.0) * one))  # the outer arc inside the picture
            cv2.ellipse(cover, px(*centre), (rad, rad), 0.0, -90.0 - half, -90.0 + half, 255, thickness,
                        cv2.LINE_AA, SUBPIXEL_BITS)

        def at(r: float, bearing_deg: float) -> tuple[float, float]:
            b = math.radians(bearing_deg)
            return centre[0] + r * self.scale * math.sin(b), centre[1] - r * self.scale * math.cos(b)

        for r in (r_min, r_max):
            arc(r)
        for side in (-half, half):
            cv2.line(cover, px(*at(r_min, side)), px(*at(r_max, side)), 255, 1, cv2.LINE_AA, SUBPIXEL_BITS)
        rings = ring_ranges(r_min, r_max)
        for r in rings:
            arc(float(r))
        if height >= TEXT_FROM_HEIGHT:
            font, size = cv2.FONT_HERSHEY_SIMPLEX, max(0.3, height / 1400.0)
            for r in [*rings, r_max]:  # inside the fan, along its port edge, just short of each ring
                x, y = at(float(r) - 0.012 * r_max, -half + 3.0)
                (_, th), _ = cv2.getTextSize("0", font, size, 1)
                cv2.putText(cover, f"{r:g} m", (int(x), int(y)), font, size, 255, 1, cv2.LINE_AA)
            self._scale_bar(cover, font, size, dynamic_range_db)
        self._where = np.flatnonzero(cover)  #: the pixels the overlay touches (a few percent), flat
        self._alpha = (cover.reshape(-1)[self._where].astype(np.float32) / 255.0)[:, None]
        self._tint = self._alpha * np.array(COLOUR_BGR, dtype=np.float32) + 0.5

    def _scale_bar(self, cover: np.ndarray, font: int, size: float, dynamic_range_db: float) -> None:
        """The dB scale in the top-left corner (outside the fan): a grey ramp from black to white with
        its ends labelled, and what the picture shows."""
        import cv2

        h, w = self.shape
        x0, y0 = int(0.02 * h), int(0.02 * h)
        bar_w, bar_h = int(0.22 * h), max(4, int(0.025 * h))
        ramp = np.linspace(0.0, 255.0, bar_w)[None, :].repeat(bar_h, axis=0)
        self._bar = (slice(y0, y0 + bar_h), slice(x0, x0 + bar_w), ramp.astype(np.uint8))
        cv2.rectangle(cover, (x0 - 1, y0 - 1), (x0 + bar_w, y0 + bar_h), 255, 1)
        (_, th), _ = cv2.getTextSize("0", font, size, 1)
        y_text = y0 + bar_h + th + 4
        cv2.putText(cover, f"-{dynamic_range_db:g}", (x0, y_text), font, size, 255, 1, cv2.LINE_AA)
        label = "0 dB"
        (lw, _), _ = cv2.getTextSize(label, font, size, 1)
        cv2.putText(cover, label, (x0 + bar_w - lw, y_text), font, size, 255, 1, cv2.LINE_AA)
        cv2.putText(cover, "re the strongest echo, after", (x0, y_text + th + 6), font, size, 255, 1, cv2.LINE_AA)
        cv2.putText(cover, "TVG 40 log r + 2 alpha r", (x0, y_text + 2 * th + 12), font, size, 255, 1, cv2.LINE_AA)

    def apply(self, fan: np.ndarray) -> np.ndarray:
        """(height, width, 3) uint8 BGR: the grey fan picture with the overlay blended in."""
        import cv2

        grey = fan
        if self._bar is not None:
            rows, cols, ramp = self._bar
            grey = fan.copy()
            grey[rows, cols] = ramp
        out = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
        flat = out.reshape(-1, 3)
        flat[self._where] = (flat[self._where] * (1.0 - self._alpha) + self._tint).astype(np.uint8)
        return out
