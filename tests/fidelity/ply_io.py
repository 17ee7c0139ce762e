"""Binary little-endian PLY in and out with numpy, for the print simulator.

Reads what the engine writes (float x y z, optional uchar red green blue, optional float
fields, a uchar-count int face list) and writes the same layout. Kept free of Blender so the
same code runs inside Blender's Python and in plain python3.
"""

import numpy as np

_TYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "<i2",
          "ushort": "<u2", "int": "<i4", "uint": "<u4", "int32": "<i4", "uint32": "<u4",
          "float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8"}


class PlyMesh:
    """positions (n, 3) float64 in the file's units, faces (m, 3) int64, colors (n, 3) float
    in [0, 1] or None, fields: name -> (n,) float32."""

    def __init__(self, positions, faces, colors=None, fields=None):
        self.positions = np.asarray(positions, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.colors = None if colors is None else np.asarray(colors, dtype=np.float64)
        self.fields = dict(fields or {})


def read_ply(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise ValueError(f"{path}: not a PLY file (no 'ply' magic or no end_header)")
    header = data[:end].decode("ascii").splitlines()
    body = memoryview(data)[end + len(b"end_header\n"):]
    elements, current = [], None
    for line_no, line in enumerate(header, 1):
        words = line.split()
        if not words:
            continue
        if words[0] == "format" and words[1] != "binary_little_endian":
            raise ValueError(f"{path}: line {line_no}: only binary_little_endian is read here")
        if words[0] == "element":
            current = {"name": words[1], "count": int(words[2]), "props": []}
            elements.append(current)
        elif words[0] == "property":
            if words[1] == "list":
                current["props"].append((words[4], "list", _TYPES[words[2]], _TYPES[words[3]]))
            else:
                current["props"].append((words[2], _TYPES[words[1]]))
    offset, vertex, faces = 0, None, None
    for element in elements:
        props = element["props"]
        if any(len(p) == 4 for p in props):
            if len(props) != 1 or element["name"] != "face":
                raise ValueError(f"{path}: only a face element with one list is read here")
            _, _, count_type, index_type = props[0]
            count_size = np.dtype(count_type).itemsize
            first = int(np.frombuffer(body, count_type, 1, offset)[0])
            if first == 3:
                record = np.dtype([("n", count_type), ("v", index_type, 3)])
                rows = np.frombuffer(body, record, element["count"], offset)
                if np.any(rows["n"] != 3):
                    raise ValueError(f"{path}: non-triangle faces are not read here")
                faces = rows["v"].astype(np.int64)
                offset += rows.nbytes
            else:
                raise ValueError(f"{path}: byte {offset + count_size}: face of {first} vertices")
        else:
            record = np.dtype([(name, t) for name, t in props])
            rows = np.frombuffer(body, record, element["count"], offset)
            offset += rows.nbytes
            if element["name"] == "vertex":
                vertex = rows
    if vertex is None or faces is None:
        raise ValueError(f"{path}: needs a vertex and a face element")
    names = vertex.dtype.names
    positions = np.stack([vertex["x"], vertex["y"], vertex["z"]], axis=1)
    colors = None
    if "red" in names:
        colors = np.stack([vertex["red"], vertex["green"], vertex["blue"]], axis=1) / 255.0
    fields = {n: np.array(vertex[n], dtype=np.float32) for n in names
              if n not in ("x", "y", "z", "red", "green", "blue", "alpha")}
    return PlyMesh(positions, faces, colors, fields)


def write_ply(path, mesh):
    n = len(mesh.positions)
    props = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if mesh.colors is not None:
        props += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    props += [(name, "<f4") for name in mesh.fields]
    vertex = np.zeros(n, dtype=np.dtype(props))
    for axis, name in enumerate("xyz"):
        vertex[name] = mesh.positions[:, axis]
    if mesh.colors is not None:
        quantised = np.clip(np.rint(mesh.colors * 255.0), 0, 255).astype(np.uint8)
        for axis, name in enumerate(("red", "green", "blue")):
            vertex[name] = quantised[:, axis]
    for name, values in mesh.fields.items():
        vertex[name] = values
    face = np.zeros(len(mesh.faces), dtype=np.dtype([("n", "u1"), ("v", "<i4", 3)]))
    face["n"] = 3
    face["v"] = mesh.faces
    type_names = {"<f4": "float", "u1": "uchar"}
    lines = ["ply", "format binary_little_endian 1.0", f"element vertex {n}"]
    lines += [f"property {type_names[t]} {name}" for name, t in props]
    lines += [f"element face {len(mesh.faces)}", "property list uchar int vertex_indices",
              "end_header"]
    with open(path, "wb") as f:
        f.write(("\n".join(lines) + "\n").encode("ascii"))
        f.write(vertex.tobytes())
        f.write(face.tobytes())
