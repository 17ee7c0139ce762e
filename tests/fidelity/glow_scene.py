"""Blender side of the convexity-glow measurement (run by glow.py, not by hand).

  blender -b --factory-startup -P glow_scene.py -- --wavelength-mm L --amplitude-mm A \
      --radius-mm R --material sss|opaque --light uniform|top --out glow.npz

A closed slab, 30 x 30 x 10 mm, whose top is corrugated, z = A sin(2 pi x / L), seen straight
down by an orthographic camera over a window of 4 L around the centre. Writes the luminance
averaged along y per x pixel ("profile") and "x_mm".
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
    p = argparse.ArgumentParser(prog="glow_scene.py")
    p.add_argument("--wavelength-mm", type=float, required=True)
    p.add_argument("--amplitude-mm", type=float, required=True)
    p.add_argument("--radius-mm", type=float, default=1.0)
    p.add_argument("--material", choices=("sss", "opaque"), required=True)
    p.add_argument("--light", choices=("uniform", "top"), default="uniform")
    p.add_argument("--out", required=True)
    p.add_argument("--pixels", type=int, default=256)
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--seed", type=int, default=1)
    return p.parse_args(argv)


def slab(wavelength, amplitude, size=30.0, depth=10.0):
    steps = max(200, int(np.ceil(size / wavelength * 24)))
    xs = np.linspace(-size / 2, size / 2, steps)
    ys = np.linspace(-size / 2, size / 2, 40)
    x, y = np.meshgrid(xs, ys)
    z = amplitude * np.sin(2 * np.pi * x / wavelength)
    top = np.stack([x, y, z], -1).reshape(-1, 3)
    bottom = np.stack([x, y, np.full_like(z, -depth)], -1).reshape(-1, 3)
    ny, nx = x.shape
    ids = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]
    quads = np.stack([a, b, c, d], -1).reshape(-1, 4)
    faces = [list(q) for q in quads] + [list(q[::-1] + nx * ny) for q in quads]
    off = nx * ny
    for ring in (ids[0, :], ids[:, -1], ids[-1, ::-1], ids[::-1, 0]):
        for i in range(len(ring) - 1):
            faces.append([ring[i + 1], ring[i], ring[i] + off, ring[i + 1] + off])
    mesh = bpy.data.meshes.new("slab")
    mesh.from_pydata(np.concatenate([top, bottom]).tolist(), [], faces)
    mesh.polygons.foreach_set("use_smooth", np.ones(len(mesh.polygons), dtype=bool))
    return mesh


def main():
    args = parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    obj = bpy.data.objects.new("slab", slab(args.wavelength_mm, args.amplitude_mm))
    scene.collection.objects.link(obj)
    material = grey_material("slab", args.material, args.radius_mm)
    obj.data.materials.append(material)
    build_world(argparse.Namespace(light=args.light))
    window = 4 * args.wavelength_mm
    camera_data = bpy.data.cameras.new("camera")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = window
    camera = bpy.data.objects.new("camera", camera_data)
    camera.location = (0.0, 0.0, 20.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    rgba = render_rgba(scene, args.samples, args.seed, args.pixels, args.pixels // 4)
    y = 0.2126 * rgba[..., 0] + 0.7152 * rgba[..., 1] + 0.0722 * rgba[..., 2]
    x_mm = (np.arange(args.pixels) + 0.5) * window / args.pixels - window / 2
    np.savez_compressed(args.out, profile=y.mean(axis=0), x_mm=x_mm)


if __name__ == "__main__":
    main()
