"""Blender side of bench/compare_cycles.py (run by it as
`blender -b -P bench/cycles_scene.py -- CONFIG.json`): builds the scene the
config describes (a VDB density grid, Volume Scatter + Volume Absorption with
the same extinction, albedo and Henyey-Greenstein g as optivol's TF and phase,
a sun of the same irradiance, the background as a constant world), renders it
with Cycles on the CPU at each sample count, and writes each image's linear RGB
as float32 (.f32, rows from the top) with the wall time of each render in the
config's result file."""
import json
import sys
import time

import bpy
import mathutils
import numpy as np

cfg = json.load(open(sys.argv[sys.argv.index("--") + 1]))

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"
c.use_adaptive_sampling = False
c.use_denoising = False
c.pixel_filter_type = "BOX"
c.filter_width = 1.0
c.sample_clamp_direct = 0.0
c.sample_clamp_indirect = 0.0
c.light_sampling_threshold = 0.0
c.max_bounces = cfg["max_depth"]
c.volume_bounces = cfg["max_depth"] - 1  # optivol's depth counts the camera vertex's first scattering
c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = 0
c.transparent_max_bounces = 1024  # a volume object is entered through a transparent bounding mesh
c.caustics_reflective = c.caustics_refractive = True
c.volume_step_rate = cfg["step_rate"]
c.volume_max_steps = 100000
c.seed = 1
scene.render.threads_mode = "FIXED"
scene.render.threads = cfg["threads"]
scene.render.resolution_x = scene.render.resolution_y = cfg["size"]
scene.render.resolution_percentage = 100
scene.render.film_transparent = False
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.view_settings.exposure = 0
scene.view_settings.gamma = 1
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"

# The density grid, in world units (the VDB's own transform).
bpy.ops.object.volume_import(filepath=cfg["vdb"], align="WORLD", location=(0, 0, 0))
vol = bpy.context.active_object
vol.data.render.space = "WORLD"
vol.data.render.step_size = 0.0  # automatic: the voxel size times the step rate
mat = bpy.data.materials.new("medium")
mat.use_nodes = True
nt = mat.node_tree
nt.nodes.clear()
out = nt.nodes.new("ShaderNodeOutputMaterial")
attr = nt.nodes.new("ShaderNodeAttribute")
attr.attribute_name = "density"
scale = nt.nodes.new("ShaderNodeMath")
scale.operation = "MULTIPLY"
scale.inputs[1].default_value = cfg["sigma"]  # extinction = sigma * value
s_d = nt.nodes.new("ShaderNodeMath")
s_d.operation = "MULTIPLY"
s_d.inputs[1].default_value = cfg["albedo"]
a_d = nt.nodes.new("ShaderNodeMath")
a_d.operation = "MULTIPLY"
a_d.inputs[1].default_value = 1.0 - cfg["albedo"]
scat = nt.nodes.new("ShaderNodeVolumeScatter")
scat.inputs["Color"].default_value = (1, 1, 1, 1)
scat.inputs["Anisotropy"].default_value = cfg["g"]
absb = nt.nodes.new("ShaderNodeVolumeAbsorption")
absb.inputs["Color"].default_value = (0, 0, 0, 1)  # absorption coefficient = density (1 - colour)
add = nt.nodes.new("ShaderNodeAddShader")
nt.links.new(attr.outputs["Fac"], scale.inputs[0])
nt.links.new(scale.outputs[0], s_d.inputs[0])
nt.links.new(scale.outputs[0], a_d.inputs[0])
nt.links.new(s_d.outputs[0], scat.inputs["Density"])
nt.links.new(a_d.outputs[0], absb.inputs["Density"])
nt.links.new(scat.outputs[0], add.inputs[0])
nt.links.new(absb.outputs[0], add.inputs[1])
nt.links.new(add.outputs[0], out.inputs["Volume"])
vol.data.materials.append(mat)

# The sun: strength is irradiance on a plane normal to it; it shines along -Z.
sun_data = bpy.data.lights.new("sun", type="SUN")
sun_data.energy = cfg["sun_irradiance"]
sun_data.angle = 0.0
sun = bpy.data.objects.new("sun", sun_data)
scene.collection.objects.link(sun)
sun.rotation_mode = "QUATERNION"
sun.rotation_quaternion = mathutils.Vector(cfg["sun_direction"]).normalized().to_track_quat("-Z", "Y")

world = bpy.data.worlds.new("world")
scene.world = world
world.use_nodes = True
bg = world.node_tree.nodes["Background"]
bg.inputs["Color"].default_value = (*cfg["background"], 1)
bg.inputs["Strength"].default_value = 1.0

cam_data = bpy.data.cameras.new("camera")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle = np.radians(cfg["view_angle"])
cam_data.clip_start = 1e-3
cam_data.clip_end = 1e3
cam = bpy.data.objects.new("camera", cam_data)
scene.collection.objects.link(cam)
cam.location = cfg["position"]
# Blender's camera looks along its -Z with +Y up: its axes from the view.
back = (mathutils.Vector(cfg["position"]) - mathutils.Vector(cfg["focal_point"])).normalized()
up = mathutils.Vector(cfg["view_up"])
up = (up - back * up.dot(back)).normalized()
right = up.cross(back)
cam.rotation_mode = "QUATERNION"
cam.rotation_quaternion = mathutils.Matrix((right, up, back)).transposed().to_quaternion()
scene.camera = cam

results = []
for spp in cfg["samples"]:
    c.samples = spp
    path = "%s/cycles_%d.exr" % (cfg["dir"], spp)
    scene.render.filepath = path
    t0 = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    seconds = time.perf_counter() - t0
    img = bpy.data.images.load(path)
    img.colorspace_settings.is_data = True
    px = np.array(img.pixels[:], dtype=np.float32).reshape(cfg["size"], cfg["size"], 4)[::-1, :, :3]
    px.tofile("%s/cycles_%d.f32" % (cfg["dir"], spp))
    bpy.data.images.remove(img)
    results.append({"samples": spp, "seconds": seconds})
    print("cycles %d spp: %.3f s" % (spp, seconds), flush=True)
json.dump(results, open(cfg["result"], "w"))
