"""clshade: deferred Phong shading of G-buffers with OpenCL kernels, from numpy.

    import numpy as np, clshade
    g = clshade.GBuffer(P, N)                       # H x W x 3 float32/float64 arrays
    scene = clshade.Scene({"eye": [0, 0, 3], "lights": [{"type": "point", "position": [2, 2, 2],
                                                         "color": [6, 6, 6]}]})
    img = clshade.Engine().shade(g, scene)          # clshade.Image: H x W x 3 float32, linear; .alpha
    clshade.write_image("out.png", img)

The illumination model is docs/model.md, the scene keys docs/formats.md (both installed
in share/doc/clshade/). Errors: clshade.Error and its subclasses ValidationError (a
ValueError with .path and .file), IoError (an OSError), DeviceError, BuildError.
"""
from ._errors import BuildError, DeviceError, Error, IoError, ValidationError
from ._image import Image, ShadeResult, as_image
from ._clshade import (
    PRECISIONS,
    EncodedGBuffer,
    Engine,
    GBuffer,
    RenderScene,
    Scene,
    ShadeStats,
    __version__,
    read_gbuffer,
    read_image,
    reference_shade,
    reference_shade_point,
    to_srgb8,
    COMPRESSIONS,
    OUTPUT_EXTENSIONS,
    InputChannels,
    read_input_channels,
    read_layers,
    write_gbuffer,
    write_image,
    shade_batch,
)

from . import _signatures

# inspect.signature and IDEs see every keyword (pybind11's own functions show none).
_signatures.sign_methods(Engine, ["shade", "shade_layers", "prepare", "shade_vertices", "shade_facets", "render"])
_signatures.sign_functions(globals(), ["read_gbuffer", "write_gbuffer", "write_image", "read_image", "read_layers",
                                       "reference_shade", "reference_shade_point", "to_srgb8", "read_input_channels"])

_signatures.require_init(Engine)

for _cls in (EncodedGBuffer, Engine, GBuffer, Image, InputChannels, RenderScene, Scene, ShadeResult, ShadeStats):
    _cls.__module__ = "clshade"  # clshade.Engine, not clshade._clshade.Engine, in help and reprs

__all__ = [
    "BuildError", "COMPRESSIONS", "DeviceError", "EncodedGBuffer", "Engine", "Error", "GBuffer", "Image",
    "InputChannels", "IoError", "OUTPUT_EXTENSIONS", "PRECISIONS", "RenderScene", "Scene", "ShadeResult",
    "ShadeStats", "ValidationError", "__version__",
    "as_image", "read_gbuffer", "read_image", "read_input_channels", "read_layers", "reference_shade",
    "reference_shade_point", "shade_batch", "to_srgb8", "write_gbuffer",
    "write_image",
]
