# Makes tests/data/blender/animated_room.gltf (+ .bin) and animated_room_poses.json with Debian's Blender:
#
#   blender --background --factory-startup --python tests/data/blender/make_animated_scene.py -- tests/data/blender
#
# The scene (Blender's Z-up coordinates, metres, 24 fps, frames 1-73): a closed 8 x 8 x 3 m room, three
# boxes in it (one of them glossy metal), an emissive ceiling panel facing down and a point light; a camera "Camera" parented to
# an empty "Rig", itself under a static empty "Building" (rotated, moved and uniformly scaled), so the
# camera's world transform goes through the full parent chain. Keyframes, one interpolation of each
# kind glTF has:
#   - Rig location: LINEAR (4 keys)                      -> glTF LINEAR translation
#   - Rig rotation (quaternion): CONSTANT (2 keys)       -> glTF STEP rotation
#   - Camera location and rotation (quaternion): BEZIER  -> glTF CUBICSPLINE translation and rotation
# Bezier handles are set FREE at a third of each key interval, so that Blender's curve is exactly the
# cubic Hermite spline glTF's CUBICSPLINE describes (the exporter turns handle slopes into tangents);
# quaternion slopes are kept tangent to the unit sphere, which the exporter's tangents keep exactly to
# first order (it normalises each tangent's control point).
# Rotations are quaternions because Blender interpolates each quaternion component on its own and then
# normalises, as glTF's CUBICSPLINE does (Euler curves do not map exactly, and Blender's LINEAR
# quaternion keys are a normalised lerp where glTF's LINEAR is a slerp).
#
# Export settings (also what the README tells users): glTF Separate; Animation > Always Sample
# Animations off (keep the keyframes' interpolation; on, the default, every frame becomes a LINEAR key,
# which matches Blender only at whole frames), Group by NLA Track off (every object's action goes
# into one glTF animation, here named "walkthrough"), Include > Custom Properties on (the scene's custom
# property "fps" becomes scenes[0].extras.fps, which Candela reads as the path's frame rate), Lighting
# Mode "Raw" (a point light's Blender power is written as the glTF intensity, W/sr for Candela).
#
# animated_room_poses.json: the camera's world matrix as Blender evaluates it at several frames and
# subframes, turned into glTF's +Y-up world coordinates ((x, y, z) -> (x, z, -y), the exporter's axis
# change): eye = the matrix's translation, forward = its -Z axis, up = its +Y axis (Blender cameras
# look along local -Z with +Y up, as glTF cameras do), both normalised. time = frame / fps, the
# exporter's key times.
import json
import math
import os
import sys

import bpy
from mathutils import Euler, Quaternion, Vector

out_dir = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else os.path.dirname(os.path.abspath(__file__))
FPS = 24

# ---- An empty scene ----
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = FPS
scene.render.fps_base = 1.0
scene.frame_start = 1
scene.frame_end = 73
scene.render.resolution_x = 640
scene.render.resolution_y = 480
scene["fps"] = FPS  # exported as scenes[0].extras.fps


def material(name, color, metallic=0.0, roughness=0.5, emission=None, strength=0.0):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    if emission is not None:
        bsdf.inputs["Emission"].default_value = (*emission, 1.0)
        bsdf.inputs["Emission Strength"].default_value = strength
    return m


grey = material("grey", (0.6, 0.6, 0.6))
metal = material("metal", (0.9, 0.8, 0.6), metallic=1.0, roughness=0.3)
panel = material("panel", (0.6, 0.6, 0.6), emission=(1.0, 0.9, 0.8), strength=6.0)


def box(name, location, size, mat):
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=location)
    o = bpy.context.active_object
    o.name = name
    o.scale = size
    o.data.materials.append(mat)
    return o


