"""The Python API at its edges: integer arguments beyond their C++ types, light indices
against light names, windows whose end overflows, comparisons with other types."""
import numpy as np
import pytest

import clshade

from conftest import SCENE

TRI = (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), np.array([[0, 0, 1]] * 3, np.float32))


def test_an_aov_lights_index_is_an_index_not_a_name(engine, gbuffer):
    # lights[0] is named "3"; aov_lights=[3] is an index past the two lights, not lights[0]
    s = dict(SCENE, lights=[dict(SCENE["lights"][0], name="3"), SCENE["lights"][1]])
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade_layers(gbuffer, s, aov="lights", aov_lights=[3])
    assert e.value.path == "aov_lights[0]" and "3" in e.value.message
    layers = engine.shade_layers(gbuffer, s, aov="lights", aov_lights=[1]).layers
    assert list(layers) == ["light.1"]
    assert list(engine.shade_layers(gbuffer, s, aov="lights", aov_lights=["3"]).layers) == ["light.3"]  # by name


@pytest.mark.parametrize("kw", [{"material": 2 ** 32}, {"material": 2 ** 32 + 1}, {"triangle_material": [2 ** 32]}])
def test_mesh_material_indices_beyond_32_bits_are_errors(engine, kw):
    s = dict(SCENE)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade_vertices(TRI[0], TRI[1], np.array([[0, 1, 2]]), s, **kw)
    assert "material" in e.value.path


@pytest.mark.parametrize("indices", [np.array([[0, 1.5, 2]]), np.array([[0, 1, 2]], np.float32)])
def test_mesh_indices_must_be_integers(engine, indices):
    # a float index was truncated (1.5 -> 1) without a word
    if indices.dtype.kind == "f" and np.all(indices == np.floor(indices)):
        assert engine.shade_vertices(TRI[0], TRI[1], indices, SCENE).shape == (3, 3)  # integer values: accepted
        return
    with pytest.raises((TypeError, clshade.ValidationError)) as e:
        engine.shade_vertices(TRI[0], TRI[1], indices, SCENE)
    assert "indices" in str(e.value)


def test_a_scene_compares_unequal_to_other_types(scene):
    assert scene != 3 and not (scene == "x") and scene != None  # noqa: E711
    assert scene == clshade.Scene(SCENE)


@pytest.mark.parametrize("frame_id", [2 ** 63, 2 ** 64 - 1])
def test_frame_id_takes_every_64_bit_value(engine, gbuffer, scene, frame_id):
    engine.shade(gbuffer, scene, frame_id=frame_id)


@pytest.mark.parametrize("frame_id", [-1, 2 ** 64])
def test_frame_id_out_of_64_bits_is_a_validation_error(engine, gbuffer, scene, frame_id):
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, frame_id=frame_id)
    assert e.value.path == "frame_id"


@pytest.mark.parametrize("kw", [
    {"data_window": (2 ** 30, 0, 64, 48), "display_window": (2 ** 30, 0, 2 ** 30, 10)},
    {"data_window": (2 ** 30 - 10, 0, 64, 48)},
])
def test_a_window_whose_end_leaves_int_range_is_an_error(arrays, kw):
    P, N, _, _ = arrays
    with pytest.raises(clshade.ValidationError) as e:
        clshade.GBuffer(P, N, **kw)
    assert "window" in e.value.path


@pytest.mark.parametrize("where", ["file", "missing"])
def test_a_dump_dir_that_is_not_a_directory_is_an_error(tmp_path, where):
    path = tmp_path / "f"
    if where == "file":
        path.write_text("x")
    with pytest.raises(clshade.ValidationError) as e:
        clshade.Engine(dump_dir=str(path))
    assert e.value.path == "dump_dir" and str(path) in str(e.value)


@pytest.mark.parametrize("which", ["GBuffer", "EncodedGBuffer", "Scene"])
def test_an_object_whose_init_never_ran_is_a_type_error(engine, gbuffer, scene, which):
    # cls.__new__(cls) gives an instance with no C++ object: shading it read garbage
    # (a G-buffer of 0 x 303389367 pixels) or crashed
    bare = getattr(clshade, which).__new__(getattr(clshade, which))
    with pytest.raises(TypeError) as e:
        if which == "Scene":
            engine.shade(gbuffer, bare)
        else:
            engine.shade(bare, scene)
    assert "__init__" in str(e.value)


def test_scenes_differing_in_what_they_shade_or_name_compare_unequal():
    light = dict(SCENE["lights"][0])
    a = clshade.Scene(dict(SCENE, lights=[dict(light, name="key")]))
    assert a != clshade.Scene(dict(SCENE, lights=[dict(light, name="fill")]))  # layer light.key vs light.fill
    preset = dict(SCENE, materials=[{"preset": "plastic", "color": [0.5] * 3, "shininess": 10}])
    explicit = dict(SCENE, materials=[{"ka": [0.5] * 3, "kd": [0.5] * 3, "ks": [1] * 3, "shininess": 10}])
    assert clshade.Scene(preset) != clshade.Scene(explicit)  # ka follows a kd pass only for the preset
    assert clshade.Scene(preset) == clshade.Scene.from_json(clshade.Scene(preset).to_json())


def test_an_engine_whose_init_never_ran_is_a_type_error(engine, gbuffer, scene):
    # Engine.__new__(Engine) leaves no C++ engine behind: its methods read garbage
    # (engine.device raised MemoryError, last_stats() ended the process)
    import inspect
    bare = clshade.Engine.__new__(clshade.Engine)
    for call in (lambda: bare.shade(gbuffer, scene), lambda: bare.last_stats(), lambda: bare.device,
                 lambda: bare.cache_stats(), lambda: bare.prepare(gbuffer, scene),
                 lambda: bare.render(clshade.RenderScene.default(16, 16))):
        with pytest.raises(TypeError) as e:
            call()
        assert "__init__" in str(e.value)
    assert "precision" in inspect.signature(clshade.Engine.shade).parameters  # still signed
    assert engine.last_stats() is not None  # a constructed engine is unaffected
    assert isinstance(clshade.Engine.list_devices(), list)
