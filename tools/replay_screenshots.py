"""Screenshots of an HTML replay at given times, by a headless system Chromium.

    python tools/replay_screenshots.py results/crab-robot-rough/replay.html \\
        --times 2 6 10 --out docs/figures/crab-robot-rough.png

Opens the self-contained replay (``uwrctl walk``'s ``replay.html``) in Chromium (the tests'
driver, ``tests/browser.py``: ``/usr/bin/chromium`` through Playwright), seeks the
animation to each time and puts the frames side by side in one PNG.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from browser import chromium, open_page  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(prog="python tools/replay_screenshots.py")
    parser.add_argument("replay", type=Path)
    parser.add_argument("--times", type=float, nargs="+", default=[1.0, 5.0, 9.0])
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    from PIL import Image

    frames = []
    with chromium() as context, open_page(context, args.replay.resolve().as_uri()) as page:
        page.wait_for_animation()
        for t in args.times:
            page.seek(t)
            frames.append(page.screenshot())
    picture = np.concatenate(frames, axis=1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(picture).save(args.out)
    print(f"{args.out}: {len(frames)} frames at {args.times} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