# ---- Geometry and lights ----
# The room: an 8 x 8 x 3 m box around everything (floor, walls and ceiling; diffuse is two-sided)
room = box("room", (0, 0, 1.5), (8.0, 8.0, 3.0), grey)
box("box_a", (-1.5, 1.5, 0.5), (1.0, 1.0, 1.0), grey)
box("box_b", (1.5, 2.0, 0.75), (0.8, 1.2, 1.5), metal)
box("box_c", (0.5, -1.0, 0.3), (1.6, 0.6, 0.6), grey)
# The ceiling panel faces down: a plane's normal is +Z, turned over about X
bpy.ops.mesh.primitive_plane_add(size=1.0, location=(0, 0.5, 2.8), rotation=(math.pi, 0, 0))
lamp_panel = bpy.context.active_object
lamp_panel.name = "ceiling_panel"
lamp_panel.data.materials.append(panel)
light_data = bpy.data.lights.new("bulb", type='POINT')
light_data.energy = 3.0  # Lighting Mode "Raw": written as intensity 3 (W/sr for Candela)
light_data.color = (1.0, 0.95, 0.9)
bulb = bpy.data.objects.new("bulb", light_data)
bulb.location = (-2.0, -2.0, 2.2)
scene.collection.objects.link(bulb)

# ---- The parent chain: Building (static) > Rig (LINEAR location, CONSTANT rotation) > Camera ----
building = bpy.data.objects.new("Building", None)
scene.collection.objects.link(building)
building.location = (0.5, -0.25, 0.0)
building.rotation_mode = 'XYZ'
building.rotation_euler = (0.0, 0.0, math.radians(20.0))
building.scale = (1.25, 1.25, 1.25)

rig = bpy.data.objects.new("Rig", None)
scene.collection.objects.link(rig)
rig.parent = building  # matrix_parent_inverse stays the identity
rig.rotation_mode = 'QUATERNION'
for frame, loc in [(1, (-1.6, -2.4, 0.0)), (25, (-0.4, -1.6, 0.0)), (49, (0.4, -1.2, 0.1)), (73, (1.2, -0.4, 0.0))]:
    rig.location = loc
    rig.keyframe_insert("location", frame=frame)
for frame, q in [(1, Quaternion((1, 0, 0, 0))), (37, Quaternion(Vector((0, 0, 1)), math.radians(30.0)))]:
    rig.rotation_quaternion = q
    rig.keyframe_insert("rotation_quaternion", frame=frame)

cam_data = bpy.data.cameras.new("Camera")
cam_data.lens = 30.0
cam_data.sensor_fit = 'AUTO'
cam_data.clip_start = 0.05
camera = bpy.data.objects.new("Camera", cam_data)
scene.collection.objects.link(camera)
camera.parent = rig
camera.rotation_mode = 'QUATERNION'
scene.camera = camera
for frame, loc in [(1, (0.0, 0.0, 1.6)), (37, (0.3, 0.2, 1.8)), (73, (0.0, 0.5, 1.5))]:
    camera.location = loc
    camera.keyframe_insert("location", frame=frame)
previous = None
for frame, euler in [(1, (90.0, 0.0, 0.0)), (37, (80.0, 0.0, 25.0)), (73, (95.0, 5.0, -20.0))]:
    q = Euler(tuple(math.radians(a) for a in euler), 'XYZ').to_quaternion()
    if previous is not None and q.dot(previous) < 0:
        q.negate()  # the same hemisphere as the previous key: the short way round
    previous = q
    camera.rotation_quaternion = q
    camera.keyframe_insert("rotation_quaternion", frame=frame)


