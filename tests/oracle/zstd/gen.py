"""Makes libzstd.ktx2 from plain.ktx2 (run by hand; both are committed): every level of skyrast's
uncompressed KTX2 compressed by libzstd through python-zstandard 0.26.0 (pip install
zstandard==0.26.0), level 19 with a content checksum, supercompressionScheme set to 2.

    python3 tests/oracle/zstd/gen.py

plain.ktx2 is skyrast's own KTX2 of the 8x8 rgba16float cube with its full chain that
libzstd_supercompressed_ktx2_reads_as_the_plain_file (tests/oracle/containers.rs) builds; the test
checks it is still byte for byte what the writer makes.
"""
import os, struct
import zstandard

here = os.path.dirname(os.path.abspath(__file__))
plain = open(os.path.join(here, "plain.ktx2"), "rb").read()
levels = struct.unpack_from("<I", plain, 40)[0]
index = [struct.unpack_from("<3Q", plain, 80 + 24 * k) for k in range(levels)]
out = bytearray(plain[: min(i[0] for i in index)])
struct.pack_into("<I", out, 44, 2)
cctx = zstandard.ZstdCompressor(level=19, write_checksum=True)
for k in reversed(range(levels)):
    off, length, _ = index[k]
    packed = cctx.compress(plain[off : off + length])
    struct.pack_into("<QQQ", out, 80 + 24 * k, len(out), len(packed), length)
    out += packed
open(os.path.join(here, "libzstd.ktx2"), "wb").write(bytes(out))
print(len(plain), "->", len(out))
