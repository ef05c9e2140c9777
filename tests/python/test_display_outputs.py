"""Display outputs through write_image: formats by extension (bits=, quality=,
compression= for TIFF) and OpenColorIO views (config=, display=, view=, look=,
input_space=), their signature and their errors. Host only: no device needed."""
import inspect
import os

import numpy as np
import pytest

import clshade

# Display "test": view "gamma" encodes with x^(1/2.2); look "double" doubles the values.
CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "ocio", "config.ocio")

VALUES = np.array([0.0, 0.05, 0.25, 0.5, 1.0, 2.0], np.float32)


@pytest.fixture(autouse=True)
def no_ocio_env(monkeypatch):
    monkeypatch.delenv("OCIO", raising=False)


@pytest.fixture
def config():
    return os.path.normpath(CONFIG)


def grey_row():
    return np.repeat(VALUES[None, :, None], 3, axis=2)


def srgb(v):
    v = np.clip(v.astype(np.float64), 0, 1)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def test_signature_lists_the_display_keywords():
    params = inspect.signature(clshade.write_image).parameters
    for k in ("bits", "quality", "config", "display", "view", "look", "input_space", "compression", "exposure"):
        assert k in params and params[k].kind == inspect.Parameter.KEYWORD_ONLY
    assert params["bits"].default == 0 and params["config"].default == ""
    for ext in (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".dpx", ".exr"):
        assert ext in clshade.OUTPUT_EXTENSIONS


def test_tiff16_and_jpeg_round_trip(tmp_path):
    img = grey_row()
    clshade.write_image(str(tmp_path / "a.tif"), img, bits=16, compression="lzw")
    back = clshade.read_image(str(tmp_path / "a.tif"))  # 16-bit sRGB decoded to linear
    np.testing.assert_allclose(back[0, :, 0], np.minimum(VALUES, 1), rtol=1e-4, atol=2e-5)
    clshade.write_image(str(tmp_path / "a.jpg"), img, quality=100)
    back = clshade.read_image(str(tmp_path / "a.jpg"))
    np.testing.assert_allclose(srgb(back[0, :, 1]), srgb(VALUES), atol=3 / 255)
    # 8 bits by default: the PNG's bytes (the fixed curve, no config).
    clshade.write_image(str(tmp_path / "a.png"), img)
    stored = np.round(srgb(clshade.read_image(str(tmp_path / "a.png"))[0, :, 0]) * 255)
    assert (stored == clshade.to_srgb8(img)[0, :, 0]).all()


def test_ocio_view_values_by_hand(tmp_path, config):
    img = grey_row()
    clshade.write_image(str(tmp_path / "g.tif"), img, config=config, bits=16)
    clshade.write_image(str(tmp_path / "d.tif"), img, config=config, display="test", view="gamma", look="double",
                        bits=16)
    # read_image decodes 16-bit files from sRGB: undo that to get the stored values back.
    g = srgb(clshade.read_image(str(tmp_path / "g.tif"))[0, :, 0])
    d = srgb(clshade.read_image(str(tmp_path / "d.tif"))[0, :, 0])
    np.testing.assert_allclose(g, np.clip(VALUES, 0, 1) ** (1 / 2.2), atol=1e-4)
    np.testing.assert_allclose(d, np.clip(2 * VALUES, 0, 1) ** (1 / 2.2), atol=1e-4)


def test_errors_name_the_keyword_and_value(tmp_path, config):
    img = grey_row()
    cases = [
        (dict(config=config, display="sRGB"), "unknown display 'sRGB'"),
        (dict(config=config, view="Filmic"), "unknown view 'Filmic' of display 'test'"),
        (dict(config=config, look="bright"), "unknown look 'bright'"),
        (dict(config=config, input_space="ACEScg"), "unknown colour space 'ACEScg'"),
        (dict(config=str(tmp_path / "none.ocio")), "no such OpenColorIO config file"),
        (dict(display="test"), "--display test needs an OpenColorIO config"),
        (dict(quality=50), "--quality applies to .jpg"),
        (dict(bits=12), "--bits 12: a png output takes 8 or 16"),
        (dict(compression="zip"), "--compression needs an .exr output"),
    ]
    for kwargs, message in cases:
        with pytest.raises(clshade.ValidationError, match=message.replace("(", r"\(").replace(".", r"\.")):
            clshade.write_image(str(tmp_path / "e.png"), img, **kwargs)
        assert not os.path.exists(tmp_path / "e.png")
    with pytest.raises(clshade.ValidationError, match="--display test applies to display outputs only"):
        clshade.write_image(str(tmp_path / "e.exr"), img, display="test")
    with pytest.raises(clshade.ValidationError, match="unknown TIFF compression 'dwaa'"):
        clshade.write_image(str(tmp_path / "e.tif"), img, compression="dwaa")
