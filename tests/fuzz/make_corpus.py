#!/usr/bin/env python3
"""Writes the seed corpus of every fuzzer into tests/fuzz/corpus/<target>/: tiny meshes of each
format written here byte by byte (a tetrahedron, in ascii and binary, both byte orders), job
parameters, multipart bodies and device-ID replies. The Draco seed is encoded by Debian's
draco_encoder (package `draco`) from the ascii PLY seed, when that tool is installed. Run it
again after changing a seed. The regress_* files beside these are inputs the fuzzers found
(each fixed, with a unit test); this script leaves them alone."""

import os
import shutil
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")

# A tetrahedron: 4 vertices, 4 outward faces.
V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
RGB = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (128, 128, 128)]


def put(target, name, data):
    folder = os.path.join(ROOT, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as out:
        out.write(data)


def ply_header(fmt, colours=False, faces="face", extra=""):
    lines = ["ply", "format %s 1.0" % fmt, "comment seed", "element vertex 4",
             "property float x", "property float y", "property float z"]
    if colours:
        lines += ["property uchar red", "property uchar green", "property uchar blue"]
    lines += extra.splitlines()
    if faces == "face":
        lines += ["element face 4", "property list uchar int vertex_indices"]
    else:
        lines += ["element tristrips 1", "property list int int vertex_indices"]
    lines += ["end_header"]
    return "\n".join(lines) + "\n"


def ply_binary(order, colours=False):
    body = b""
    for i, v in enumerate(V):
        body += struct.pack(order + "3f", *v)
        if colours:
            body += struct.pack("3B", *RGB[i])
    for f in F:
        body += struct.pack(order + "B3i", 3, *f)
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    return ply_header(fmt, colours).encode() + body


def write_ply():
    ascii_body = "".join("%g %g %g\n" % v for v in V) + "".join("3 %d %d %d\n" % f for f in F)
    put("ply", "tetra_ascii.ply", ply_header("ascii") + ascii_body)
    coloured = "".join("%g %g %g %d %d %d\n" % (V[i] + RGB[i]) for i in range(4))
    coloured += "".join("3 %d %d %d\n" % f for f in F)
    put("ply", "tetra_ascii_colour.ply", ply_header("ascii", colours=True) + coloured)
    strips = "".join("%g %g %g\n" % v for v in V) + "7 0 1 2 3 -1 0 2\n"
    put("ply", "tetra_tristrips.ply", ply_header("ascii", faces="tristrips") + strips)
    put("ply", "tetra_binary_le.ply", ply_binary("<"))
    put("ply", "tetra_binary_be.ply", ply_binary(">"))
    put("ply", "tetra_binary_le_colour.ply", ply_binary("<", colours=True))
    quad = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
            "property double z\nproperty float confidence\nelement face 1\n"
            "property list uchar uint vertex_index\nelement material 1\nproperty uchar kind\n"
            "end_header\n0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n7\n")
    put("ply", "quad_extra_element.ply", quad)
    # A header that declares 2^31 vertices over a few bytes: refused before any allocation.
    put("ply", "huge_count.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
        "property float x\nproperty float y\nproperty float z\nend_header\n" + "\0" * 12)


def write_obj():
    obj = "# seed\no tetra\n" + "".join("v %g %g %g\n" % v for v in V)
    obj += "vt 0 0\nvn 0 0 1\n"
    obj += "f 1/1/1 3/1/1 2/1/1\nf 1//1 2//1 4//1\nf -4 -1 -2\nf 2 3 4\n"
    put("obj", "tetra.obj", obj)
    coloured = "".join("v %g %g %g %d %d %d\n" % (V[i] + RGB[i]) for i in range(4))
    coloured += "usemtl a\ns 1\nf 1 3 2 4\nf 1 2 4\n"
    put("obj", "tetra_colour_quad.obj", coloured)


def write_off():
    off = "OFF\n# seed\n4 4 6\n" + "".join("%g %g %g\n" % v for v in V)
    off += "".join("3 %d %d %d\n" % f for f in F)
    put("off", "tetra.off", off)
    coff = "COFF 4 2 0\n" + "".join("%g %g %g %d %d %d 255\n" % (V[i] + RGB[i]) for i in range(4))
    coff += "4 0 1 2 3 255 0 0\n3 0 1 3\n"
    put("off", "tetra_colour.coff.off", coff)
    put("off", "nstoff.off", "STNOFF\n3 1 0\n0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n"
        "0 1 0 0 0 1 0 1\n3 0 1 2\n")


