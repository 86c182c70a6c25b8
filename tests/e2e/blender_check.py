"""Runs inside Blender (blender -b --factory-startup -P blender_check.py -- CONFIG.json): imports one of
lumiere's exports with Blender's own importer and prints what Blender made of it as one line,
LUMIERE_RESULT {json}:
- per material, the Principled BSDF's inputs (base colour, metallic, roughness, specular, specular tint,
  emission, emission strength, whether the base colour is a texture);
- the world normal of the object named `floor` (its polygons' area-weighted mean);
- the cameras (world location, vertical field of view);
- with "render" in the config, a small Cycles render from the camera and, per object, the render's and
  the photo's mean linear colour over the pixels lumiere's index map gives that object (every material
  black on its back first: front_only).

CONFIG: {"format": "gltf" | "obj" | "obj_legacy", "path": FILE,
         "camera": {"location": [x, y, z], "rotation": [[3x3 world from camera, Blender's axes]],
                    "angle_y": rad} (for the OBJ, which has no camera),
         "render": {"scale": 4, "samples": 64, "out": EXR, "photo": EXR, "photo_scale": s,
                    "index": PNG (16-bit codes), "legend": {"code": name}}}"""
import json
import math
import sys

import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Debian's Blender 3.4 glTF importer predates numpy 1.24, which removed numpy.bool
import bpy
import mathutils

config = json.load(open(sys.argv[sys.argv.index("--") + 1]))
bpy.ops.wm.read_factory_settings(use_empty=True)
if config["format"] == "gltf":
    bpy.ops.import_scene.gltf(filepath=config["path"])
elif config["format"] == "obj":
    # lumiere's OBJ is +Z up (docs/export.md): tell the importer so.
    bpy.ops.wm.obj_import(filepath=config["path"], forward_axis="Y", up_axis="Z")
else:
    bpy.ops.preferences.addon_enable(module="io_scene_obj")
    bpy.ops.import_scene.obj(filepath=config["path"], axis_forward="Y", axis_up="Z")


def principled(material):
    if not material.use_nodes:
        return None
    for node in material.node_tree.nodes:
        if node.type == "BSDF_PRINCIPLED":
            return node
    return None


materials = {}
for m in bpy.data.materials:
    node = principled(m)
    if node is None:
        continue
    inputs = node.inputs
    materials[m.name] = {
        "base": list(inputs["Base Color"].default_value)[:3],
        "textured": inputs["Base Color"].is_linked,
        "metallic": inputs["Metallic"].default_value,
        "roughness": inputs["Roughness"].default_value,
        "specular": inputs["Specular"].default_value,
        "specular_tint": inputs["Specular Tint"].default_value,
        "emission": list(inputs["Emission"].default_value)[:3],
        "emission_strength": inputs["Emission Strength"].default_value,
    }

objects = {}
floor_normal = None
for o in bpy.data.objects:
    if o.type != "MESH":
        continue
    name = o.name
    objects[name] = [s.material.name for s in o.material_slots if s.material]
    if name == "floor":
        total = mathutils.Vector((0, 0, 0))
        normal_matrix = o.matrix_world.to_3x3().inverted().transposed()
        for p in o.data.polygons:
            total += (normal_matrix @ p.normal).normalized() * p.area
        floor_normal = list(total.normalized())

cameras = [{"name": o.name, "location": list(o.matrix_world.translation), "angle_y": o.data.angle_y,
            "sensor_fit": o.data.sensor_fit}
           for o in bpy.data.objects if o.type == "CAMERA"]
result = {"materials": materials, "objects": objects, "meshes": len(bpy.data.meshes), "floor_normal": floor_normal,
          "cameras": cameras}


def pixels(path, non_colour=False):
    image = bpy.data.images.load(path)
    if non_colour:
        image.colorspace_settings.name = "Non-Color"
    w, h = image.size
    a = numpy.array(image.pixels[:], dtype=numpy.float64).reshape(h, w, image.channels)
    return a[::-1]  # Blender's rows run bottom to top


def front_only(material):
    """glTF's doubleSided false and the bundle's rule (surfaces reflect and emit on their front only), which
    Blender's importers keep for the viewport (backface culling) but not for Cycles: the back made black, as
    the fixtures' renderer does (fixtures/blender/render.py)."""
    tree = material.node_tree
    output = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    front = output.inputs["Surface"].links[0].from_socket
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    mix = tree.nodes.new("ShaderNodeMixShader")
    black = tree.nodes.new("ShaderNodeBsdfDiffuse")
    black.inputs["Color"].default_value = (0, 0, 0, 1)
    tree.links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
    tree.links.new(front, mix.inputs[1])
    tree.links.new(black.outputs["BSDF"], mix.inputs[2])
    tree.links.new(mix.outputs["Shader"], output.inputs["Surface"])


render = config.get("render")
if render:
    for m in bpy.data.materials:
        if m.use_nodes and principled(m) is not None:
            front_only(m)
    scene = bpy.context.scene
    camera = next((o for o in bpy.data.objects if o.type == "CAMERA"), None)
    if camera is None:
        data = bpy.data.cameras.new("registered")
        camera = bpy.data.objects.new("registered", data)
        scene.collection.objects.link(camera)
        c = config["camera"]
        camera.matrix_world = mathutils.Matrix.Translation(c["location"]) @ mathutils.Matrix(c["rotation"]).to_4x4()
        data.sensor_fit, data.lens_unit, data.angle_y = "VERTICAL", "FOV", c["angle_y"]
    scene.camera = camera
    index = numpy.rint(pixels(render["index"], True)[:, :, 0] * 65535).astype(numpy.int64)
    photo = pixels(render["photo"])[:, :, :3] / render["photo_scale"]
    height, width = index.shape
    k = render["scale"]
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = render["samples"]
    scene.cycles.use_denoising = False
    scene.cycles.seed = 1
    scene.render.resolution_x, scene.render.resolution_y = width // k, height // k
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = render["out"]
    bpy.ops.render.render(write_still=True)
    shot = pixels(render["out"])[:, :, :3]
    h, w = height // k, width // k
    blocks = index[:h * k, :w * k].reshape(h, k, w, k).transpose(0, 2, 1, 3).reshape(h, w, k * k)
    same = (blocks == blocks[:, :, :1]).all(axis=2)
    code = blocks[:, :, 0]
    photo_blocks = photo[:h * k, :w * k].reshape(h, k, w, k, 3).mean(axis=(1, 3))
    per_object = {}
    for key, name in render["legend"].items():
        if name is None or name.startswith("tag:"):
            continue
        where = same & (code == int(key))
        n = int(where.sum())
        if n:
            per_object[name] = {"blocks": n, "render": list(shot[where].mean(axis=0)),
                                "photo": list(photo_blocks[where].mean(axis=0))}
    result["render"] = per_object

print("LUMIERE_RESULT " + json.dumps(result))
