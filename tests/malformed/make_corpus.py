#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/malformed/files/ (standard library only).

Every file is small (a few KiB at most) and deterministic; tests/malformed/manifest.txt says
where each one goes, which app reads it and what its error must say. Run it again after changing
a file here:  python3 tests/malformed/make_corpus.py
truncated.pt (the first 4 KiB of a symfm6d_train checkpoint) is not made here: it was cut from a
real checkpoint once and is committed as it is.
"""
import json
import math
import os
import struct
import zlib

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "files")


def png(width, height, bit_depth, channels, pixel):
    """A PNG of pixel(x, y) -> tuple of `channels` ints."""
    colour_type = {1: 0, 3: 2, 4: 6}[channels]
    rows = bytearray()
    for y in range(height):
        rows.append(0)
        for x in range(width):
            for v in pixel(x, y):
                rows += struct.pack(">H", v) if bit_depth == 16 else bytes([v])

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(rows), 9)) +
            chunk(b"IEND", b""))


# ---- MAT v5 (little-endian), as MATLAB / matio write it ----
def mat_header():
    text = b"MATLAB 5.0 MAT-file, Platform: symfm6d tests, Created by make_corpus.py"
    return text.ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"


def pad8(b):
    return b + b"\0" * (-len(b) % 8)


def mat_double(name, dims, values):
    body = struct.pack("<IIII", 6, 8, 6, 0)  # flags: mxDOUBLE_CLASS
    body += struct.pack("<II", 5, 4 * len(dims)) + pad8(b"".join(struct.pack("<i", d) for d in dims))
    body += struct.pack("<II", 1, len(name)) + pad8(name.encode())
    data = b"".join(struct.pack("<d", v) for v in values)
    body += struct.pack("<II", 9, len(data)) + pad8(data)
    return struct.pack("<II", 14, len(body)) + body


def mat_cell(name, dims):
    body = struct.pack("<IIII", 6, 8, 1, 0)  # flags: mxCELL_CLASS, no elements stored
    body += struct.pack("<II", 5, 4 * len(dims)) + pad8(b"".join(struct.pack("<i", d) for d in dims))
    body += struct.pack("<II", 1, len(name)) + pad8(name.encode())
    return struct.pack("<II", 14, len(body)) + body


def compressed(element):
    data = zlib.compress(element, 9)
    return struct.pack("<II", 15, len(data)) + data


# Two objects (classes 1 and 4) 0.8 m in front of the camera, column-major 3x4x2.
POSES = []
for k in range(2):
    POSES += [1, 0, 0, 0, 1, 0, 0, 0, 1, 0.01 * k, -0.02, 0.8 + 0.1 * k]
YCB_K = [1066.778, 0, 0, 0, 1067.487, 0, 312.9869, 241.3109, 1]  # column-major


def meta(*elements):
    return mat_header() + b"".join(elements)


FACTOR = mat_double("factor_depth", [1, 1], [10000])
CLS = mat_double("cls_indexes", [2, 1], [1, 4])
POSE = mat_double("poses", [3, 4, 2], POSES)
K = mat_double("intrinsic_matrix", [3, 3], YCB_K)


def write(name, data):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def json_text(value):
    return json.dumps(value, indent=1) + "\n"


def main():
    os.makedirs(OUT, exist_ok=True)
    W, H = 160, 120  # the fixture dataset's image size (configs/generate/main.yaml)
    rgb = png(W, H, 8, 3, lambda x, y: (x // 40 * 60, y // 40 * 60, 128))
    depth = png(W, H, 16, 1, lambda x, y: (7000 + x,))

    # ---- images ----
    write("rgb_truncated.png", rgb[: len(rgb) // 2])
    write("rgb_not_a_jpeg.jpg", "This is not a JPEG, only text with a .jpg name.\n")
    write("rgb_jpeg_header_only.jpg", b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00")
    write("rgb_16bit.png", png(W, H, 16, 3, lambda x, y: (x // 40 * 9000, 20000, 0)))
    write("empty.png", b"")
    write("depth_8bit.png", png(W, H, 8, 1, lambda x, y: (x % 200 + 50,)))
    write("depth_rgb16.png", png(W, H, 16, 3, lambda x, y: (7000, 7000, 7000)))
    write("depth_wrong_size.png", png(W // 2, H // 2, 16, 1, lambda x, y: (7000,)))
    write("depth_all_zero.png", png(W, H, 16, 1, lambda x, y: (0,)))
    write("depth_truncated.png", depth[: len(depth) - 20])
    write("mask_wrong_size.png", png(W // 2, H, 8, 1, lambda x, y: (255 if x < 10 else 0,)))
    # A view of another size than view 0 (colour and depth agree with each other).
    write("view_small_rgb.png", png(W // 2, H // 2, 8, 3, lambda x, y: (100, 100, 100)))
    write("view_small_depth.png", png(W // 2, H // 2, 16, 1, lambda x, y: (7000,)))
    write("camera_inf_depth_scale.json",
          '{"fx": 266.7, "fy": 266.9, "cx": 78.2, "cy": 60.3, "depth_scale": 1e999}\n')
    write("camera_missing_fx.json", json_text({"fy": 266.9, "cx": 78.2, "cy": 60.3}))
    write("cam_poses_two.json", json_text([
        {"cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_w2c": [0, 0, 0]},
        {"cam_R_w2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_w2c": [50, 0, 0]}]))

    # ---- YCB-Video meta.mat ----
    write("meta_missing_poses.mat", meta(FACTOR, CLS))
    write("meta_poses_3x3.mat", meta(FACTOR, mat_double("cls_indexes", [1, 1], [1]),
                                     mat_double("poses", [3, 3], [1, 0, 0, 0, 1, 0, 0, 0, 1])))
    write("meta_cls_count.mat", meta(FACTOR, mat_double("cls_indexes", [3, 1], [1, 4, 7]), POSE))
    write("meta_nan_factor_depth.mat", meta(mat_double("factor_depth", [1, 1], [math.nan]), CLS, POSE))
    write("meta_truncated.mat", meta(FACTOR, CLS, POSE)[:-40])
    write("meta_compressed_huge_cell.mat",
          meta(compressed(FACTOR), compressed(mat_cell("poses", [1 << 20, 1 << 20]))))

    # ---- BOP JSON ----
    R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    write("scene_gt_missing_t.json", json_text({"0": [{"cam_R_m2c": R, "obj_id": 2}]}))
    write("scene_gt_wrong_type.json",
          json_text({"0": [{"cam_R_m2c": "identity", "cam_t_m2c": [0, 0, 800], "obj_id": 2}]}))
    write("scene_gt_not_orthonormal.json",
          json_text({"0": [{"cam_R_m2c": [1, 0.5, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 800],
                            "obj_id": 2}]}))
    write("scene_gt_truncated.json", '{"0": [{"cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m')
    write("scene_camera_missing_K.json", json_text({"0": {"depth_scale": 0.1}}))
    write("scene_camera_negative_depth_scale.json",
          json_text({"0": {"cam_K": [266.7, 0, 78.2, 0, 266.9, 60.3, 0, 0, 1], "depth_scale": -0.1}}))
    write("models_info_wrong_type.json",
          json_text({"2": {"diameter": "large"}, "13": {"diameter": 162.0}}))

    # ---- meshes (models/obj_000002.ply, read by every app that loads the object models) ----
    write("mesh_empty.ply", b"")
    ply_header = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                  "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n")
    write("mesh_truncated.ply", ply_header + "0 0 0\n100 0 0\n0 10")
    write("mesh_missing_texture.ply",
          "ply\nformat ascii 1.0\ncomment TextureFile no_such_texture.png\nelement vertex 3\n"
          "property float x\nproperty float y\nproperty float z\nproperty float texture_u\n"
          "property float texture_v\nelement face 1\nproperty list uchar int vertex_indices\n"
          "end_header\n0 0 0 0 0\n100 0 0 1 0\n0 100 0 0 1\n3 0 1 2\n")
    write("mesh_empty.obj", b"")
    write("mesh_truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2")
    write("mesh_missing_texture.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
          "vt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\nf 1/1 2/2 3/3\n")

    # ---- YAML configs ----
    write("train_unknown_key.yaml", "train:\n  epochs: 2\n  learning_rate: 0.01\n")
    write("train_wrong_type.yaml", "train:\n  epochs: three\n")
    write("train_out_of_range.yaml", "train:\n  batch_size: 0\n")
    write("train_not_yaml.yaml", "train: [epochs: 2\n")
    write("train_model_missing.yaml", "model: no_such_model.yaml\n")
    write("generate_unknown_key.yaml", "width: 160\nheigth: 120\n")
    write("generate_wrong_type.yaml", "width: wide\n")
    write("generate_out_of_range.yaml", "width: -160\n")

    # ---- checkpoints ----
    write("not_a_checkpoint.pt", "this is a text file, not a checkpoint\n")


if __name__ == "__main__":
    main()
