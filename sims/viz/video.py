"""Video and still-image files: MP4 (H.264) or GIF frames, PNG stills."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class VideoWriter:
    """MP4 (H.264, yuv420p, through imageio-ffmpeg) or GIF (Pillow) by the file's suffix."""

    path: os.PathLike | str
    fps: float
    size: tuple[int, int]  # (width, height) px
    _gif: list[np.ndarray] = field(default_factory=list)
    _pipe: object = None

    def __post_init__(self) -> None:
        self.is_gif = str(self.path).lower().endswith(".gif")
        if not self.is_gif:
            import imageio_ffmpeg

            self._pipe = imageio_ffmpeg.write_frames(
                str(self.path),
                self.size,
                fps=self.fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=2,
                quality=None,
                ffmpeg_log_level="error",
                output_params=["-crf", "20", "-preset", "veryfast"],
            )
            self._pipe.send(None)  # start ffmpeg

    def write(self, frame: np.ndarray) -> None:
        """Append one RGB frame."""
        if self.is_gif:
            self._gif.append(frame)
        else:
            self._pipe.send(np.ascontiguousarray(frame))

    def close(self) -> None:
        """Finish the file."""
        if self.is_gif:
            import imageio.v3 as iio

            if self._gif:
                iio.imwrite(self.path, np.stack(self._gif), duration=1000.0 / self.fps, loop=0)
            self._gif.clear()
        elif self._pipe is not None:
            self._pipe.close()
            self._pipe = None


def save_png(frame: np.ndarray, path: str | os.PathLike) -> None:
    """Write the RGB ``frame`` to ``path`` as PNG (its folder is created)."""
    import imageio.v3 as iio

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, frame)
