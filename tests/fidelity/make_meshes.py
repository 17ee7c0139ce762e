"""Makes the fidelity benchmark's two synthetic test meshes (run by Blender, deterministic):

  blender -b --factory-startup -P tests/fidelity/make_meshes.py -- OUT_DIR

  relief.ply   a carved tablet standing upright, 80 wide, 60 tall, 8 thick, closed, its face
               towards -Y: V-grooves of eight widths (0.3 to
               4 units), rows of domes and of pits of five radii, and a fine chisel-mark noise.
               Detail of known scales, like an inscription or a coin.
  suzanne.ply  Blender's monkey head, subdivided three times (about 31,000 vertices), with a
               fine weathering displacement: a bust-like shape with eyes, brows, ears and a
               rough stone skin.
Neither is tuned to a result: they exist so the benchmark is not judged on the bunny alone.
"""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ply_io import PlyMesh, write_ply  # noqa: E402


def relief_height(x, y, rng_noise):
    h = np.zeros_like(x)
    # V-grooves across the upper band: widths 0.3 .. 4, depth half the width.
    for k, width in enumerate((0.3, 0.5, 0.8, 1.2, 1.6, 2.2, 3.0, 4.0)):
        cx = -34 + k * 9.5
        h -= np.clip(0.5 * width - np.abs(x - cx), 0, None) * ((y > 5) & (y < 26))
    # Domes (row at y = -8) and pits (row at y = -21): radii 0.4 .. 3.
    for k, radius in enumerate((0.4, 0.8, 1.4, 2.0, 3.0)):
        cx = -30 + k * 14
        for cy, sign in ((-8.0, 1.0), (-21.0, -1.0)):
            r2 = (x - cx) ** 2 + (y - cy) ** 2
            h += sign * 0.6 * np.sqrt(np.clip(radius ** 2 - r2, 0, None))
    return h + rng_noise


def make_relief(path, nx=320, ny=240):
    rng = np.random.default_rng(11)
    xs, ys = np.linspace(-40, 40, nx), np.linspace(-30, 30, ny)
    x, y = np.meshgrid(xs, ys)
    noise = rng.normal(0, 1, x.shape)
    for _ in range(3):  # smoothed noise: chisel marks of about two grid steps
        noise = (noise + np.roll(noise, 1, 0) + np.roll(noise, -1, 0) + np.roll(noise, 1, 1)
                 + np.roll(noise, -1, 1)) / 5
    z = 8.0 + relief_height(x, y, 0.25 * noise / noise.std() * 0.2)
    top = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    bottom = np.stack([x, y, np.zeros_like(z)], axis=-1).reshape(-1, 3)
    # Stand the tablet up, its carved face towards -Y (the front view), 60 units tall.
    positions = np.concatenate([top, bottom])
    positions = np.stack([positions[:, 0], -positions[:, 2], positions[:, 1] + 30], axis=1)
    idx = np.arange(nx * ny).reshape(ny, nx)
    faces = []

    def grid(ids, flip):
        a, b, c, d = ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]
        t1, t2 = np.stack([a, b, c], -1), np.stack([a, c, d], -1)
        quads = np.concatenate([t1.reshape(-1, 3), t2.reshape(-1, 3)])
        return quads[:, ::-1] if flip else quads

    faces.append(grid(idx, False))
    faces.append(grid(idx + nx * ny, True))
    off = nx * ny
    for ring in (idx[0, :], idx[:, -1], idx[-1, ::-1], idx[::-1, 0]):
        for i in range(len(ring) - 1):
            a, b = ring[i], ring[i + 1]
            faces.append(np.array([[a, a + off, b + off], [a, b + off, b]]))
    write_ply(path, PlyMesh(positions, np.concatenate(faces)))


def make_suzanne(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    subdivision = obj.modifiers.new("subdivide", "SUBSURF")
    subdivision.levels = subdivision.render_levels = 3
    texture = bpy.data.textures.new("weathering", "CLOUDS")
    texture.noise_scale = 0.04
    texture.noise_depth = 2
    displace = obj.modifiers.new("weathering", "DISPLACE")
    displace.texture = texture
    displace.strength = 0.012
    displace.mid_level = 0.5
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).to_mesh()
    mesh.calc_loop_triangles()
    positions = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", positions)
    triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    write_ply(path, PlyMesh(positions.reshape(-1, 3), triangles.reshape(-1, 3)))


if __name__ == "__main__":
    out = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else "."
    os.makedirs(out, exist_ok=True)
    make_relief(os.path.join(out, "relief.ply"))
    make_suzanne(os.path.join(out, "suzanne.ply"))
