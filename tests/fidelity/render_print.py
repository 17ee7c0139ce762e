"""Blender Cycles render of a printed copy: the print simulator's renderer.

Run by Blender, not by python3:
  blender -b --factory-startup -P tests/fidelity/render_print.py -- \
      --mesh job.ply --out render.npz --material sss --radius-mm 1.0 --light top \
      --view front --pixels 320 --samples 512 --seed 1 [--albedo 0.5]

The mesh is the engine's binary PLY in millimetres (1 Blender unit = 1 mm). Its uchar colours
are taken as linear reflectance (albedo), not as sRGB: the engine's model multiplies colour by
irradiance, and the printer's own colour profile is what must make that true on paper.
--albedo replaces every vertex colour with one grey (the opaque reference and the plain print).

Materials: "opaque" is a Lambertian diffuse; "sss" is Cycles' random-walk subsurface
scattering with the given radius (the mean free path scale, Cycles' "Scale" with radius 1, in
mm), the colour as its albedo; "albedo" renders the colour alone, as an emission lit by
nothing (the image-space print model, image_model.py, multiplies it into a plain render). Lights: "uniform" is a white sky of radiance 1 from every
direction; "top" a sky whose radiance is max(0, w.z) (the engine's --lighting top);
"grazing" a sun of angular diameter 2 x --spread-deg from --light-dir, no sky. The camera is
orthographic, framing the mesh's bounding box, looking from the --view side; adaptive sampling
and denoising are off so that noise is the plain Monte Carlo noise of --samples per pixel.

Writes an .npz with "rgba" (H x W x 4 float32, linear, row 0 at the top) and "mm_per_px".
"""

import argparse
import math
import os
import sys
import tempfile

import bpy
import numpy as np
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ply_io import read_ply  # noqa: E402

