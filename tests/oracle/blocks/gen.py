"""Regenerates the reference blocks and their decoded values in this folder (run by hand; the
output is committed, the tools are not):

    python3 tests/oracle/blocks/gen.py

- BC1-BC7: random blocks (every mode, BC1's three-colour blocks included) in a DX10 DDS that
  Pillow 13.0.0's DDS plugin decodes (pip install pillow==13.0.0) -> bcn.json.
- ETC2 RGB8, ETC2 RGBA8 and EAC R11/RG11: a source image and the blocks etcpak 0.9.15's Python
  wrapper encodes of it (pip install etcpak==0.9.15) -> etc.json (see below why not decoded values).
- ASTC LDR: an image compressed and decompressed by Debian's astcenc 4.2.0 (apt-get install
  astcenc): astc_<w>x<h>_<profile>.astc, with -dl to OpenEXR (linear: FP16 values) and -ds to PNG
  (sRGB: 8-bit codes).
"""
import json, os, random, struct, subprocess, io
from PIL import Image

HERE = os.path.dirname(os.path.abspath(__file__))
rng = random.Random(20261216)


def rand_blocks(n, size):
    return bytes(rng.randrange(256) for _ in range(n * size))


def dds_dx10(dxgi, w, h, data):
    hdr = struct.pack("<4sIIIIIII44x", b"DDS ", 124, 0x1007 | 0x80000, h, w, len(data), 0, 1)
    pf = struct.pack("<II4sIIIII", 32, 4, b"DX10", 0, 0, 0, 0, 0)
    caps = struct.pack("<IIIII", 0x1000, 0, 0, 0, 0)
    dx10 = struct.pack("<IIIII", dxgi, 3, 0, 1, 0)
    return hdr + pf + caps + dx10 + data


def pillow_decode(dxgi, w, h, data):
    im = Image.open(io.BytesIO(dds_dx10(dxgi, w, h, data)))
    im.load()
    return im.mode, im.tobytes()


bcn = {}
W = H = 16  # 16 blocks of 4x4 each
for name, dxgi, size in [("bc1", 71, 8), ("bc2", 74, 16), ("bc3", 77, 16), ("bc4", 80, 8), ("bc5", 83, 16),
                         ("bc6h_uf16", 95, 16), ("bc6h_sf16", 96, 16), ("bc7", 98, 16)]:
    data = rand_blocks((W // 4) * (H // 4), size)
    if name == "bc1":
        # Half the blocks in each colour mode: c0 > c1 (four colours) and c0 <= c1 (three and transparent).
        data = bytearray(data)
        for b in range(len(data) // 8):
            c0, c1 = struct.unpack_from("<HH", data, 8 * b)
            lo, hi = sorted((c0, c1))
            struct.pack_into("<HH", data, 8 * b, *((hi, lo) if b % 2 else (lo, hi)))
        data = bytes(data)
    mode, px = pillow_decode(dxgi, W, H, data)
    bcn[name] = {"width": W, "height": H, "blocks": data.hex(), "mode": mode, "decoded": px.hex()}
with open(os.path.join(HERE, "bcn.json"), "w") as f:
    json.dump({"tool": "Pillow " + Image.__version__ if hasattr(Image, "__version__") else "Pillow", **bcn}, f, indent=0)

# etcpak 0.9.15's decompress_* functions return uninitialized memory (checked: a round trip of an
# 8x8 gradient decodes to pointer-like bytes), and its module crashes alongside Pillow and on exit,
# so no outside ETC2/EAC decoder was available. Its *encoder* is used instead: a smooth 16x16 image
# and the blocks etcpak makes of it, each in a child process that leaves with os._exit. The test
# checks that skyrast's decode of them is close to the source (an encoder's error, not exact values).
etc_src = Image.new("RGBA", (16, 16))
etc_src.putdata([(x * 16, y * 16, (x + y) * 8, 255 - x * 8) for y in range(16) for x in range(16)])
raw = etc_src.tobytes()
etc = {"source": raw.hex(), "width": 16, "height": 16}
for name, fn in [("etc2_rgb", "compress_etc2_rgb"), ("etc2_rgba", "compress_etc2_rgba"),
                 ("eac_r11", "compress_eac_r"), ("eac_rg11", "compress_eac_rg")]:
    code = (f"import etcpak,sys,os; sys.stdout.write(etcpak.{fn}(bytes.fromhex('{raw.hex()}'), 16, 16).hex()); "
            "sys.stdout.flush(); os._exit(0)")
    run = subprocess.run(["python3", "-c", code], capture_output=True, text=True, check=True)
    etc[name] = run.stdout
with open(os.path.join(HERE, "etc.json"), "w") as f:
    json.dump({"tool": "etcpak 0.9.15 (encoder)", **etc}, f, indent=0)

# ASTC: a 24x20 image with smooth and noisy parts and varied alpha.
img = Image.new("RGBA", (24, 20))
img.putdata([(rng.randrange(256) if (x // 6 + y // 5) % 2 else (x * 10) % 256, (y * 12) % 256, (x * y * 3) % 256,
              255 if x < 12 else rng.randrange(256)) for y in range(20) for x in range(24)])
src = os.path.join(HERE, "astc_source.png")
img.save(src)
for fp in ["4x4", "6x5", "8x8", "12x12"]:
    for prof, ext in [("l", "exr"), ("s", "png")]:
        base = os.path.join(HERE, f"astc_{fp}_{prof}")
        subprocess.run(["astcenc", f"-c{prof}", src, base + ".astc", fp, "-medium", "-silent"], check=True)
        subprocess.run(["astcenc", f"-d{prof}", base + ".astc", base + "." + ext, "-silent"], check=True)
