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
