# Export a Blender shot as clshade scene files, one per frame (runs inside Blender).
#
#   blender -b shot.blend --python tools/blender/export.py -- OUT [--frames 1-24]
#       [--proxies NAME,...] [--area-samples K] [--shadow-bias D] [--scene NAME]
#
# Writes OUT/scene.####.json for every frame (eye: the camera's world position; every
# light converted from Blender's units as Cycles 3.4 defines them; the proxies as
# occluders) and the proxies as OBJ files in world space, evaluated with their
# modifiers: OUT/proxy/NAME.obj once when the object does not change over the frames,
# OUT/proxy/NAME.####.obj per frame when it does. tools/blender/README.md and
# docs/relight-blender.md explain the conversions and how they were checked.
#
# Nothing is written unless every frame and every light converts; an error names the
# object and the value and exits with status 2.
import json
import math
import os
import re
import sys
import tempfile

import bpy
from mathutils import Vector


class ExportError(Exception):
    pass


# --- Light units (Cycles 3.4, intern/cycles/scene/light.cpp and kernel/light/) ---------
#
# clshade adds kd * colour * cos / d^2 (point, spot) or kd * colour * cos (directional);
# Cycles' direct diffuse is albedo / pi * irradiance.
# - point and spot, power P (W): radiant intensity P / (4 pi) W/sr, so the clshade
#   colour is P * rgb / (4 pi^2), attenuation (0, 0, 1).
# - spot: Cycles multiplies by c * smoothstep((c - cos_o) / ((1 - cos_o) * blend)) with c
#   the cosine to the axis and cos_o = cos(spot_size / 2): clshade's exponent 1,
#   outer_angle spot_size / 2, inner_angle acos(cos_o + (1 - cos_o) * blend).
# - sun, strength S (W/m^2): irradiance S, colour S * rgb / pi.
# - area, power P (W), a rectangle emitting along its local -Z: colour (the intensity
#   along its normal) P * rgb / (4 pi) (Cycles' eval_fac 1 / (4 A) of radiance per W).
# Soft radii (point/spot radius, sun angle) are not modelled: such a light is exported
# as a hard one, with a warning.
POINT_SCALE = 1.0 / (4.0 * math.pi * math.pi)
SUN_SCALE = 1.0 / math.pi
AREA_SCALE = 1.0 / (4.0 * math.pi)


_warned = set()


def warn(msg):
    """Once per message (not once per frame)."""
    if msg not in _warned:
        _warned.add(msg)
        print("export.py: warning: " + msg, file=sys.stderr)


def vec(v):
    return [float(x) for x in v]


def colour(obj, scale):
    light = obj.data
    rgb = [float(c) * float(light.energy) * scale for c in light.color]
    if min(rgb) < 0.0:
        raise ExportError("%s: negative light (power %g, colour %s)" % (obj.name, light.energy, tuple(light.color)))
    return rgb


def light_name(obj, used):
    """A clshade light name (letters, digits, _ or -, 1-64, not a bare index)."""
    name = re.sub(r"[^A-Za-z0-9_-]", "_", obj.name)[:64] or "light"
    if name.isdigit():
        name = ("l" + name)[:64]
    base, k = name, 1
    while name in used:
        k += 1
        name = ("%s_%d" % (base[:58], k))
    used.add(name)
    return name


