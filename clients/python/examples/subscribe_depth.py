#!/usr/bin/env python3
"""Receives articulad's depth topic and prints one line per depth field.

    PYTHONPATH=build/clients/python python3 clients/python/examples/subscribe_depth.py \
        tcp://127.0.0.1:5555 --count 10 [--timeout S] [--save DIR [--points]]

Per field: 3D frame index, publish sequence, valid pixels, z min / median /
max of the valid pixels (mm), messages missing just before it, and the time
decode took. With --save DIR: DIR/NNNNNN_z_mm.npy (float32 HxW, NaN where not
valid), NNNNNN_texture.npy (uint8 HxW, when the daemon sends texture) and,
with --points, NNNNNN_points.npy (float32 HxWx3, mm), NNNNNN the 3D frame
index. Stops after --count fields, when none comes within --timeout, or on
Ctrl-C; then prints a summary. Exit 0; 2 when nothing arrives or an argument
is wrong.
"""

import argparse
import os
import sys
import time

import numpy as np

from articula.stream import DepthSubscriber, MalformedMessageError, ReceiveTimeout


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Print articulad's depth fields as they arrive.")
    p.add_argument("endpoint", help="articulad's --publish endpoint, e.g. tcp://127.0.0.1:5555")
    p.add_argument("--count", type=int, default=0, help="stop after N fields (0: until the stream goes quiet)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for a field (default 10)")
    p.add_argument("--save", metavar="DIR", help="write NNNNNN_z_mm.npy (and _texture.npy) per field")
    p.add_argument("--points", action="store_true", help="with --save, also NNNNNN_points.npy (HxWx3 mm)")
    a = p.parse_args(argv)
    if a.count < 0 or not a.timeout > 0:
        p.error("--count must be >= 0 and --timeout > 0")
    if a.save:
        os.makedirs(a.save, exist_ok=True)

    decode_ms = []
    with DepthSubscriber(a.endpoint, timeout_s=a.timeout) as sub:
        while a.count == 0 or sub.received < a.count:
            try:
                parts = sub.receive_parts()
            except ReceiveTimeout as e:
                if sub.received == 0:
                    print(f"subscribe_depth: error: {e}", file=sys.stderr)
                    return 2
                break  # the publisher went quiet
            except KeyboardInterrupt:
                break
            t = time.perf_counter()
            try:
                f = sub.decode(parts)
            except MalformedMessageError as e:
                print(f"subscribe_depth: warning: skipped {e}", file=sys.stderr)
                continue
            decode_ms.append((time.perf_counter() - t) * 1e3)
            if sub.received == 1:
                print(f"{'frame':>7} {'seq':>6} {'valid':>7} {'z min':>8} {'median':>8} {'max':>8} {'missing':>7} "
                      f"{'decode':>9}")
            z = f.z_mm[f.valid]
            zmin, zmed, zmax = (z.min(), np.median(z), z.max()) if z.size else (np.nan,) * 3
            print(f"{f.frame_index:7d} {f.publish_sequence:6d} {z.size:7d} {zmin:8.2f} {zmed:8.2f} {zmax:8.2f} "
                  f"{f.missing_before:7d} {decode_ms[-1]:6.2f} ms")
            if a.save:
                stem = os.path.join(a.save, f"{f.frame_index:06d}")
                np.save(stem + "_z_mm.npy", f.z_mm)
                if f.texture is not None:
                    np.save(stem + "_texture.npy", f.texture)
                if a.points:
                    np.save(stem + "_points.npy", f.points())
        size = f"{f.header.width}x{f.header.height}, " if sub.received else ""
        print(f"subscribe_depth: {sub.received} depth fields ({size}median decode "
              f"{np.median(decode_ms) if decode_ms else float('nan'):.2f} ms) from {a.endpoint}; "
              f"{sub.gap_events} gaps ({sub.gaps} missing), {sub.malformed} unreadable")
    return 0


if __name__ == "__main__":
    sys.exit(main())
