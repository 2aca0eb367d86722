"""Printed fiducial boards of the scenes: the A1 ArUco board and the AprilGrid-like LED board.

Both textures are generated with ``cv2.aruco`` from a standard OpenCV dictionary, so a frame-based
baseline can detect them with stock OpenCV. The PNGs under ``scenes/assets/`` are the output of
:func:`write_textures` (``python -m evlc_sim.scene.markers``); a test regenerates them and compares.

Board geometry (metres) is defined here once; the MJCF files size their planes to match and the
ArUco baseline gets object points from :func:`aruco_board`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Printed black and white as reflectances (matte paper): black ink is not zero.
PAPER_WHITE = 0.90
INK_BLACK = 0.05


@dataclass(frozen=True)
class BoardSpec:
    """A grid of square markers printed on a sheet.

    Attributes:
        dictionary: name of the ``cv2.aruco`` predefined dictionary (e.g. ``"DICT_6X6_250"``).
        cols, rows: markers per row and per column (ids 0 .. cols*rows-1, row-major from the top left).
        marker_m: side of one marker in metres.
        gap_m: gap between neighbouring markers in metres.
        sheet_w_m, sheet_h_m: size of the printed sheet (the texture covers the whole sheet).
        px_per_m: texture resolution.
        corner_squares: draw Kalibr-AprilGrid-style black squares in the gaps at the marker corners.
    """

    dictionary: str
    cols: int
    rows: int
    marker_m: float
    gap_m: float
    sheet_w_m: float
    sheet_h_m: float
    px_per_m: float = 2000.0
    corner_squares: bool = False

    @property
    def grid_w_m(self) -> float:
        return self.cols * self.marker_m + (self.cols - 1) * self.gap_m

    @property
    def grid_h_m(self) -> float:
        return self.rows * self.marker_m + (self.rows - 1) * self.gap_m


#: The A1 ArUco board (594 x 841 mm portrait), 6 x 6 = 36 markers of DICT_6X6_250.
ARUCO_A1 = BoardSpec("DICT_6X6_250", 6, 6, 0.080, 0.016, 0.594, 0.841)
#: The AprilGrid-like board carrying the four corner LEDs: 6 x 6 AprilTag 36h11 tags on a 0.7 m plate.
APRILGRID = BoardSpec("DICT_APRILTAG_36h11", 6, 6, 0.080, 0.024, 0.700, 0.700, corner_squares=True)


def _dictionary(name: str):
    import cv2

    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def aruco_board(spec: BoardSpec = ARUCO_A1):
    """The ``cv2.aruco.GridBoard`` of a spec, object points in metres in the board frame.

    The board frame of OpenCV has its origin at the top-left marker corner, x right, y down the sheet
    (OpenCV >= 4.7 GridBoard convention: y grows downwards in the image of the board), z out of the print.
    :func:`board_to_sheet` maps it to the sheet frame used by the MJCF (origin at the sheet centre, x right,
    y up, z out of the print).
    """
    import cv2

    return cv2.aruco.GridBoard((spec.cols, spec.rows), spec.marker_m, spec.gap_m, _dictionary(spec.dictionary))


def board_to_sheet(spec: BoardSpec) -> np.ndarray:
    """(4, 4) transform from the OpenCV GridBoard frame to the sheet frame (centre, x right, y up)."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [-spec.grid_w_m / 2, spec.grid_h_m / 2, 0.0]
    return T


def board_image(spec: BoardSpec) -> np.ndarray:
    """(H, W) uint8 texture of the whole sheet (top row of the image = top of the sheet)."""
    import cv2

    W = int(round(spec.sheet_w_m * spec.px_per_m))
    H = int(round(spec.sheet_h_m * spec.px_per_m))
    white, black = int(round(255 * PAPER_WHITE)), int(round(255 * INK_BLACK))
    img = np.full((H, W), white, np.uint8)
    d = _dictionary(spec.dictionary)
    mpx = int(round(spec.marker_m * spec.px_per_m))
    x0 = (spec.sheet_w_m - spec.grid_w_m) / 2
    y0 = (spec.sheet_h_m - spec.grid_h_m) / 2
    for r in range(spec.rows):
        for c in range(spec.cols):
            mid = r * spec.cols + c
            m = cv2.aruco.generateImageMarker(d, mid, mpx, borderBits=1)
            m = np.where(m > 127, white, black).astype(np.uint8)
            u = int(round((x0 + c * (spec.marker_m + spec.gap_m)) * spec.px_per_m))
            v = int(round((y0 + r * (spec.marker_m + spec.gap_m)) * spec.px_per_m))
            img[v:v + mpx, u:u + mpx] = m
    if spec.corner_squares:
        g = int(round(spec.gap_m * spec.px_per_m))
        for r in range(spec.rows + 1):
            for c in range(spec.cols + 1):
                u = int(round((x0 + c * (spec.marker_m + spec.gap_m) - spec.gap_m) * spec.px_per_m))
                v = int(round((y0 + r * (spec.marker_m + spec.gap_m) - spec.gap_m) * spec.px_per_m))
                img[max(v, 0):max(v + g, 0), max(u, 0):max(u + g, 0)] = black
    return img


TEXTURES = {"aruco_a1.png": ARUCO_A1, "aprilgrid.png": APRILGRID}


def write_textures(folder: Path) -> list[Path]:
    """Write every board texture into ``folder`` (the scenes' ``assets/``); returns the paths."""
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, spec in TEXTURES.items():
        p = folder / name
        cv2.imwrite(str(p), board_image(spec))
        out.append(p)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="regenerate the board textures of scenes/assets")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "scenes" / "assets"))
    args = ap.parse_args(argv)
    for p in write_textures(Path(args.out)):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
