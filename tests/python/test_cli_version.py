"""`clshade --version`, and the schema and version that start every --json document."""
import json
import subprocess

import clshade


def run(cli, *args):
    return subprocess.run([cli, *args], capture_output=True, text=True, timeout=120)


def test_version_flag(cli):
    r = run(cli, "--version")
    assert r.returncode == 0
    assert r.stdout.strip() == f"clshade {clshade.__version__}"


def test_json_documents_carry_schema_and_version(cli, tmp_path):
    for args in (["info", "--json"],
                 ["shade", "--json", "--scene", str(tmp_path / "missing.json"), "x.exr", "-o", str(tmp_path)]):
        r = run(cli, *args)
        doc = json.loads(r.stdout)
        assert list(doc)[:2] == ["schema", "clshade_version"], args
        assert doc["schema"] == 1 and doc["clshade_version"] == clshade.__version__
    assert r.returncode == 2 and "missing.json" in doc["error"]
