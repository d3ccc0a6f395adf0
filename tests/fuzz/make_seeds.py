#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz harnesses (tests/fuzz/corpus/READER/seed-*).

usage: tests/fuzz/make_seeds.py MESHREEL_CLI [CORPUS_DIR]

Seeds are small valid files of every layout a reader takes, so the fuzzer starts from deep inside each
parser instead of from its first error. Text layouts are written here; binary layouts (binary PLY, GLB,
.3ba v1 and legacy, PC2) by MeshReel's own writers through the CLI, so they follow the code. Everything is
synthetic (a small grid face), plus the repository's own bundled .vsensor. Deterministic: the same files
every run, so regenerating shows no change unless a writer changed.
"""
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

SEP = b"\n@@meshreel-fuzz-part@@\n"  # fuzz_support.h kPartSeparator


def grid_obj(n=4, bend=0.0, mtl=True, normals=True):
    lines = ["# a 4x4 grid, MeshReel fuzz seed"]
    if mtl:
        lines += ["mtllib in.mtl"]
    for j in range(n):
        for i in range(n):
            x, y = i * 10.0, j * 10.0
            z = bend * math.sin(x / 10.0)
            lines.append(f"v {x:.3f} {y:.3f} {z:.3f}")
    for j in range(n):
        for i in range(n):
            lines.append(f"vt {i / (n - 1):.4f} {j / (n - 1):.4f}")
    if normals:
        lines.append("vn 0 0 1")
    if mtl:
        lines.append("usemtl skin")
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i + 1
            b, c, d = a + 1, a + n + 1, a + n
            if normals:
                lines.append(f"f {a}/{a}/1 {b}/{b}/1 {c}/{c}/1 {d}/{d}/1")
            else:
                lines.append(f"f {a}/{a} {b}/{b} {c}/{c}")
    return ("\n".join(lines) + "\n").encode()


def png16(width, height, value_of):
    rows = b"".join(b"\0" + b"".join(struct.pack(">H", value_of(x, y)) for x in range(width)) for y in range(height))
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def png_rgb(width, height):
    rows = b"".join(b"\0" + b"".join(bytes(((x * 40) % 256, (y * 50) % 256, 128)) for x in range(width)) for y in range(height))
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def tiff16(width, height, value_of):
    pixels = b"".join(struct.pack("<H", value_of(x, y)) for y in range(height) for x in range(width))
    entries = [(256, 3, 1, width), (257, 3, 1, height), (258, 3, 1, 16), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 8), (277, 3, 1, 1), (278, 3, 1, height), (279, 4, 1, len(pixels))]
    ifd_at = 8 + len(pixels)
    ifd = struct.pack("<H", len(entries))
    for tag, kind, count, value in entries:
        ifd += struct.pack("<HHII", tag, kind, count, value) if kind == 4 else struct.pack("<HHIHH", tag, kind, count, value, 0)
    return b"II*\0" + struct.pack("<I", ifd_at) + pixels + ifd + struct.pack("<I", 0)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    cli = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    corpus = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "corpus")
    repo = os.path.dirname(os.path.dirname(here))
    seeds = {}

    def add(reader, name, data):
        seeds.setdefault(reader, []).append((name, data))

    mtl = b"newmtl skin\nKa 0 0 0\nKd 0.8 0.6 0.5\nKs 0.1 0.1 0.1\nNs 10\nd 1\nillum 2\nmap_Kd tex.png\n"
    add("obj", "seed-grid-quads-mtl.obj", grid_obj() + SEP + mtl)
    add("obj", "seed-grid-triangles.obj", grid_obj(mtl=False, normals=False))
    add("obj", "seed-negative-indices.obj", b"# meshreel frame: depth camera (x right, y down, z away from the sensor)\n"
        b"v 0 0 500\nv 10 0 500\nv 0 10 510\nv 10 10 505\nf -4 -3 -2\nf -3 -1 -2\ng part\no obj\ns 1\n")
    with open(os.path.join(repo, "tests/data/obj/textured_quad.obj"), "rb") as f:
        quad = f.read().replace(b"textured_quad.mtl", b"in.mtl")
    with open(os.path.join(repo, "tests/data/obj/textured_quad.mtl"), "rb") as f:
        add("obj", "seed-textured-quad.obj", quad + SEP + f.read())

    add("point_file", "seed-xyz", b"\x00" + b"".join(f"{i} {i * 2} {500 + i}\n".encode() for i in range(8)))
    add("point_file", "seed-csv", b"\x01" + b"x,y,z\n" + b"".join(f"{i},{i * 2},{500 + i}\n".encode() for i in range(8)))
    add("point_file", "seed-pts", b"\x02" + b"8\n" + b"".join(f"{i} {i} {i} 0 255 128 64\n".encode() for i in range(8)))
    add("point_file", "seed-xyzc", b"\x03" + b"".join(f"{i} {i} {i} 200 100 50\n".encode() for i in range(8)))
    add("point_file", "seed-bin", b"\x04" + b"".join(struct.pack("<fff", i, 2 * i, 500 + i) for i in range(8)))

    def value(x, y):
        return 0 if (x + y) % 7 == 0 else 800 + 3 * x + 5 * y
    add("depth_image", "seed-8x6.png", png16(8, 6, value))
    add("depth_image", "seed-8x6.tiff", tiff16(8, 6, value))

    # RGB-D folders (fuzz_rgbd_folder.cpp): layout byte, then that layout's files.
    depth, color = png16(8, 6, value), png_rgb(8, 6)
    take_json = b'{"width": 8, "height": 6, "fx": 10, "fy": 10, "cx": 3.5, "cy": 2.5, "depth_units_per_metre": 1000, "fps": 30}'
    add("rgbd_folder", "seed-take-folder", b"\x00" + take_json + SEP + depth + SEP + color)
    add("rgbd_folder", "seed-tum", b"\x01" + b"# depth\n1.0 depth/1.png\n" + SEP + b"# rgb\n1.01 rgb/1.png\n" + SEP + depth + SEP + color)
    redwood_json = b'{"width": 8, "height": 6, "intrinsic_matrix": [10, 0, 0, 0, 10, 0, 3.5, 2.5, 1]}'
    add("rgbd_folder", "seed-redwood", b"\x02" + redwood_json + SEP + depth + SEP + color)
    xml = (b"<rgb><focal_length_x>10</focal_length_x></rgb>\n<depth><focal_length_x>10</focal_length_x><focal_length_y>10"
           b"</focal_length_y><principal_point_x>3.5</principal_point_x><principal_point_y>2.5</principal_point_y>"
           b"<z_multiplication_factor>0.001</z_multiplication_factor></depth>\n")
    add("rgbd_folder", "seed-pcl-grabber", b"\x03" + xml + SEP + tiff16(8, 6, value) + SEP + color)

    with open(os.path.join(repo, "data/ict-face/ict_face_sensor.vsensor"), "rb") as f:
        add("vsensor", "seed-bundled.vsensor", f.read())
    add("vsensor", "seed-minimal.vsensor", b"mesh = face.obj\nintrinsics = 320 240 262.5 262.5 159.5 119.5\nframes = 3\n")

    add("text", "seed-intrinsics", b"\x00" + b"525,525,319.5,239.5")
    add("text", "seed-source-oni", b"\x01" + b"oni:take.oni")
    add("text", "seed-source-images", b"\x01" + b"images:frames/")
    add("text", "seed-transform", b"\x02" + b"# rigid\n1 0 0 10\n0 1 0 -5\n0 0 1 2.5\n0 0 0 1\n")
    add("text", "seed-landmarks", b"\x03" + b"# source target\n0 0 0 1 1 1\n10 0 0 11 1 1\n0 10 0 1 11 1\n")

    cams = b"# Camera list\n1 PINHOLE 640 480 500 500 320 240\n2 OPENCV 640 480 500 501 320 240 0.01 0 0 0\n"
    images = b"# Image list\n"
    for k in range(6):
        a = 2 * math.pi * k / 6
        qw, qy = math.cos(a / 2), math.sin(a / 2)
        images += f"{k + 1} {qw:.6f} 0 {qy:.6f} 0 0 0 4 {1 + k % 2} photo_{k:02d}.jpg\n".encode()
        images += b"100 120 1 200 220 -1\n"
    points = b"# 3D points\n1 0.1 0.2 0.3 200 180 170 0.5 1 0 2 0\n2 0 0 0 10 10 10 0.2 3 1\n"
    add("photo_set", "seed-colmap", b"\x00" + cams + SEP + images + SEP + points)
    views, poses = [], []
    for k in range(6):
        a = 2 * math.pi * k / 6
        c, s = math.cos(a), math.sin(a)
        views.append('{"viewId":"%d","poseId":"%d","intrinsicId":"7","path":"/shoot/p%02d.jpg","width":"640",'
                     '"height":"480","metadata":{"Exif:ISOSpeedRatings":"100","Exif:FNumber":"8","Exif:ExposureTime":"0.01"}}' % (k, k, k))
        poses.append('{"poseId":"%d","pose":{"transform":{"rotation":["%f","0","%f","0","1","0","%f","0","%f"],'
                     '"center":["%f","0","%f"]}}}' % (k, c, -s, s, c, 4 * s, -4 * c))
    sfm = ('{"version":["1","2","0"],"views":[%s],"intrinsics":[{"intrinsicId":"7","width":"640","height":"480",'
           '"sensorWidth":"36","sensorHeight":"24","type":"radial3","pxFocalLength":"888","focalLength":"50",'
           '"principalPoint":["320","240"]}],"poses":[%s],"structure":[{"landmarkId":"0","X":["0","0.1","0"]}]}'
           % (",".join(views), ",".join(poses)))
    add("photo_set", "seed-meshroom", b"\x01" + sfm.encode())

    names = ["EyeBlinkLeft", "JawOpen", "MouthSmileLeft", "HeadYaw", "HeadPitch", "HeadRoll"]
    rows = ["frame,subframe," + ",".join(names)]
    for k in range(5):
        rows.append(f"{1000 + k},0.0," + ",".join(f"{0.1 * ((k + i) % 4):.3f}" for i in range(len(names))))
    add("arkit_csv", "seed-live-link.csv", ("\n".join(rows) + "\n").encode())

    # Binary layouts from MeshReel's writers.
    with tempfile.TemporaryDirectory() as tmp:
        def run(*args):
            subprocess.run([cli, *args], check=True, stdout=subprocess.DEVNULL)
        frames = os.path.join(tmp, "frames")
        os.makedirs(frames)
        for k in range(4):
            with open(os.path.join(frames, f"f{k}.obj"), "wb") as f:
                f.write(grid_obj(bend=0.8 * k, mtl=False, normals=False))
        src = os.path.join(frames, "f0.obj")
        for name, extra in (("bin.ply", []), ("ascii.ply", ["--ascii"])):
            run("convert", src, os.path.join(tmp, name), "--units", "mm", *extra)
            with open(os.path.join(tmp, name), "rb") as f:
                add("ply", "seed-" + name, f.read())
        for fmt in ("v1", "legacy"):
            out = os.path.join(tmp, fmt + ".3ba")
            run("compress", "--in", frames, "--out", out, "--format", fmt, "--components", "2", "--units", "mm")
            with open(out, "rb") as f:
                add("3ba", "seed-" + fmt + ".3ba", f.read())
        run("decompress", os.path.join(tmp, "v1.3ba"), "--out-dir", os.path.join(tmp, "pc2"), "--format", "pc2")
        with open(os.path.join(tmp, "pc2", "animation.pc2"), "rb") as f:
            add("pc2", "seed-animation.pc2", f.read())
        run("export", os.path.join(tmp, "v1.3ba"), "--out", os.path.join(tmp, "anim.glb"), "--no-texture")
        with open(os.path.join(tmp, "anim.glb"), "rb") as f:
            add("gltf", "seed-morph-animation.glb", f.read())
    tri = struct.pack("<9f", 0, 0, 0, 10, 0, 0, 0, 10, 0)
    import base64
    gltf = ('{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],'
            '"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"buffers":[{"byteLength":36,'
            '"uri":"data:application/octet-stream;base64,%s"}],"bufferViews":[{"buffer":0,"byteLength":36}],'
            '"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[10,10,0]}]}'
            % base64.b64encode(tri).decode())
    add("gltf", "seed-triangle.gltf", gltf.encode())

    for reader, files in sorted(seeds.items()):
        d = os.path.join(corpus, reader)
        os.makedirs(d, exist_ok=True)
        for name, data in files:
            with open(os.path.join(d, name), "wb") as f:
                f.write(data)
        print(f"{reader:12s} {len(files)} seeds")


if __name__ == "__main__":
    main()
