"""The README's Python example runs as written: one G-buffer, eight lights, eight PNGs."""
import os
import re

import numpy as np

import clshade


def readme_example(source_dir):
    text = open(os.path.join(source_dir, "README.md"), encoding="utf-8").read()
    block = re.search(r"<!-- python-example:begin -->\s*```python\n(.*?)```\s*<!-- python-example:end -->", text, re.S)
    assert block, "README.md has no python-example block"
    return block.group(1)


def test_readme_example_writes_eight_different_relit_pngs(tmp_path, monkeypatch, source_dir):
    code = readme_example(source_dir)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md python example", "exec"), {"__name__": "readme_example"})
    names = sorted(p.name for p in tmp_path.glob("relight_*.png"))
    assert names == [f"relight_{i}.png" for i in range(8)]
    images = [clshade.read_image(str(tmp_path / n)) for n in names]
    for img in images:
        assert img.shape == (256, 256, 3)
        assert img.max() > 0.5  # something is lit in every frame
    # The light moves: the frames differ, and the lit side follows it (frame 0: light at +x).
    for a in range(8):
        for b in range(a + 1, 8):
            assert not np.array_equal(images[a], images[b]), (a, b)
    left, right = images[0][:, :100].mean(), images[0][:, 156:].mean()
    assert right > 2 * left
    left, right = images[4][:, :100].mean(), images[4][:, 156:].mean()
    assert left > 2 * right
