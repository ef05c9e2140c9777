# Type stubs for clshade's native module (python/src/*.cpp, pybind11). The functions and
# classes are documented in their docstrings (help(clshade)) and docs/python.md.
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

from ._image import Image, ShadeResult, Window

__version__: str
PRECISIONS: Tuple[str, ...]
COMPRESSIONS: Tuple[str, ...]
OUTPUT_EXTENSIONS: Tuple[str, ...]

_Float32Array = npt.NDArray[np.float32]
_SceneLike = Union["Scene", Mapping[str, Any]]
_Vec3 = Union[Sequence[float], npt.ArrayLike]
_Precision = Literal["precise", "native", "half", "oct16"]
_AovNames = Union[str, Sequence[str]]
_AovLights = Union[str, Sequence[Union[str, int]]]

class Scene:
    def __init__(self, d: Optional[Mapping[str, Any]] = ...) -> None: ...
    @staticmethod
    def from_json(text: str, source_name: str = ..., base_dir: str = ...) -> Scene: ...
    @staticmethod
    def load(path: str, max_file_bytes: int = ...) -> Scene: ...
    def to_json(self, indent: int = ...) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def eye(self) -> Tuple[float, float, float]: ...
    @property
    def light_count(self) -> int: ...
    @property
    def material_count(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class RenderScene:
    @staticmethod
    def load(path: str, max_file_bytes: int = ...) -> RenderScene: ...
    @staticmethod
    def from_json(text: str, source_name: str = ..., base_dir: str = ...) -> RenderScene: ...
    @staticmethod
    def default(width: int = ..., height: int = ...) -> RenderScene: ...
    width: int
    height: int
    @property
    def scene(self) -> Scene: ...
    @scene.setter
    def scene(self, value: _SceneLike) -> None: ...
    @property
    def mesh_count(self) -> int: ...

class GBuffer:
    def __init__(
        self,
        P: npt.ArrayLike,
        N: npt.ArrayLike,
        material: Optional[npt.ArrayLike] = ...,
        mask: Optional[npt.ArrayLike] = ...,
        alpha: Optional[npt.ArrayLike] = ...,
        kd: Optional[npt.ArrayLike] = ...,
        ks: Optional[npt.ArrayLike] = ...,
        *,
        max_pixels: int = ...,
        data_window: Optional[Window] = ...,
        display_window: Optional[Window] = ...,
    ) -> None: ...
    @property
    def data_window(self) -> Window: ...
    @property
    def display_window(self) -> Window: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def shape(self) -> Tuple[int, int]: ...
    @property
    def P(self) -> _Float32Array: ...
    @property
    def N(self) -> _Float32Array: ...
    @property
    def material(self) -> Optional[npt.NDArray[np.uint32]]: ...
    @property
    def mask(self) -> Optional[_Float32Array]: ...
    @property
    def alpha(self) -> Optional[_Float32Array]: ...
    @property
    def kd(self) -> Optional[_Float32Array]: ...
    @property
    def ks(self) -> Optional[_Float32Array]: ...

class EncodedGBuffer:
    def __init__(self, gbuffer: GBuffer, precision: Union[_Precision, str] = ..., origin: Optional[_Vec3] = ...) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def shape(self) -> Tuple[int, int]: ...
    @property
    def precision(self) -> str: ...
    @property
    def origin(self) -> Tuple[float, float, float]: ...
    @property
    def invalid_pixels(self) -> int: ...

class ShadeStats:
    @property
    def kernel_ms(self) -> float: ...
    @property
    def total_ms(self) -> float: ...
    @property
    def build_ms(self) -> float: ...
    @property
    def cache_hit(self) -> bool: ...
    @property
    def tier(self) -> str: ...
    @property
    def lights_per_pixel(self) -> float: ...
    @property
    def invalid_pixels(self) -> int: ...
    @property
    def build_options(self) -> str: ...
    @property
    def shadow_ms(self) -> float: ...
    @property
    def shadow_planes(self) -> int: ...
    @property
    def shadow_planes_built(self) -> int: ...
    @property
    def shadow_rays(self) -> int: ...
    @property
    def precision(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...

class Engine:
    def __init__(
        self,
        device: str = ...,
        build_options: str = ...,
        dump_dir: str = ...,
        vector_width: int = ...,
        program_cache_capacity: int = ...,
        tiered: bool = ...,
    ) -> None: ...
    @staticmethod
    def list_devices() -> List[Dict[str, Any]]: ...
    @property
    def device(self) -> Dict[str, Any]: ...
    # shade(): the image (always H x W x 3; .alpha, .data_window, .display_window).
    def shade(
        self,
        gbuffer: Union[GBuffer, EncodedGBuffer],
        scene: _SceneLike,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
        out: Optional[Image] = ...,
    ) -> Image: ...
    # shade_layers(): the image, the split outputs (float32 Images; float16 with
    # aov_half=True) and the statistics.
    def shade_layers(
        self,
        gbuffer: Union[GBuffer, EncodedGBuffer],
        scene: _SceneLike,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
        aov: Optional[_AovNames] = ...,
        aov_lights: Optional[_AovLights] = ...,
        aov_half: bool = ...,
    ) -> ShadeResult: ...
    def prepare(
        self,
        gbuffer: Union[GBuffer, EncodedGBuffer],
        scene: _SceneLike,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
    ) -> ShadeStats: ...
    def shade_vertices(
        self,
        positions: npt.ArrayLike,
        normals: npt.ArrayLike,
        indices: npt.ArrayLike,
        scene: _SceneLike,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
        material: int = ...,
        triangle_material: Optional[npt.ArrayLike] = ...,
    ) -> _Float32Array: ...
    def shade_facets(
        self,
        positions: npt.ArrayLike,
        normals: npt.ArrayLike,
        indices: npt.ArrayLike,
        scene: _SceneLike,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
        material: int = ...,
        triangle_material: Optional[npt.ArrayLike] = ...,
    ) -> _Float32Array: ...
    # render(): a RenderScene rasterized and shaded at a frequency (clshade render).
    def render(
        self,
        scene: RenderScene,
        *,
        precision: Optional[Union[_Precision, str]] = ...,
        kernel: str = ...,
        cull: bool = ...,
        cull_threshold: float = ...,
        mask_invalid: bool = ...,
        cull_stats: bool = ...,
        shadows: str = ...,
        shadow_stride: int = ...,
        frame_id: int = ...,
        alpha: str = ...,
        frequency: Literal["phong", "gouraud", "flat"] = ...,
        samples: int = ...,
        perspective_correct_colors: bool = ...,
        cull_backfaces: bool = ...,
        mesh_shadows: bool = ...,
        terminator_offset: bool = ...,
        opaque: bool = ...,
    ) -> Image: ...
    def last_stats(self) -> ShadeStats: ...
    def cache_stats(self) -> Dict[str, Any]: ...
    def wait_for_builds(self) -> None: ...

class InputChannels:
    @property
    def path(self) -> str: ...
    @property
    def parts(self) -> int: ...
    @property
    def channel_names(self) -> List[str]: ...
    def data_window(self, part: int = ...) -> Tuple[int, int, int, int]: ...
    def display_window(self, part: int = ...) -> Tuple[int, int, int, int]: ...

def read_input_channels(path: str) -> InputChannels: ...
def read_layers(path: str) -> Dict[str, _Float32Array]: ...
@overload
def read_gbuffer(
    path: str,
    *,
    layer: str = ...,
    material_count: int = ...,
    lenient: bool = ...,
    max_side: int = ...,
    max_pixels: int = ...,
    return_report: Literal[False] = ...,
    positions: Literal["stored", "filtered"] = ...,
) -> GBuffer: ...
@overload
def read_gbuffer(
    path: str,
    *,
    layer: str = ...,
    material_count: int = ...,
    lenient: bool = ...,
    max_side: int = ...,
    max_pixels: int = ...,
    return_report: Literal[True],
    positions: Literal["stored", "filtered"] = ...,
) -> Tuple[GBuffer, Dict[str, Any]]: ...
def write_gbuffer(path: str, gbuffer: GBuffer, *, half: bool = ...) -> None: ...
def write_image(
    path: str,
    rgb: npt.ArrayLike,
    *,
    half: bool = ...,
    compression: Optional[str] = ...,
    exposure: float = ...,
    layers: Optional[Mapping[str, npt.ArrayLike]] = ...,
    keep: Optional[Union[str, InputChannels]] = ...,
    layer_name: str = ...,
    layer_model: Optional[str] = ...,
    view_layer: Optional[str] = ...,
    header: Optional[str] = ...,
    lossy_data: bool = ...,
    bits: int = ...,
    quality: int = ...,
    config: str = ...,
    display: str = ...,
    view: str = ...,
    look: str = ...,
    input_space: str = ...,
) -> None: ...
def read_image(path: str) -> Image: ...
def to_srgb8(rgb: npt.ArrayLike) -> npt.NDArray[np.uint8]: ...
def reference_shade(gbuffer: GBuffer, scene: _SceneLike, dtype: str = ...) -> Image: ...
def reference_shade_point(
    scene: _SceneLike, P: Sequence[float], N: Sequence[float], material: int = ..., x: int = ..., y: int = ...
) -> Tuple[float, float, float]: ...

def shade_batch(
    inputs: Sequence[str],
    outputs: Sequence[str],
    scene: Union[Scene, Mapping[str, Any], Sequence[Union[Scene, Mapping[str, Any]]]],
    **options: Any,
) -> List[Dict[str, Any]]: ...