def stl_ascii():
    text = "solid tetra\n"
    for f in F:
        text += "  facet normal 0 0 0\n    outer loop\n"
        text += "".join("      vertex %g %g %g\n" % V[i] for i in f)
        text += "    endloop\n  endfacet\n"
    return text + "endsolid tetra\n"


def write_stl():
    put("stl", "tetra_ascii.stl", stl_ascii())
    binary = b"solid binary header that is not ascii".ljust(80, b"\0")
    binary += struct.pack("<I", len(F))
    for f in F:
        binary += struct.pack("<3f", 0, 0, 0)
        for i in f:
            binary += struct.pack("<3f", *V[i])
        binary += struct.pack("<H", 0)
    put("stl", "tetra_binary.stl", binary)


def write_drc():
    # Bitstream 2.2 mesh headers with metadata that lies (tests/engine/io/draco_reader_test).
    header = b"DRACO\x02\x02\x01\x01\x00\x80\x00"
    put("drc", "regress_metadata_huge_entry.drc", header + b"\x01\x01k\xff\xff\xff\xff\x0f")
    put("drc", "regress_metadata_nested.drc", header + b"\x00\x01\x01s" * 100)
    encoder = shutil.which("draco_encoder")
    if not encoder:
        print("make_corpus: draco_encoder not found (Debian package 'draco'); drc seed kept as is")
        return
    folder = os.path.join(ROOT, "drc")
    os.makedirs(folder, exist_ok=True)
    # draco_encoder tells the input format by its extension.
    source = os.path.join(tempfile.mkdtemp(), "tetra.ply")
    with open(source, "w") as out:
        out.write(ply_header("ascii", colours=True))
        out.write("".join("%g %g %g %d %d %d\n" % (V[i] + RGB[i]) for i in range(4)))
        out.write("".join("3 %d %d %d\n" % f for f in F))
    try:
        for name, options in [("tetra.drc", []), ("tetra_sequential.drc", ["-cl", "0"]),
                              ("tetra_edgebreaker.drc", ["-cl", "10", "-qp", "11"])]:
            subprocess.run([encoder, "-i", source, "-o", os.path.join(folder, name)] + options,
                           check=True, stdout=subprocess.DEVNULL)
    finally:
        shutil.rmtree(os.path.dirname(source))


def write_params():
    put("params", "defaults.json", "{}")
    put("params", "full.json",
        '{"height_mm": 80, "orient": "min-height", "rays": 64, '
        '"lighting": {"model": "directional", "direction": [0, 0.5, 1], "spread_deg": 20}, '
        '"scattering": {"model": "laplacian", "radius_mm": 0.4, "iterations": 12}, '
        '"strength": 1.5, "base_color": [0.8, 0.7, 0.6], "layer_mm": 0.089, "seed": 7}')
    put("params", "scale_scan.json", '{"scale": 25.4, "base_color": "scan", "fit": false}')
    put("params", "fit.json", '{"fit": true, "lighting": {"model": "top"}}')
    put("params", "bad_key.json", '{"lighting": {"spred_deg": 10}}')
    put("params", "bad_range.json", '{"rays": 65537, "height_mm": null}')
    put("params", "nested.json", '{"a": [[[[[[[[{"b": [1, 2.5e300, -0, "\\u00e9"]}]]]]]]]]}')


def multipart(boundary, body, header_limit=255, max_parts=15, chunking=7):
    assert 1 <= len(boundary) <= 70
    control = bytes([(len(boundary) - 1) % 70, header_limit, max_parts, chunking])
    return control + boundary.encode() + body.encode()


