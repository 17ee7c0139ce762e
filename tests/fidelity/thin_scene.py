"""Blender side of the transmission measurement (run by thin.py, not by hand).

  blender -b --factory-startup -P thin_scene.py -- --thickness-mm T --radius-mm R \
      --material sss|opaque --light uniform|top --view top|bottom --out thin.npz [--albedo 0.5]

A horizontal slab, 30 x 30 mm and T thick (top face at z = 0), of the random-walk material
(albedo 0.5) or a Lambertian one, floating in the sky of render_print.py, seen straight down
(view top) or straight up (view bottom) by an orthographic camera over its central 6 x 6 mm.
Under the uniform sky both faces are lit alike; under light from above only the top face is,
so the bottom face shows only light that went through. Writes "luminance" (the mean over the
window) and "rgba".
"""

import argparse
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from render_print import build_world, grey_material, render_rgba  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="thin_scene.py")
    p.add_argument("--thickness-mm", type=float, required=True)
    p.add_argument("--radius-mm", type=float, default=1.0)
    p.add_argument("--material", choices=("sss", "opaque"), required=True)
    p.add_argument("--light", choices=("uniform", "top"), default="uniform")
    p.add_argument("--view", choices=("top", "bottom"), default="top")
    p.add_argument("--out", required=True)
    p.add_argument("--pixels", type=int, default=48)
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--albedo", type=float, default=0.5)
    return p.parse_args(argv)


def main():
    args = parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, -args.thickness_mm / 2))
    slab = bpy.context.active_object
    slab.scale = (30.0, 30.0, args.thickness_mm)
    bpy.ops.object.transform_apply(scale=True)
    material = grey_material("slab", args.material, args.radius_mm, args.albedo)
    slab.data.materials.append(material)
    build_world(argparse.Namespace(light=args.light))
    camera_data = bpy.data.cameras.new("camera")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = 6.0
    camera = bpy.data.objects.new("camera", camera_data)
    if args.view == "top":
        camera.location = (0.0, 0.0, 20.0)
    else:
        camera.location = (0.0, 0.0, -args.thickness_mm - 20.0)
        camera.rotation_euler = (np.pi, 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    rgba = render_rgba(scene, args.samples, args.seed, args.pixels, args.pixels)
    y = 0.2126 * rgba[..., 0] + 0.7152 * rgba[..., 1] + 0.0722 * rgba[..., 2]
    np.savez_compressed(args.out, luminance=np.float64(y.mean()), rgba=rgba)


if __name__ == "__main__":
    main()
