# Build the Blender fixtures of tests/test_blender_fixtures.cpp (runs inside Blender):
#
#   blender -b --factory-startup --python tools/blender/make_fixtures.py -- [OUT] [--only a,b]
#       [--samples N] [--blend DIR]
#
# Each fixture is a small scene of its own (a shade-smooth sphere and a cube on a ground
# plane, one light), rendered with Cycles on the CPU at 128 x 96, film transparent,
# Blender's default 1.5 px Blackman-Harris filter, a fixed seed, no denoising, no
# adaptive sampling, into a multilayer EXR (ZIP, float) with the passes clshade reads,
# then exported with export.py as a Blender user would run it (the scene is saved to a
# temporary .blend and `blender -b it.blend --python export.py -- DIR` is run on it).
# OUT (default tests/data/blender) gets OUT/<fixture>/render.####.exr, scene.####.json
# and proxy/*.obj. tools/blender/README.md lists the fixtures.
import math
import os
import shutil
import subprocess
import sys
import tempfile

import bmesh
import bpy
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# fixture: (light setup, frames, samples per pixel)
FIXTURES = {
    "point": ("point", 1, 64),
    "spot": ("spot", 1, 64),
    "sun": ("sun", 1, 64),
    "area": ("area", 1, 256),
    "anim": ("anim", 3, 64),  # a moving point light, a moving sphere, a moving camera
}


def look_at(obj, target):
    d = Vector(target) - obj.location
    obj.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()


def material(name, rgb):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")  # roughness 0: Lambert
    bsdf.inputs["Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.0
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return m


def add_mesh(scene, name, make, rgb, smooth=False):
    """An object of its own mesh (make(bm) fills a bmesh) and Diffuse material."""
    bm = bmesh.new()
    make(bm)
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    for p in mesh.polygons:
        p.use_smooth = smooth
    mesh.materials.append(material(name.lower(), rgb))
    o = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(o)
    return o


def add_light(scene, kind, location, target, **settings):
    """The light "Key" of type kind at location, its -Z towards target."""
    data = bpy.data.lights.new("Key", kind)
    for k, v in settings.items():
        setattr(data, k, v)
    o = bpy.data.objects.new("Key", data)
    scene.collection.objects.link(o)
    o.location = location
    look_at(o, target)
    return o


def build(setup, frames, samples):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene

    # Ground: a 3 x 3 plane, small enough that its borders show against the
    # transparent film (edge pixels); the sphere and the cube stand above its far edge.
    add_mesh(scene, "Ground", lambda bm: bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=1.5),
             (0.7, 0.7, 0.7))
    sphere = add_mesh(scene, "Sphere", lambda bm: bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16,
                                                                            radius=0.5),
                      (0.8, 0.5, 0.3), smooth=True)
    sphere.location = (-0.55, 0.15, 0.5)
    cube = add_mesh(scene, "Cube", lambda bm: bmesh.ops.create_cube(bm, size=0.6), (0.3, 0.6, 0.8))
    cube.location = (0.6, -0.1, 0.3)
    cube.rotation_euler = (0.0, 0.0, math.radians(25.0))

    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 35.0
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.location = (0.0, -4.6, 1.5)
    look_at(cam, (0.0, 0.0, 0.3))

    # Hard lights (radius and angle 0): clshade does not model soft radii.
    if setup == "point":
        add_light(scene, "POINT", (1.2, -1.0, 2.2), (0, 0, 0), energy=300.0, shadow_soft_size=0.0)
    elif setup == "spot":
        add_light(scene, "SPOT", (0.4, -1.6, 2.8), (0.0, 0.0, 0.2), energy=800.0, shadow_soft_size=0.0,
                  spot_size=math.radians(60.0), spot_blend=0.3)
    elif setup == "sun":
        add_light(scene, "SUN", (1.0, -0.6, 1.5), (0, 0, 0), energy=3.0, angle=0.0)
    elif setup == "area":
        o = add_light(scene, "AREA", (1.0, -1.2, 2.0), (0.0, 0.0, 0.3), energy=200.0, shape="RECTANGLE",
                      size=1.0, size_y=0.6)
        o.visible_camera = False
    elif setup == "anim":
        o = add_light(scene, "POINT", (-1.5, -1.0, 2.2), (0, 0, 0), energy=300.0, shadow_soft_size=0.0)
        for f, x in ((1, -1.5), (2, 0.0), (3, 1.5)):
            o.location = (x, -1.0, 2.2)
            o.keyframe_insert("location", frame=f)
        for f, z in ((1, 0.5), (2, 0.7), (3, 0.9)):
            sphere.location = (-0.55, 0.15, z)
            sphere.keyframe_insert("location", frame=f)
        for f, x in ((1, 0.0), (3, 0.4)):
            cam.location = (x, -4.6, 1.5)
            cam.keyframe_insert("location", frame=f)
        for fc in [fc for a in (o, sphere, cam) for fc in a.animation_data.action.fcurves]:
            for k in fc.keyframe_points:
                k.interpolation = "LINEAR"
    else:
        raise ValueError(setup)

    scene.frame_start, scene.frame_end = 1, frames
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = 1
    c.pixel_filter_type = "BLACKMAN_HARRIS"
    c.filter_width = 1.5
    c.max_bounces = 0  # direct light only: DiffDir is all the tests compare
    scene.render.resolution_x, scene.render.resolution_y = 128, 96
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    world = bpy.data.worlds.new("World")
    world.color = (0.0, 0.0, 0.0)
    scene.world = world

    vl = scene.view_layers[0]
    vl.use_pass_combined = True
    vl.use_pass_z = True
    vl.use_pass_position = True
    vl.use_pass_normal = True
    vl.use_pass_diffuse_color = True
    vl.use_pass_glossy_color = True
    vl.use_pass_diffuse_direct = True
    vl.use_pass_material_index = True

    im = scene.render.image_settings
    im.file_format = "OPEN_EXR_MULTILAYER"
    im.color_depth = "32"
    im.exr_codec = "ZIP"
    return scene