VIEWS = {"front": (0, -1, 0), "back": (0, 1, 0), "left": (-1, 0, 0), "right": (1, 0, 0),
         "top": (0, 0, 1), "oblique": (-1, -1, 0.6)}


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="render_print.py")
    p.add_argument("--mesh", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--material", choices=("opaque", "sss", "albedo"), required=True)
    p.add_argument("--radius-mm", type=float, default=1.0)
    p.add_argument("--light", choices=("uniform", "top", "grazing"), default="top")
    p.add_argument("--light-dir", default="-1,-1,0.5")
    p.add_argument("--spread-deg", type=float, default=5.0)
    p.add_argument("--view", default="front")
    p.add_argument("--pixels", type=int, default=320)
    p.add_argument("--samples", type=int, default=512)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--albedo", type=float, default=None)
    p.add_argument("--frame", default=None,
                   help="xmin,ymin,zmin,xmax,ymax,zmax to frame instead of the mesh's box")
    return p.parse_args(argv)


def direction(text):
    if text in VIEWS:
        v = Vector(VIEWS[text])
    else:
        v = Vector([float(x) for x in text.split(",")])
    return v.normalized()


def build_mesh(ply, albedo):
    n, m = len(ply.positions), len(ply.faces)
    mesh = bpy.data.meshes.new("print")
    mesh.vertices.add(n)
    mesh.vertices.foreach_set("co", ply.positions.astype(np.float32).ravel())
    mesh.loops.add(3 * m)
    mesh.loops.foreach_set("vertex_index", ply.faces.astype(np.int32).ravel())
    mesh.polygons.add(m)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * m, 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(m, 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    mesh.polygons.foreach_set("use_smooth", np.ones(m, dtype=bool))
    if albedo is not None:
        colors = np.full((n, 3), albedo)
    elif ply.colors is not None:
        colors = ply.colors
    else:
        raise SystemExit(f"{ply}: no vertex colours and no --albedo")
    rgba = np.concatenate([colors, np.ones((n, 1))], axis=1).astype(np.float32)
    attribute = mesh.attributes.new("albedo", "FLOAT_COLOR", "POINT")
    attribute.data.foreach_set("color", rgba.ravel())
    obj = bpy.data.objects.new("print", mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def build_material(obj, kind, radius_mm):
    material = bpy.data.materials.new("print")
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    color = nodes.new("ShaderNodeAttribute")
    color.attribute_name = "albedo"
    if kind == "albedo":
        # The colour itself, lit by nothing: what the print's albedo looks like from the view.
        shader = nodes.new("ShaderNodeEmission")
        shader.inputs["Strength"].default_value = 1.0
        links.new(color.outputs["Color"], shader.inputs["Color"])
        links.new(shader.outputs["Emission"], out.inputs["Surface"])
    elif kind == "opaque":
        shader = nodes.new("ShaderNodeBsdfDiffuse")
        shader.inputs["Roughness"].default_value = 0.0
        links.new(color.outputs["Color"], shader.inputs["Color"])
        links.new(shader.outputs["BSDF"], out.inputs["Surface"])
    else:
        shader = nodes.new("ShaderNodeSubsurfaceScattering")
        shader.falloff = "RANDOM_WALK"
        shader.inputs["Scale"].default_value = radius_mm
        shader.inputs["Radius"].default_value = (1.0, 1.0, 1.0)
        links.new(color.outputs["Color"], shader.inputs["Color"])
        links.new(shader.outputs["BSSRDF"], out.inputs["Surface"])
    obj.data.materials.append(material)


def grey_material(name, kind, radius_mm, albedo=0.5):
    """A material of one grey: "sss" (random walk of radius_mm, as build_material's) or
    "opaque" (Lambertian), for the measurement scenes (glow, thin parts)."""
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    if kind == "sss":
        shader = nodes.new("ShaderNodeSubsurfaceScattering")
        shader.falloff = "RANDOM_WALK"
        shader.inputs["Scale"].default_value = radius_mm
        shader.inputs["Radius"].default_value = (1.0, 1.0, 1.0)
        shader.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
        links.new(shader.outputs["BSSRDF"], out.inputs["Surface"])
    else:
        shader = nodes.new("ShaderNodeBsdfDiffuse")
        shader.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
        links.new(shader.outputs["BSDF"], out.inputs["Surface"])
    return material


def build_world(args):
    world = bpy.data.worlds.new("sky")
    bpy.context.scene.world = world
    world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    background = nodes["Background"]
    background.inputs["Color"].default_value = (1, 1, 1, 1)
    if args.light == "uniform":
        background.inputs["Strength"].default_value = 1.0
    elif args.light == "top":
        coords = nodes.new("ShaderNodeTexCoord")
        split = nodes.new("ShaderNodeSeparateXYZ")
        clamp = nodes.new("ShaderNodeMath")
        clamp.operation = "MAXIMUM"
        clamp.inputs[1].default_value = 0.0
        links.new(coords.outputs["Generated"], split.inputs["Vector"])
        links.new(split.outputs["Z"], clamp.inputs[0])
        links.new(clamp.outputs["Value"], background.inputs["Strength"])
    else:
        background.inputs["Strength"].default_value = 0.0
        sun_data = bpy.data.lights.new("sun", "SUN")
        sun_data.energy = 3.0
        sun_data.angle = math.radians(2 * args.spread_deg)
        sun = bpy.data.objects.new("sun", sun_data)
        towards = direction(args.light_dir)
        sun.rotation_euler = towards.to_track_quat("Z", "Y").to_euler()
        bpy.context.scene.collection.objects.link(sun)


def build_camera(args, ply):
    if args.frame:
        box = np.array([float(x) for x in args.frame.split(",")]).reshape(2, 3)
    else:
        box = np.stack([ply.positions.min(axis=0), ply.positions.max(axis=0)])
    centre = Vector(box.mean(axis=0))
    radius = float(np.linalg.norm(box[1] - box[0])) / 2
    view = direction(args.view)
    camera_data = bpy.data.cameras.new("camera")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = 2 * radius * 1.02
    camera_data.clip_start = 0.01
    camera_data.clip_end = 8 * radius + 10
    camera = bpy.data.objects.new("camera", camera_data)
    camera.location = centre + view * (3 * radius + 5)
    # The camera looks down its -Z with +Y up; a view straight down keeps +Y towards +Y.
    track = view if abs(view.z) < 0.99 else (view + Vector((0, -1e-3, 0))).normalized()
    camera.rotation_euler = track.to_track_quat("Z", "Y").to_euler()
    bpy.context.scene.collection.objects.link(camera)
    bpy.context.scene.camera = camera
    return camera_data.ortho_scale / args.pixels


def render_rgba(scene, samples, seed, width, height, transparent=False):
    """Renders the scene with Cycles on the CPU, plain Monte Carlo (no adaptive sampling, no
    denoising), and returns linear RGBA, row 0 at the top."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.seed = seed
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.render.film_transparent = transparent
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"
    with tempfile.TemporaryDirectory() as tmp:
        scene.render.filepath = os.path.join(tmp, "render.exr")
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(scene.render.filepath)
        pixels = np.empty(len(image.pixels), dtype=np.float32)
        image.pixels.foreach_get(pixels)
        rgba = pixels.reshape(image.size[1], image.size[0], 4)[::-1].copy()
        bpy.data.images.remove(image)
    return rgba


def render(args):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    ply = read_ply(args.mesh)
    obj = build_mesh(ply, args.albedo)
    build_material(obj, args.material, args.radius_mm)
    build_world(args)
    mm_per_px = build_camera(args, ply)
    rgba = render_rgba(scene, args.samples, args.seed, args.pixels, args.pixels, transparent=True)
    partial = args.out + ".part.npz"
    np.savez_compressed(partial, rgba=rgba, mm_per_px=np.float64(mm_per_px))
    os.replace(partial, args.out)


if __name__ == "__main__":
    render(parse_args())
