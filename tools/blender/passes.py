# Which passes Blender's compositor offers for an EXR (runs inside Blender): the output
# sockets of a CompositorNodeImage for the file's first view layer, as an artist sees
# them in the Image node. Prints "TYPE MULTILAYER|IMAGE" and "PASSES name ...".
#
#   blender -b --factory-startup --python tools/blender/passes.py -- FILE.exr
import sys

import bpy

path = sys.argv[sys.argv.index("--") + 1]
scene = bpy.context.scene
scene.use_nodes = True
node = scene.node_tree.nodes.new("CompositorNodeImage")
node.image = bpy.data.images.load(path)
print("TYPE", node.image.type)
print("PASSES " + " ".join(o.name for o in node.outputs if o.enabled))
