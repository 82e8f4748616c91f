# Renders the frame that rdpn_bench_vs_cycles exports (scene.json) with Blender's Cycles, as
# BlenderProc renders BOP's PBR sets: CPU, `samples` samples with an adaptive threshold, 3
# bounces of every kind, no denoiser. Run by scripts/bench_vs_cycles.sh:
#
#   blender -b --factory-startup -noaudio --python-exit-code 1 -P scripts/cycles_render.py -- \
#       SCENE_JSON OUT_PNG SAMPLES ADAPTIVE_THRESHOLD THREADS SEED
#
# ADAPTIVE_THRESHOLD 0 turns adaptive sampling off (the reference, rendered with another SEED so
# that its samples are independent of the image it judges). Prints
# "CYCLES_RENDER_SECONDS <s>": the time of the render call alone (scene set-up and Blender's
# start-up left out, as rdpn-render's times leave out loading the models).
#
# The scene as close as Principled BSDF allows: world = the OpenCV camera frame in metres (the
# camera at the origin looking down +z, y down); every object's material a Principled BSDF
# (GGX, the same base colour / metallic / specular / roughness parametrisation) whose base colour
# is the model's vertex colours times its tint, or a constant; the rectangle light one-sided and
# invisible to the camera, its power = radiance * pi * area; the point light with radius 0, its
# power = 4 pi * intensity; the environment a uniform world colour.
import json
import math
import sys
import time

import bpy
from mathutils import Matrix

argv = sys.argv[sys.argv.index("--") + 1:]
scene_file, out_png = argv[0], argv[1]
samples, threshold, threads, seed = int(argv[2]), float(argv[3]), int(argv[4]), int(argv[5])
with open(scene_file) as f:
    S = json.load(f)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
cycles = scene.cycles
cycles.device = "CPU"
cycles.samples = samples
cycles.use_adaptive_sampling = threshold > 0
cycles.adaptive_threshold = threshold
cycles.max_bounces = 3
cycles.diffuse_bounces = 3
cycles.glossy_bounces = 3
cycles.transmission_bounces = 3
cycles.transparent_max_bounces = 3
cycles.volume_bounces = 0
cycles.caustics_reflective = False
cycles.caustics_refractive = False
cycles.use_denoising = False
cycles.seed = seed
scene.render.threads_mode = "FIXED"
scene.render.threads = threads
K = S["camera"]
scene.render.resolution_x = K["width"]
scene.render.resolution_y = K["height"]
scene.render.resolution_percentage = 100
scene.render.pixel_aspect_x = 1.0
scene.render.pixel_aspect_y = K["fx"] / K["fy"]
scene.render.film_transparent = False
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGB"
scene.render.image_settings.color_depth = "8"
scene.render.filepath = out_png

world = bpy.data.worlds.new("environment")
scene.world = world
world.use_nodes = True
background = world.node_tree.nodes["Background"]
background.inputs["Color"].default_value = (*S["environment"], 1.0)
background.inputs["Strength"].default_value = 1.0

# The camera: OpenCV axes to Blender's (x right, y up, looking down -z); pixel centres at
# integer coordinates (OpenCV), Blender's at half-integers.
camera_data = bpy.data.cameras.new("camera")
camera = bpy.data.objects.new("camera", camera_data)
scene.collection.objects.link(camera)
scene.camera = camera
camera.matrix_world = Matrix(((1, 0, 0, 0), (0, -1, 0, 0), (0, 0, -1, 0), (0, 0, 0, 1)))
camera_data.sensor_fit = "HORIZONTAL"
camera_data.sensor_width = 36.0
camera_data.lens = K["fx"] * 36.0 / K["width"]
camera_data.shift_x = -(K["cx"] + 0.5 - K["width"] / 2.0) / K["width"]
camera_data.shift_y = (K["cy"] + 0.5 - K["height"] / 2.0) / K["width"]
camera_data.clip_start = 0.01
camera_data.clip_end = 100.0


def pose(R, t_mm, scale=(1.0, 1.0, 1.0), mesh_mm=True):
    """World matrix of an object whose mesh is in mm (mesh_mm) or unit-sized (scale in mm)."""
    s = [0.001 * v for v in scale] if not mesh_mm else [0.001] * 3
    return Matrix([[R[r][0] * s[0], R[r][1] * s[1], R[r][2] * s[2], 0.001 * t_mm[r]]
                   for r in range(3)] + [[0, 0, 0, 1]])


