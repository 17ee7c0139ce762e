"""Blender side of the knife-edge measurement (run by knife_edge.py, not by hand).

  blender -b --factory-startup -P knife_edge_scene.py -- --edge light|albedo \
      --radius-mm R --out edge.npz [--pixels 400 --samples 256 --window-mm 12]

A 60 x 60 x 20 mm slab of the random-walk material, seen straight down by an orthographic camera
over a --window-mm wide window around x = 0.
  light:  albedo 0.5 everywhere, lit by a sun straight down (0.05 degrees wide) whose light is
          cut at x < 0 by a plate 0.05 mm above the slab that the camera does not see: the
          irradiance is a step, and the print shows how scattering spreads it.
  albedo: lit by a uniform white sky, albedo 0.8 at x > 0 and 0.2 at x < 0: shows whether the
          material blurs its colour (Cycles takes a walk's colour where light enters).
Writes "profile" (the luminance averaged along y, per x pixel), "x_mm" and "rgba".
"""

import argparse
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from render_print import render_rgba  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="knife_edge_scene.py")
    p.add_argument("--edge", choices=("light", "albedo"), required=True)
    p.add_argument("--radius-mm", type=float, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--pixels", type=int, default=400)
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--window-mm", type=float, default=12.0)
    p.add_argument("--seed", type=int, default=1)
    return p.parse_args(argv)


def box(name, size, location):
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=location)
    obj = bpy.context.active_object
    obj.name = name
    obj.scale = size
    bpy.ops.object.transform_apply(scale=True)
    return obj


def slab_material(radius_mm, edge):
    material = bpy.data.materials.new("slab")
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    sss = nodes.new("ShaderNodeSubsurfaceScattering")
    sss.falloff = "RANDOM_WALK"
    sss.inputs["Scale"].default_value = radius_mm
    sss.inputs["Radius"].default_value = (1.0, 1.0, 1.0)
    if edge == "albedo":
        # Position-dependent colour: 0.2 + 0.6 * (x > 0), from the object coordinates.
        coords = nodes.new("ShaderNodeTexCoord")
        split = nodes.new("ShaderNodeSeparateXYZ")
        step = nodes.new("ShaderNodeMath")
        step.operation = "GREATER_THAN"
        step.inputs[1].default_value = 0.0
        scale = nodes.new("ShaderNodeMath")
        scale.operation = "MULTIPLY_ADD"
        scale.inputs[1].default_value = 0.6
        scale.inputs[2].default_value = 0.2
        links.new(coords.outputs["Object"], split.inputs["Vector"])
        links.new(split.outputs["X"], step.inputs[0])
        links.new(step.outputs["Value"], scale.inputs[0])
        links.new(scale.outputs["Value"], sss.inputs["Color"])
    else:
        sss.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    links.new(sss.outputs["BSSRDF"], out.inputs["Surface"])
    return material


def main():
    args = parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    slab = box("slab", (60.0, 60.0, 20.0), (0.0, 0.0, -10.0))
    slab.data.materials.append(slab_material(args.radius_mm, args.edge))
    world = bpy.data.worlds.new("sky")
    scene.world = world
    world.use_nodes = True
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    if args.edge == "albedo":
        background.inputs["Strength"].default_value = 1.0
    else:
        background.inputs["Strength"].default_value = 0.0
        blocker = box("blocker", (40.0, 80.0, 0.02), (-20.0, 0.0, 0.06))
        blocker.visible_camera = False
        blocker.visible_diffuse = False
        blocker.visible_glossy = False
        blocker.visible_transmission = False
        sun_data = bpy.data.lights.new("sun", "SUN")
        sun_data.energy = 3.0
        sun_data.angle = np.radians(0.05)
        sun = bpy.data.objects.new("sun", sun_data)
        scene.collection.objects.link(sun)
    camera_data = bpy.data.cameras.new("camera")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = args.window_mm
    camera = bpy.data.objects.new("camera", camera_data)
    camera.location = (0.0, 0.0, 30.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    rgba = render_rgba(scene, args.samples, args.seed, args.pixels, args.pixels // 4)
    y = 0.2126 * rgba[..., 0] + 0.7152 * rgba[..., 1] + 0.0722 * rgba[..., 2]
    mm_per_px = args.window_mm / args.pixels
    x_mm = (np.arange(args.pixels) + 0.5) * mm_per_px - args.window_mm / 2
    np.savez_compressed(args.out, profile=y.mean(axis=0), x_mm=x_mm, rgba=rgba)


if __name__ == "__main__":
    main()