def set_interpolation(obj, data_path, interpolation):
    curves = sorted((fc for fc in obj.animation_data.action.fcurves if fc.data_path == data_path), key=lambda fc: fc.array_index)
    for fc in curves:
        for k in fc.keyframe_points:
            k.interpolation = interpolation
    if interpolation != 'BEZIER':
        return
    # FREE handles a third of the way to the neighbouring keys, along a Catmull-Rom slope (zero at the
    # ends): Blender's Bezier is then the cubic Hermite spline of those slopes. For quaternions the
    # slope is made tangent to the unit sphere at the key: the exporter normalises each tangent's
    # control point (key + slope), which keeps such a slope to first order but would drop a radial part.
    n = len(curves[0].keyframe_points)
    x = [curves[0].keyframe_points[i].co[0] for i in range(n)]
    values = [[fc.keyframe_points[i].co[1] for fc in curves] for i in range(n)]
    for i in range(n):
        if 0 < i < n - 1:
            slope = [(values[i + 1][c] - values[i - 1][c]) / (x[i + 1] - x[i - 1]) for c in range(len(curves))]
        else:
            slope = [0.0] * len(curves)
        if data_path == "rotation_quaternion":
            q = values[i]
            radial = sum(a * b for a, b in zip(slope, q)) / sum(a * a for a in q)
            slope = [a - radial * b for a, b in zip(slope, q)]
        dl = (x[i] - x[i - 1]) / 3.0 if i > 0 else (x[1] - x[0]) / 3.0
        dr = (x[i + 1] - x[i]) / 3.0 if i < n - 1 else (x[i] - x[i - 1]) / 3.0
        for c, fc in enumerate(curves):
            k = fc.keyframe_points[i]
            k.handle_left_type = 'FREE'
            k.handle_right_type = 'FREE'
            k.handle_left = (x[i] - dl, values[i][c] - slope[c] * dl)
            k.handle_right = (x[i] + dr, values[i][c] + slope[c] * dr)


set_interpolation(rig, "location", 'LINEAR')
set_interpolation(rig, "rotation_quaternion", 'CONSTANT')
set_interpolation(camera, "location", 'BEZIER')
set_interpolation(camera, "rotation_quaternion", 'BEZIER')

# ---- Export ----
os.makedirs(out_dir, exist_ok=True)
gltf_path = os.path.join(out_dir, "animated_room.gltf")
bpy.ops.export_scene.gltf(
    filepath=gltf_path,
    export_format='GLTF_SEPARATE',
    export_yup=True,
    export_cameras=True,
    export_lights=True,
    export_extras=True,
    export_animations=True,
    export_force_sampling=False,
    export_nla_strips=False,
    export_nla_strips_merged_animation_name="walkthrough",
    export_frame_range=True,
    convert_lighting_mode='RAW',
)

# ---- The poses Blender reports ----
def y_up(v):
    return [v.x, v.z, -v.y]


poses = []
for frame, subframe in [(1, 0.0), (7, 0.0), (13, 0.5), (24, 0.0), (25, 0.0), (36, 0.75), (37, 0.0), (44, 0.0),
                        (49, 0.0), (60, 0.25), (72, 0.0), (73, 0.0)]:
    scene.frame_set(frame, subframe=subframe)
    m = camera.matrix_world
    eye = m.to_translation()
    forward = (m.to_3x3() @ Vector((0, 0, -1))).normalized()
    up = (m.to_3x3() @ Vector((0, 1, 0))).normalized()
    poses.append({
        "frame": frame + subframe,
        "time": (frame + subframe) / FPS,
        "eye": y_up(eye),
        "forward": y_up(forward),
        "up": y_up(up),
    })

width = scene.render.resolution_x * scene.render.pixel_aspect_x
height = scene.render.resolution_y * scene.render.pixel_aspect_y
yfov = 2.0 * math.atan(math.tan(cam_data.angle * 0.5) / (width / height))  # sensor fit AUTO, width > height
report = {
    "blender": bpy.app.version_string,
    "gltf": "animated_room.gltf",
    "animation": "walkthrough",
    "camera": "Camera",
    "fps": FPS,
    "first_frame": scene.frame_start,
    "last_frame": scene.frame_end,
    "yfov_degrees": math.degrees(yfov),
    "poses": poses,
}
with open(os.path.join(out_dir, "animated_room_poses.json"), "w") as f:
    json.dump(report, f, indent=1)
    f.write("\n")
print("wrote", gltf_path, "and animated_room_poses.json")