def main(argv):
    import argparse
    p = argparse.ArgumentParser(prog="make_fixtures.py")
    p.add_argument("out", nargs="?", default=os.path.join(REPO, "tests", "data", "blender"))
    p.add_argument("--only", help="comma-separated fixtures (default: all of %s)" % ", ".join(FIXTURES))
    p.add_argument("--samples", type=int, help="override the samples per pixel (quick trials)")
    p.add_argument("--blend", help="also save each fixture's scene as DIR/<fixture>.blend (not needed by the tests)")
    a = p.parse_args(argv)
    names = a.only.split(",") if a.only else list(FIXTURES)
    for n in names:
        if n not in FIXTURES:
            raise SystemExit("make_fixtures.py: error: --only: no fixture %r (%s)" % (n, ", ".join(FIXTURES)))
    for name in names:
        setup, frames, samples = FIXTURES[name]
        scene = build(setup, frames, a.samples or samples)
        tmp = tempfile.mkdtemp(prefix="clshade-fixture-")
        try:
            blend = os.path.join(tmp, name + ".blend")
            bpy.ops.wm.save_as_mainfile(filepath=blend)
            if a.blend:
                os.makedirs(a.blend, exist_ok=True)
                shutil.copyfile(blend, os.path.join(a.blend, name + ".blend"))
            stage = os.path.join(tmp, name)
            cmd = [bpy.app.binary_path, "-b", blend, "--python", os.path.join(HERE, "export.py"), "--",
                   stage, "--frames", "1-%d" % frames]
            print("make_fixtures.py: " + " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True)
            scene = bpy.context.scene
            scene.render.filepath = os.path.join(stage, "render.####")
            bpy.ops.render.render(animation=True)
            dest = os.path.join(a.out, name)
            if os.path.isdir(dest):
                shutil.rmtree(dest)
            shutil.copytree(stage, dest)
            print("make_fixtures.py: wrote %s" % dest, flush=True)
        finally:
            shutil.rmtree(tmp)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