def export_light(obj, area_samples, used_names):
    light = obj.data
    m = obj.matrix_world
    pos = vec(m.translation)
    axis = (m.to_3x3() @ Vector((0.0, 0.0, -1.0)))
    if axis.length == 0.0:
        raise ExportError("%s: the light's transform has no -Z axis (zero scale)" % obj.name)
    axis = vec(axis.normalized())
    out = {"name": light_name(obj, used_names)}
    if light.type in ("POINT", "SPOT"):
        if light.shadow_soft_size > 0.0:
            warn("%s: radius %g is not modelled (a hard %s light)" % (obj.name, light.shadow_soft_size,
                                                                      light.type.lower()))
        out.update({"type": light.type.lower(), "position": pos, "color": colour(obj, POINT_SCALE),
                    "attenuation": [0, 0, 1]})
        if light.type == "SPOT":
            cos_o = math.cos(light.spot_size / 2.0)
            cos_i = min(1.0, cos_o + (1.0 - cos_o) * light.spot_blend)
            out.update({"direction": axis, "outer_angle": math.degrees(light.spot_size / 2.0),
                        "inner_angle": math.degrees(math.acos(cos_i)), "exponent": 1})
    elif light.type == "SUN":
        if light.angle > 0.0:
            warn("%s: sun angle %g is not modelled (a hard directional light)" % (obj.name, light.angle))
        out.update({"type": "directional", "direction": axis, "color": colour(obj, SUN_SCALE)})
    elif light.type == "AREA":
        if light.shape not in ("SQUARE", "RECTANGLE"):
            raise ExportError("%s: area light shape %s is not supported (SQUARE or RECTANGLE)"
                              % (obj.name, light.shape))
        sx = light.size
        sy = light.size if light.shape == "SQUARE" else light.size_y
        m3 = m.to_3x3()
        u = m3.col[0] * sx
        v = -m3.col[1] * sy  # u x v along local -Z, the side Cycles' area light emits to
        if u.cross(v).length == 0.0:
            raise ExportError("%s: area light of zero size (%g x %g)" % (obj.name, sx, sy))
        if u.cross(v).dot(m3.col[2]) > 0.0:  # a mirroring transform
            v = -v
        out.update({"type": "area", "center": pos, "u": vec(u), "v": vec(v),
                    "color": colour(obj, AREA_SCALE), "samples": area_samples, "attenuation": [0, 0, 1]})
    else:
        raise ExportError("%s: light type %s is not supported" % (obj.name, light.type))
    if light.use_nodes:
        warn("%s: the light's node tree is ignored (colour and power only)" % obj.name)
    if not getattr(getattr(light, "cycles", None), "cast_shadow", True):
        out["shadows"] = False
    return out


def renders(obj):
    """Neither the object nor every collection it is in is off for rendering."""
    if obj.hide_render:
        return False
    return not obj.users_collection or any(not c.hide_render for c in obj.users_collection)


class RenderResolution:
    """Modifiers as Cycles renders them while exporting: a background Blender evaluates
    the viewport's settings (Subdivision's viewport levels, modifiers shown in the
    viewport only), which a render does not use. Restored on exit."""

    def __init__(self, objects):
        self.objects, self.saved = objects, []

    def __enter__(self):
        for o in self.objects:
            for m in o.modifiers:
                levels = getattr(m, "levels", None) if hasattr(m, "render_levels") else None
                self.saved.append((m, m.show_viewport, levels))
                m.show_viewport = m.show_render
                if levels is not None:
                    m.levels = m.render_levels
        return self

    def __exit__(self, *exc):
        for m, shown, levels in self.saved:
            m.show_viewport = shown
            if levels is not None:
                m.levels = levels
        return False


def world_mesh(obj, depsgraph):
    """The evaluated mesh in world space: (vertices, triangles) as Cycles renders it."""
    ev = obj.evaluated_get(depsgraph)
    mesh = ev.to_mesh()
    try:
        mesh.calc_loop_triangles()
        m = ev.matrix_world
        verts = [tuple(m @ v.co) for v in mesh.vertices]
        # Sorted: Blender's loop triangles come in no fixed order from run to run.
        tris = sorted(tuple(t.vertices) for t in mesh.loop_triangles)
    finally:
        ev.to_mesh_clear()
    return verts, tris


def obj_text(name, frame, verts, tris):
    lines = ["# clshade proxy: %s, frame %d, world space (Blender's Z up)" % (name, frame)]
    lines += ["v %.9g %.9g %.9g" % v for v in verts]
    lines += ["f %d %d %d" % (a + 1, b + 1, c + 1) for a, b, c in tris]
    return "\n".join(lines) + "\n"


