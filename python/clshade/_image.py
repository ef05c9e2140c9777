"""clshade.Image (what Engine.shade returns) and ShadeResult (what Engine.shade_layers returns)."""
from typing import TYPE_CHECKING, Dict, NamedTuple, Optional, Tuple

import numpy as np

if TYPE_CHECKING:
    from ._clshade import ShadeStats

Window = Tuple[int, int, int, int]  # (x, y, width, height)


class Image(np.ndarray):
    """An H x W x 3 float32 array of linear RGB: what Engine.shade returns, always three channels.

    (A split output stored as half, ``shade_layers(..., aov_half=True)``, is an Image of
    dtype float16.)

    With a G-buffer that has alpha the RGB is premultiplied and ``alpha`` is the H x W
    float32 coverage (``None`` without alpha, or with ``alpha="composite"``);
    ``data_window`` and ``display_window`` are ``(x, y, width, height)`` in the frame, as
    in the G-buffer. The array shade() returned views the engine's output in place (no
    copy). Arrays derived from it keep the attributes when their shape is the same
    (``img * 2``, ``img.copy()``), and have ``alpha=None`` and windows of their own size
    otherwise (slices). write_image writes the alpha (RGBA) and the windows.
    """

    alpha: Optional[np.ndarray]
    data_window: Window
    display_window: Window

    def __array_finalize__(self, obj: Optional[np.ndarray]) -> None:
        if obj is None:
            return
        if isinstance(obj, Image) and obj.shape == self.shape:
            self.alpha = getattr(obj, "alpha", None)
            self.data_window = getattr(obj, "data_window", _whole(self))
            self.display_window = getattr(obj, "display_window", self.data_window)
        else:
            self.alpha = None
            self.data_window = _whole(self)
            self.display_window = self.data_window

    @property
    def rgba(self) -> np.ndarray:
        """An H x W x 4 float32 copy: the RGB (premultiplied where there is alpha), then alpha (1 without)."""
        out = np.empty(self.shape[:2] + (4,), np.float32)
        out[..., :3] = self
        out[..., 3] = 1.0 if self.alpha is None else self.alpha
        return out


def _whole(a: np.ndarray) -> Window:
    return (0, 0, int(a.shape[1]), int(a.shape[0])) if a.ndim >= 2 else (0, 0, 0, 0)


def _wrap(array: np.ndarray, alpha: Optional[np.ndarray], data_window: Window, display_window: Window) -> Image:
    img = array.view(Image)
    img.alpha = alpha
    img.data_window = tuple(data_window)  # type: ignore[assignment]
    img.display_window = tuple(display_window)  # type: ignore[assignment]
    return img


class ShadeResult(NamedTuple):
    """What Engine.shade_layers returns: the beauty, the split outputs and the statistics.

    Each layer is an H x W x 3 Image: float32, or float16 with ``aov_half=True`` (the
    kernel's halves in place, written by ``write_image(..., half=True)`` as they are).
    """

    image: Image
    layers: Dict[str, np.ndarray]
    stats: "ShadeStats"


def as_image(
    rgb: "np.typing.ArrayLike",
    alpha: "Optional[np.typing.ArrayLike]" = None,
    *,
    data_window: Optional[Window] = None,
    display_window: Optional[Window] = None,
) -> Image:
    """An Image from numpy: ``rgb`` H x W x 3 (linear; premultiplied where there is alpha),
    ``alpha`` H x W or None, the windows ``(x, y, width, height)`` (default: the array
    at (0, 0); the display window the data window). write_image writes them. The
    windows' sizes are checked when written (the data window's must be W x H)."""
    a = np.asarray(rgb, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError("rgb: expected an H x W x 3 array, got shape %s" % (a.shape,))
    h, w = int(a.shape[0]), int(a.shape[1])
    al = None if alpha is None else np.asarray(alpha, dtype=np.float32)
    if al is not None and al.shape != (h, w):
        raise ValueError("alpha: expected %d x %d, got shape %s" % (h, w, al.shape))
    dw = (0, 0, w, h) if data_window is None else tuple(int(v) for v in data_window)
    disp = dw if display_window is None else tuple(int(v) for v in display_window)
    return _wrap(a, al, dw, disp)  # type: ignore[arg-type]
