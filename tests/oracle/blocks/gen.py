"""Regenerates the reference blocks and their decoded values in this folder (run by hand; the
output is committed, the tools are not):

    python3 tests/oracle/blocks/gen.py

- BC1-BC7: random blocks (every mode, BC1's three-colour blocks included) in a DX10 DDS that
  Pillow 13.0.0's DDS plugin decodes (pip install pillow==13.0.0) -> bcn.json.
- ETC2 RGB8, ETC2 RGBA8 and EAC R11/RG11: a source image and the blocks etcpak 0.9.15's Python
  wrapper encodes of it (pip install etcpak==0.9.15) -> etc.json (see below why not decoded values).
- ASTC LDR: an image compressed and decompressed by Debian's astcenc 4.2.0 (apt-get install
  astcenc): astc_<w>x<h>_<profile>.astc, with -dl to OpenEXR (linear: FP16 values) and -ds to PNG
  (sRGB: 8-bit codes); and random blocks of five footprints that astcenc decodes, in both profiles:
  astc_random_<w>x<h>.astc, _l.exr, _s.png (see below).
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

# ASTC over random blocks, which reach what an encoder's choices do not: every block mode, partition
# count and endpoint-mode mix, HDR endpoint modes (the error colour in the LDR profile, on their own
# partitions), unallocated colour bits that are not zero, and illegal encodings. Per footprint,
# random blocks that astcenc 4.2.0 decodes to something other than the error colour in at least one
# texel (VALID of them) and ILLEGAL that it decodes to the error colour whole, then constant-colour
# void-extent blocks: LDR ones with all-ones extents (the only ones every LDR decoder must agree on:
# §23.25 lets an LDR decoder leave extents unchecked) and HDR ones, the error colour in the LDR
# profile. astcenc's -dl EXR and -ds PNG of them are the references.
rng2 = random.Random(20261225)
VALID, ILLEGAL, VOID_LDR, VOID_HDR = 128, 16, 8, 4


def astc_header(bw, bh, nx, ny):
    return bytes([0x13, 0xAB, 0xA1, 0x5C, bw, bh, 1]) + (nx * bw).to_bytes(3, "little") + \
        (ny * bh).to_bytes(3, "little") + (1).to_bytes(3, "little")


def void_extent(hdr, rgba, reserved=3):
    low = 0x1FC | (hdr << 9) | (reserved << 10) | (0x1FFF << 12) | (0x1FFF << 25) | (0x1FFF << 38) | (0x1FFF << 51)
    return low.to_bytes(8, "little") + b"".join(c.to_bytes(2, "little") for c in rgba)


for bw, bh in [(4, 4), (5, 4), (6, 6), (8, 5), (12, 12)]:
    fp = f"{bw}x{bh}"
    probe = os.path.join(HERE, f"probe_{fp}")
    # Random void-extent blocks are left out: their extents are random, and an LDR decoder may or
    # may not check them.
    cands = []
    while len(cands) < 4096:
        b = bytes(rng2.randrange(256) for _ in range(16))
        if (b[0] | (b[1] & 1) << 8) != 0x1FC:
            cands.append(b)
    with open(probe + ".astc", "wb") as f:
        f.write(astc_header(bw, bh, 64, 64) + b"".join(cands))
    subprocess.run(["astcenc", "-dl", probe + ".astc", probe + ".png", "-silent"], check=True)
    px = Image.open(probe + ".png").convert("RGBA").load()
    valid, illegal = [], []
    for k, b in enumerate(cands):
        bx, by = k % 64, k // 64
        texels = [px[bx * bw + i, by * bh + j] for j in range(bh) for i in range(bw)]
        # The error colour in astcenc's PNG: (255, 0, 255, 255) for an illegal block, (254, 0, 254,
        # 254) for an HDR endpoint mode's partition. A block with no other texel is not kept as
        # valid: a partition of an LDR mode beside an HDR one is what an LDR decoder must get right.
        if all(t == (255, 0, 255, 255) for t in texels):
            illegal.append(b)
        elif any(t not in [(255, 0, 255, 255), (254, 0, 254, 254)] for t in texels):
            valid.append(b)
    os.remove(probe + ".astc")
    os.remove(probe + ".png")
    corners = [0, 0xFFFF, 0x8000, 0x00FF]
    voids = [void_extent(0, [rng2.choice(corners) if rng2.random() < 0.3 else rng2.randrange(65536)
                             for _ in range(4)]) for _ in range(VOID_LDR)]
    voids += [void_extent(1, [rng2.randrange(0x3C00) for _ in range(4)]) for _ in range(VOID_HDR)]
    blocks = valid[:VALID] + illegal[:ILLEGAL] + voids
    assert len(blocks) == 156, (fp, len(valid), len(illegal))
    base = os.path.join(HERE, f"astc_random_{fp}")
    with open(base + ".astc", "wb") as f:
        f.write(astc_header(bw, bh, 12, 13) + b"".join(blocks))
    subprocess.run(["astcenc", "-dl", base + ".astc", base + "_l.exr", "-silent"], check=True)
    subprocess.run(["astcenc", "-ds", base + ".astc", base + "_s.png", "-silent"], check=True)

# Every 11-bit block mode (§23.10) once per footprint, the other 117 bits random, three blocks in
# four single-partition of endpoint mode 0: the block mode's grid, range, dual plane and reserved
# encodings, the grid-against-footprint check and the weight-count and weight-bit limits (§23.24),
# each decoded by astcenc in the sRGB profile (PNG: exact codes, and compact, most modes being
# illegal).
for bw, bh in [(4, 4), (6, 5), (12, 12)]:
    blocks = []
    for mode in range(2048):
        rest = rng2.getrandbits(117)
        if mode % 4 != 3:
            rest &= ~0x3F  # bits 11-12: one partition; 13-16: CEM 0 (two values, so legal weights fit)
        if mode & 0x1FF == 0x1FC:
            # A void extent's mode: a constant-colour block of its dynamic range (bit 9), extents all
            # ones (see above why), reserved bits 10 and 11 as the mode has bit 10 and bit 11 one,
            # but for the LDR mode with bit 10 set: 0, so that each reserved bit is once the only
            # one clear in an LDR block (§23.23: both must be 1, as astcenc requires).
            rgba = [rng2.randrange(65536) if mode & 0x200 == 0 else rng2.randrange(0x3C00) for _ in range(4)]
            bit10, hdr = mode >> 10 & 1, mode >> 9 & 1
            blocks.append(void_extent(hdr, rgba, bit10 | (0 if bit10 and not hdr else 1) << 1))
            continue
        blocks.append((mode | rest << 11).to_bytes(16, "little"))
    base = os.path.join(HERE, f"astc_modes_{bw}x{bh}")
    with open(base + ".astc", "wb") as f:
        f.write(astc_header(bw, bh, 64, 32) + b"".join(blocks))
    subprocess.run(["astcenc", "-ds", base + ".astc", base + "_s.png", "-silent"], check=True)