def write_multipart():
    b = "XyZ123"
    params_and_file = (
        "--" + b + "\r\nContent-Disposition: form-data; name=\"params\"\r\n\r\n"
        "{\"height_mm\": 50}\r\n--" + b + "\r\n"
        "Content-Disposition: form-data; name=\"file\"; filename=\"a b.ply\"\r\n"
        "Content-Type: application/octet-stream\r\n\r\n"
        "ply\nformat ascii 1.0\n\r\n--" + b + "--\r\nepilogue")
    put("multipart", "two_parts", multipart(b, params_and_file))
    put("multipart", "preamble_padding",
        multipart("b", "preamble\r\n--b  \t\r\ncontent-disposition: FORM-DATA; name=x; "
                       "filename=\"q\\\"uote\"\r\n\r\n--b-data\r\n--b--"))
    put("multipart", "empty_headers", multipart("=_", "--=_\r\n\r\nno name\r\n--=_--"))
    put("multipart", "unterminated",
        multipart("abc", "--abc\r\nContent-Disposition: form-data; name=\"f\"\r\n\r\nbytes"))
    put("multipart", "small_header_limit",
        multipart("k", "--k\r\nContent-Disposition: form-data; name=\"n\"\r\n\r\n1\r\n--k--",
                  header_limit=0, max_parts=0, chunking=1))
    # Regressions: verdicts that depended on the chunking (tests/server/multipart_chunking_test).
    header = "Content-Disposition: form-data; name=\"f\"".ljust(80)  # = the limit, 16 + 64 * 1
    put("multipart", "headers_at_limit",
        multipart("b", "--b\r\n" + header + "\r\n\r\nx\r\n--b--", header_limit=1, chunking=3))
    put("multipart", "padding_300",
        multipart("b", "--b" + " " * 300 + "\r\n" + header + "\r\n\r\nx\r\n--b--", chunking=5))


def device_reply(text, little=False):
    length = len(text) + 2
    prefix = struct.pack("<H" if little else ">H", length)
    return prefix + text.encode()


def write_wrl():
    points = "".join("%g %g %g,\n" % v for v in V)
    colours = "".join("%g %g %g,\n" % tuple(c / 255 for c in RGB[i]) for i in range(4))
    faces = "".join("%d, %d, %d, -1,\n" % f for f in F)
    put("wrl", "tetra_writer.wrl", "#VRML V2.0 utf8\nShape {\n  appearance Appearance { material "
        "Material { } }\n  geometry IndexedFaceSet {\n    solid TRUE\n    colorPerVertex TRUE\n"
        "    coord Coordinate { point [\n" + points + "] }\n    color Color { color [\n" + colours +
        "] }\n    coordIndex [\n" + faces + "]\n  }\n}\n")
    put("wrl", "transform_use.wrl", "#VRML V2.0 utf8\n# nested\nDEF T Transform { translation 1 2 3 "
        "rotation 0 0 1 1.5708 scale 2 2 2 center 0.5 0 0 children [\n  DEF S Shape { appearance "
        "Appearance { material Material { diffuseColor 1 0 0 } }\n  geometry IndexedFaceSet { ccw "
        "FALSE coord DEF C Coordinate { point [" + points + "] } coordIndex [0 1 2 3 -1 0 2 1]\n"
        "  color Color { color [1 0 0, 0 1 0] } colorPerVertex FALSE colorIndex [1 0] } } ] }\n"
        "Group { children [ USE S Shape { geometry IndexedFaceSet { coord USE C coordIndex [0 1 3] "
        "color Color { color [0 0 1 1 1 0] } colorIndex [0 1 0] } } ] }\nROUTE a.b TO c.d\n"
        "Viewpoint { description \"a { b\" }\n")


def write_device_id():
    put("device_id", "z450", device_reply("MFG:Z Corporation;MDL:ZPrinter 450;CMD:ZPL;SN:Z450-0001;"))
    put("device_id", "long_keys_little_endian",
        device_reply("MANUFACTURER:Z Corp;MODEL: ZPrinter 450 ;COMMAND SET:ZPL,PJL;"
                     "SERIAL NUMBER:1;CLASS:PRINTER;DESCRIPTION:a:b:c", little=True))
    put("device_id", "odd_pairs", device_reply(";;:novalue;nokey;mfg:first;MFG:second;\0 \t"))


def main():
    write_ply()
    write_obj()
    write_off()
    write_stl()
    write_drc()
    write_wrl()
    write_params()
    write_multipart()
    write_device_id()
    return 0


if __name__ == "__main__":
    sys.exit(main())
