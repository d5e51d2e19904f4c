"""Render tabs of a tslp recording to PNG through rerun's own web viewer in headless Chromium.

    python scripts/screenshot_recording.py RUN.rrd --tabs overview "set 0" --out docs/screenshots

What a researcher sees when opening the file is what this shows: the recording served by
``rerun --serve-web`` and drawn by the system's Chromium with the WebGL renderer (WebGPU crashes
on software rendering); for each tab, a copy of the recording whose blueprint, rebuilt from the
layout the recorder stored (``arm_sets/<i>:layout_*``), has that tab active. The
viewer takes about a minute to load on a CPU; each shot waits until two frames 5 s apart are
the same.

Needs the ``viewer`` extra (``pip install -e '.[viewer]'``: Playwright drives the browser) and a
Chromium (``apt install chromium``); no browser download.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import rerun as rr
from rerun.chunk import RrdReader

from tslp_core.errors import TslpError
from tslp_rerun.blueprint import build
from tslp_rerun.reader import read_recording
from tslp_rerun.recorder import APPLICATION_ID

CHROMIUM_FLAGS = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]
VIEWER_URL = "http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy&renderer=webgl"


def with_active_tab(recording: Path, tab: str, out: Path) -> Path:
    """A copy of ``recording`` whose blueprint shows ``tab`` first: the blueprint rebuilt from
    the layout the recorder stored, and the recording's chunks sent after it. (A blueprint sent
    to a viewer that already shows the recording does not replace the recording's own.)"""
    summary = read_recording(recording)
    layouts = [a.layout for a in summary.arm_sets if a.layout is not None]
    view = build(summary.policies, layouts, active_tab=tab)  # an unknown tab fails here
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=f"{summary.recording_id}-{tab.replace(' ', '_')}")
    stream.save(out, default_blueprint=view)
    reader = RrdReader(recording)
    for store in reader.recordings():
        stream.send_chunks(reader.stream(store=store).to_chunks())
    stream.flush()
    stream.disconnect()
    return out


def settled(page: Any, min_wait: float, max_wait: float) -> tuple[bytes, float]:
    """A screenshot once two frames 5 s apart are the same (after ``min_wait`` s, at most
    ``max_wait`` s), and the seconds waited."""
    start, previous = time.monotonic(), b""
    while True:
        time.sleep(5)
        frame = page.screenshot()
        waited = time.monotonic() - start
        if (waited >= min_wait and frame == previous) or waited >= max_wait:
            return frame, waited
        previous = frame


def shoot(recording: Path, tab: str, out: Path, *, chromium: str, width: int, height: int,
          min_wait: float, max_wait: float, web_port: int, grpc_port: int) -> float:
    """One screenshot of ``tab`` into ``out``; returns the seconds the viewer took to settle."""
    from playwright.sync_api import sync_playwright  # noqa: PLC0415 - the viewer extra

    rerun = Path(sys.executable).with_name("rerun")
    with tempfile.TemporaryDirectory() as scratch:
        copy = with_active_tab(recording, tab, Path(scratch) / "tab.rrd")
        env = {**os.environ, "HOME": scratch}  # the rerun CLI writes analytics under HOME
        server = subprocess.Popen(
            [str(rerun), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
             "--port", str(grpc_port), str(copy)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
            start_new_session=True,  # the rerun wrapper starts the viewer as a child: stop them together
        )
        try:
            time.sleep(3)
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
                page = browser.new_page(viewport={"width": width, "height": height})
                page.goto(VIEWER_URL.format(web=web_port, grpc=grpc_port))
                frame, seconds = settled(page, min_wait, max_wait)
                out.write_bytes(frame)
                browser.close()
        finally:
            os.killpg(server.pid, signal.SIGTERM)
            server.wait(timeout=10)
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", type=Path)
    parser.add_argument("--tabs", nargs="+", default=["overview", "set 0"], help="tab names, as in the viewer")
    parser.add_argument("--out", type=Path, default=Path("screenshots"), help="folder for <recording>-<tab>.png")
    parser.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser") or "chromium")
    parser.add_argument("--size", default="1600x1000", help="viewport WIDTHxHEIGHT in pixels")
    parser.add_argument("--min-wait", type=float, default=60.0, help="seconds before a frame may count as settled")
    parser.add_argument("--max-wait", type=float, default=240.0)
    parser.add_argument("--web-port", type=int, default=9090)
    parser.add_argument("--grpc-port", type=int, default=9876)
    args = parser.parse_args()
    if not args.recording.is_file():
        raise SystemExit(f"{args.recording}: no such recording")
    width, _, height = args.size.partition("x")
    args.out.mkdir(parents=True, exist_ok=True)
    for tab in args.tabs:
        out = args.out / f"{args.recording.stem}-{tab.replace(' ', '_')}.png"
        try:
            seconds = shoot(args.recording, tab, out, chromium=args.chromium, width=int(width), height=int(height),
                            min_wait=args.min_wait, max_wait=args.max_wait, web_port=args.web_port,
                            grpc_port=args.grpc_port)
        except TslpError as exc:  # an unknown tab, a file that is no tslp recording
            raise SystemExit(f"error: {exc}") from None
        print(f"{out}  ({tab!r}, settled after {seconds:.0f} s)")

if __name__ == "__main__":
    main()
