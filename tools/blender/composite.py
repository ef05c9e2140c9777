# Composite a pass of a multilayer EXR over a colour with Blender's compositor and write
# the result (runs inside Blender): what an artist does with clshade's relit result in
# the Compositor, as a script.
#
#   blender -b --factory-startup --python tools/blender/composite.py -- IN.exr OUT.png
#       [--pass Relit] [--over 0.1,0.1,0.1]
#
# An Image node reads IN.exr (its first view layer); its socket PASS goes through an
# Alpha Over node onto the colour and into the Composite node. An unknown pass is an
# error listing the sockets the Image node offers. The PNG is plain sRGB (the Standard
# view transform, not Blender's default Filmic).
import argparse
import os
import struct
import sys

import bpy


def exr_size(path):
    """The data window's size from an OpenEXR header (Blender reports 0 x 0 for a
    multilayer image until a pass is drawn)."""
    with open(path, "rb") as f:
        if f.read(4) != b"\x76\x2f\x31\x01":
            raise SystemExit("composite.py: error: %s: not an OpenEXR file" % path)
        f.read(4)
        while True:
            name = b""
            while (c := f.read(1)) not in (b"\0", b""):
                name += c
            if not name:
                raise SystemExit("composite.py: error: %s: no dataWindow in the header" % path)
            while f.read(1) not in (b"\0", b""):
                pass
            (size,) = struct.unpack("<i", f.read(4))
            value = f.read(size)
            if name == b"dataWindow":
                x0, y0, x1, y1 = struct.unpack("<4i", value)
                return x1 - x0 + 1, y1 - y0 + 1


def main(argv):
    p = argparse.ArgumentParser(prog="composite.py")
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--pass", dest="pass_name", default="Relit")
    p.add_argument("--over", default="0.1,0.1,0.1", help="background colour, linear r,g,b")
    a = p.parse_args(argv)
    over = [float(x) for x in a.over.split(",")]
    if len(over) != 3:
        raise SystemExit("composite.py: error: --over: expected r,g,b, got %r" % a.over)

    scene = bpy.context.scene
    for o in list(scene.objects):
        bpy.data.objects.remove(o)
    scene.use_nodes = True
    tree = scene.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    image = bpy.data.images.load(os.path.abspath(a.input))
    src = tree.nodes.new("CompositorNodeImage")
    src.image = image
    sockets = [o.name for o in src.outputs if o.enabled]
    if a.pass_name not in sockets:
        raise SystemExit("composite.py: error: %s: no pass %r; the Image node offers: %s"
                         % (a.input, a.pass_name, " ".join(sockets)))
    over_node = tree.nodes.new("CompositorNodeAlphaOver")
    over_node.inputs[1].default_value = (*over, 1.0)
    out = tree.nodes.new("CompositorNodeComposite")
    tree.links.new(src.outputs[a.pass_name], over_node.inputs[2])
    tree.links.new(over_node.outputs[0], out.inputs["Image"])

    w, h = exr_size(a.input)
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.render.use_compositing = True
    scene.view_settings.view_transform = "Standard"  # plain sRGB, as clshade's own PNGs
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(a.output)
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)
    print("composite.py: %s (%s over %s) -> %s" % (a.input, a.pass_name, a.over, a.output))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