def principled(name, m):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    bsdf = nodes["Principled BSDF"]
    bsdf.distribution = "GGX"
    bsdf.inputs["Metallic"].default_value = m["metallic"]
    bsdf.inputs["Specular"].default_value = m["specular"]
    bsdf.inputs["Roughness"].default_value = m["roughness"]
    if m["vertex_colors"]:
        attribute = nodes.new("ShaderNodeAttribute")
        attribute.attribute_name = "Col"
        tint = nodes.new("ShaderNodeMixRGB")
        tint.blend_type = "MULTIPLY"
        tint.inputs["Fac"].default_value = 1.0
        tint.inputs["Color2"].default_value = (*m["tint"], 1.0)
        links.new(attribute.outputs["Color"], tint.inputs["Color1"])
        links.new(tint.outputs["Color"], bsdf.inputs["Base Color"])
    else:
        bsdf.inputs["Base Color"].default_value = (*m["base_color"], 1.0)
    return material


meshes = {}
for i, instance in enumerate(S["instances"]):
    path = instance["ply"]
    if path not in meshes:
        bpy.ops.import_mesh.ply(filepath=path)
        imported = bpy.context.selected_objects[0]
        meshes[path] = imported.data
        bpy.data.objects.remove(imported)
    mesh = meshes[path].copy()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    mesh.materials.clear()
    mesh.materials.append(principled("object_%d" % i, instance["material"]))
    obj = bpy.data.objects.new("object_%d" % i, mesh)
    scene.collection.objects.link(obj)
    obj.matrix_world = pose(instance["R"], instance["t_mm"])

floor = S["floor"]
floor_mesh = bpy.data.meshes.new("floor")
floor_mesh.from_pydata([(-0.5, -0.5, 0), (0.5, -0.5, 0), (0.5, 0.5, 0), (-0.5, 0.5, 0)], [],
                       [(0, 1, 2, 3)])
floor_mesh.materials.append(principled("floor", floor["material"]))
floor_obj = bpy.data.objects.new("floor", floor_mesh)
scene.collection.objects.link(floor_obj)
floor_obj.matrix_world = pose(floor["R"], floor["t_mm"], (*floor["size_mm"], 1.0), mesh_mm=False)

for i, light in enumerate(S["area_lights"]):
    eu = [0.001 * v for v in light["edge_u_mm"]]
    ev = [0.001 * v for v in light["edge_v_mm"]]
    lu, lv = math.sqrt(sum(v * v for v in eu)), math.sqrt(sum(v * v for v in ev))
    u = [v / lu for v in eu]
    v_ = [v / lv for v in ev]
    # rdpn emits on the side of edge_u x edge_v; Blender's area light along its local -z: local
    # x = edge_v, y = edge_u makes x cross y = -(edge_u x edge_v).
    z = [u[1] * v_[2] - u[2] * v_[1], u[2] * v_[0] - u[0] * v_[2], u[0] * v_[1] - u[1] * v_[0]]
    z = [-c for c in z]
    centre = [0.001 * light["corner_mm"][r] + 0.5 * (eu[r] + ev[r]) for r in range(3)]
    data = bpy.data.lights.new("area_%d" % i, type="AREA")
    data.shape = "RECTANGLE"
    data.size, data.size_y = lv, lu
    radiance = light["radiance"]
    peak = max(radiance)
    data.color = [c / peak for c in radiance]
    data.energy = peak * math.pi * lu * lv
    data.cycles.cast_shadow = True
    obj = bpy.data.objects.new("area_%d" % i, data)
    obj.visible_camera = False
    scene.collection.objects.link(obj)
    obj.matrix_world = Matrix([[v_[r], u[r], z[r], centre[r]] for r in range(3)] + [[0, 0, 0, 1]])

for i, light in enumerate(S["point_lights"]):
    data = bpy.data.lights.new("point_%d" % i, type="POINT")
    data.shadow_soft_size = 0.0
    data.color = light["color"]
    data.energy = 4 * math.pi * light["intensity"]
    obj = bpy.data.objects.new("point_%d" % i, data)
    scene.collection.objects.link(obj)
    obj.location = [0.001 * v for v in light["position_mm"]]

start = time.time()
bpy.ops.render.render(write_still=True)
print("CYCLES_RENDER_SECONDS %.3f" % (time.time() - start), flush=True)