def to_json(value, indent=""):
    """JSON with one key per line and vectors on one line."""
    if isinstance(value, dict):
        inner = indent + "  "
        items = ['%s%s: %s' % (inner, json.dumps(k), to_json(v, inner)) for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        inner = indent + "  "
        return "[\n" + ",\n".join(inner + to_json(v, inner) for v in value) + "\n" + indent + "]"
    return json.dumps(value)


def parse_frames(text, scene):
    if text is None:
        return list(range(scene.frame_start, scene.frame_end + 1))
    m = re.fullmatch(r"\s*(-?\d+)\s*(?:-\s*(-?\d+)\s*)?", text)
    if not m:
        raise ExportError("--frames: expected A or A-B, got %r" % text)
    a = int(m.group(1))
    b = int(m.group(2)) if m.group(2) is not None else a
    if b < a:
        raise ExportError("--frames: %d-%d is empty" % (a, b))
    return list(range(a, b + 1))


def export(scene, out_dir, frames, proxies=None, area_samples=16, shadow_bias=None):
    """Converts every frame first, then writes the files (nothing is written on error)."""
    if scene.camera is None:
        raise ExportError("scene %s has no camera" % scene.name)
    layer_objects = scene.view_layers[0].objects  # collections excluded from the layer left out
    meshes = [o for o in layer_objects if o.type == "MESH"]
    if proxies is None:
        chosen = [o for o in meshes if renders(o)]
    else:
        by_name = {o.name: o for o in layer_objects}
        chosen = []
        for n in proxies:
            if n not in by_name:
                raise ExportError("--proxies: no object %r (mesh objects: %s)" % (n, ", ".join(o.name for o in meshes)))
            if by_name[n].type != "MESH":
                raise ExportError("--proxies: %r is a %s, not a mesh" % (n, by_name[n].type))
            chosen.append(by_name[n])
    files = {}
    for o in chosen:
        f = re.sub(r"[^A-Za-z0-9_.-]", "_", o.name)
        if f in files.values():
            raise ExportError("--proxies: %r and another object give the same file name %s" % (o.name, f))
        files[o.name] = f

    scenes, geometry = {}, {o.name: {} for o in chosen}
    current = scene.frame_current
    if scene.render.use_simplify:
        warn("Simplify is on: proxies use its viewport subdivision limit, the render its render limit")
    try:
        with RenderResolution(chosen):
            for frame in frames:
                scene.frame_set(frame)
                depsgraph = bpy.context.evaluated_depsgraph_get()
                used = set()
                lights = [export_light(o.evaluated_get(depsgraph), area_samples, used)
                          for o in layer_objects if o.type == "LIGHT" and renders(o)]
                eye = vec(scene.camera.evaluated_get(depsgraph).matrix_world.translation)
                for o in chosen:
                    geometry[o.name][frame] = world_mesh(o, depsgraph)
                s = {"eye": eye, "lights": lights,
                     # kd and ks come from the DiffCol and GlossCol passes; the material only
                     # gives the shininess.
                     "materials": [{"ka": [0, 0, 0], "kd": [0.8, 0.8, 0.8], "ks": [0, 0, 0], "shininess": 32}]}
                if shadow_bias is not None:
                    s["shadow_bias"] = shadow_bias
                scenes[frame] = s
    finally:
        scene.frame_set(current)

    outputs = {}  # relative path -> text
    for o in chosen:
        per_frame = geometry[o.name]
        static = all(per_frame[f] == per_frame[frames[0]] for f in frames)
        for frame in frames:
            rel = "proxy/%s.obj" % files[o.name] if static else "proxy/%s.%04d.obj" % (files[o.name], frame)
            if rel not in outputs:
                outputs[rel] = obj_text(o.name, frame, *per_frame[frame])
            scenes[frame].setdefault("occluders", []).append({"obj": rel})
    for frame in frames:
        outputs["scene.%04d.json" % frame] = to_json(scenes[frame]) + "\n"

    os.makedirs(os.path.join(out_dir, "proxy"), exist_ok=True)
    for rel, text in sorted(outputs.items()):
        path = os.path.join(out_dir, rel)
        fd, tmp = tempfile.mkstemp(prefix=".export.", dir=os.path.dirname(path))
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    return sorted(outputs)


def main(argv):
    import argparse
    p = argparse.ArgumentParser(prog="export.py", description="Export a Blender shot as clshade scenes.")
    p.add_argument("out", help="output folder: scene.####.json and proxy/*.obj")
    p.add_argument("--frames", help="A or A-B (default: the scene's frame range)")
    p.add_argument("--proxies", help="mesh objects to export as occluders, comma-separated "
                   "(default: every mesh object that renders)")
    p.add_argument("--area-samples", type=int, default=16, help="area light samples per edge (default 16)")
    p.add_argument("--shadow-bias", type=float, help="write this shadow_bias into every scene")
    p.add_argument("--scene", help="the Blender scene to export (default: the active one)")
    a = p.parse_args(argv)
    scene = bpy.context.scene
    if a.scene is not None:
        if a.scene not in bpy.data.scenes:
            raise ExportError("--scene: no scene %r" % a.scene)
        scene = bpy.data.scenes[a.scene]
    if not 1 <= a.area_samples <= 64:
        raise ExportError("--area-samples: must be 1 to 64, got %d" % a.area_samples)
    proxies = [n for n in a.proxies.split(",") if n] if a.proxies is not None else None
    written = export(scene, a.out, parse_frames(a.frames, scene), proxies, a.area_samples, a.shadow_bias)
    print("export.py: wrote %d files to %s" % (len(written), a.out))


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(argv)
    except ExportError as e:
        print("export.py: error: %s" % e, file=sys.stderr)
        sys.exit(2)
