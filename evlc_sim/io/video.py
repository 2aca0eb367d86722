"""Sequential reading of a sequence's frame video (``basler0/frames.mp4``) as 8-bit monochrome images."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import EvlcError


class VideoFrames:
    """Frames of a video by increasing index, decoded one after the other (no seeking).

    Args:
        path: the video file.

    Raises:
        EvlcError: if OpenCV cannot open it.
    """

    def __init__(self, path: str | Path) -> None:
        import cv2

        self.path = Path(path)
        self._cap = cv2.VideoCapture(str(self.path))
        if not self._cap.isOpened():
            raise EvlcError(f"{self.path}: cannot be opened as a video")
        self.width = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        self.height = int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self._next = 0
        self._last: np.ndarray | None = None

    def frame(self, index: int) -> np.ndarray | None:
        """(H, W) uint8 frame ``index`` (indices must not decrease), or None past the end of the video."""
        import cv2

        if index < self._next - 1:
            raise EvlcError(f"{self.path}: frame {index} asked for after frame {self._next - 1}")
        while self._next <= index:
            ok, img = self._cap.read()
            if not ok:
                return None
            self._last = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
            self._next += 1
        return self._last

    def close(self) -> None:
        self._cap.release()
