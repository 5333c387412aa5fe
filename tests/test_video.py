"""Off-screen video: frame count and size read back with imageio; motion.csv errors."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from evohum.physics.motion import read_motion_csv, sample_times, write_motion_csv
from evohum.viz.video import write_video

# the synthetic 21-box humanoid lives in test_viewer.py; load it by path so this works
# whether or not tests/ is a package
_spec = importlib.util.spec_from_file_location(
    "_evohum_test_viewer_fixture", Path(__file__).with_name("test_viewer.py"))
_tv = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tv)
stick_humanoid, PROPS = _tv.stick_humanoid, _tv.PROPS


def _read_mp4(path):
    """(meta, frame count, first frame, last frame) via imageio's ffmpeg reader.

    Frames are counted by ffmpeg (count_frames) instead of iterating to the end: the
    reader leaks its pipes when it reaches EOF (imageio-ffmpeg 0.6-0.8), and seeking to
    the last frame can leak those of the ffmpeg process it replaces, which the
    warnings-as-errors setting turns into a test error whenever the garbage collector
    happens to finalise them during a test. The reader is closed and collected here,
    with its ResourceWarnings ignored: the leak is the test helper's reader, not the
    writer under test.
    """
    import gc
    import warnings

    import imageio.v2 as iio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        reader = iio.get_reader(path, format="FFMPEG")
        try:
            meta = reader.get_meta_data()
            n = reader.count_frames()
            first, last = np.asarray(reader.get_data(0)), np.asarray(reader.get_data(n - 1))
        finally:
            reader.close()
        del reader
        gc.collect()
    return meta, n, first, last


def test_mp4_frame_count_and_size(tmp_path, capsys):
    m, boxes = stick_humanoid(duration=2.0, rate=200.0)
    out = tmp_path / "replay.mp4"
    n = write_video(out, m, boxes, PROPS, fps=25, size=(320, 240), progress=True,
                    title="synthetic")
    assert n == len(sample_times(0.0, 2.0, 25)) == 51
    err = capsys.readouterr().err
    assert "51/51" in err and "video replay.mp4" in err  # the tqdm progress bar
    meta, count, first, last = _read_mp4(out)
    assert count == n
    assert first.shape == last.shape == (240, 320, 3)
    assert tuple(meta["size"]) == (320, 240)
    assert meta["fps"] == pytest.approx(25)
    changed = (np.abs(first.astype(int) - last.astype(int)).sum(axis=2) > 40).sum()
    assert changed > 500, "first and last frames look the same"
    print(f"mp4 2 s 320x240: {out.stat().st_size / 1e3:.0f} kB")
    assert not list(tmp_path.glob(".*"))  # no temp file left


def test_gif_frame_count_and_size(tmp_path):
    import imageio.v3 as iio

    m, boxes = stick_humanoid(duration=2.0)
    out = tmp_path / "replay.gif"
    n = write_video(out, m, boxes, PROPS, fps=10, size=(200, 150), progress=False)
    assert n == 21
    frames = iio.imread(out, index=None, plugin="pillow")
    assert frames.shape[:3] == (21, 150, 200)
    assert iio.immeta(out, index=0, plugin="pillow")["duration"] == 100
    print(f"gif 2 s 200x150 @ 10 fps: {out.stat().st_size / 1e3:.0f} kB")


def test_video_from_motion_csv_path(tmp_path):
    m, boxes = stick_humanoid(duration=0.4)
    csv = write_motion_csv(tmp_path / "run" / "motion.csv", m)
    n = write_video(tmp_path / "run" / "replay.mp4", csv, boxes, fps=25, size=(160, 120),
                    progress=False)
    assert n == 11
    assert _read_mp4(tmp_path / "run" / "replay.mp4")[1] == 11


def test_video_missing_motion_csv(tmp_path):
    _, boxes = stick_humanoid(duration=0.2)
    missing = tmp_path / "run" / "motion.csv"
    with pytest.raises(FileNotFoundError, match=r"motion file not found: .*run/motion\.csv"):
        write_video(tmp_path / "out.mp4", missing, boxes, progress=False)
    assert not (tmp_path / "out.mp4").exists()


def test_video_corrupt_motion_csv(tmp_path):
    m, boxes = stick_humanoid(duration=0.2)
    csv = write_motion_csv(tmp_path / "motion.csv", m)
    text = csv.read_text()
    csv.write_text(text[: len(text) - 40])  # cut in the middle of the last row
    with pytest.raises(ValueError, match=r"motion\.csv: line 22: expected 177 values, got \d+ \(truncated"):
        write_video(tmp_path / "out.mp4", csv, boxes, progress=False)
    assert not (tmp_path / "out.mp4").exists()


def test_video_argument_errors(tmp_path):
    m, boxes = stick_humanoid(duration=0.2)
    with pytest.raises(ValueError, match="even width and height"):
        write_video(tmp_path / "a.mp4", m, boxes, size=(321, 240), progress=False)
    with pytest.raises(ValueError, match=r"\.mp4 or \.gif"):
        write_video(tmp_path / "a.avi", m, boxes, progress=False)
    with pytest.raises(ValueError, match="'hands'"):
        write_video(tmp_path / "a.mp4", m, boxes, [{"kind": "trace", "point": "hands"}],
                    progress=False)


# ---------------------------------------------------------------------------------
# motion.csv: clear errors for every kind of broken file
# ---------------------------------------------------------------------------------
def _good_csv(tmp_path) -> tuple[Path, list[str]]:
    m, _ = stick_humanoid(duration=0.05)  # 6 rows
    p = write_motion_csv(tmp_path / "motion.csv", m)
    return p, p.read_text().splitlines()


def _replace_cell(line: str, col: int, value: str) -> str:
    cells = line.split(",")
    cells[col] = value
    return ",".join(cells)


CASES = {
    "empty": (lambda h, rows: "", r"empty file"),
    "header only": (lambda h, rows: h + "\n", r"no data rows after the header"),
    "not a motion": (lambda h, rows: "a,b,c\n1,2,3\n", r"line 1: the first column must be 'time', got 'a'"),
    "bad group": (lambda h, rows: h.replace("waist_y", "waist_w") + "\n" + "\n".join(rows),
                  r"line 1: bad column 23 'waist_w': expected 'waist_y'"),
    "bad link group": (lambda h, rows: h.replace("head_link_qx", "head_link_qq") + "\n" + "\n".join(rows),
                       r"bad column \d+ 'head_link_qq': expected 'head_link_qx' in the link group"),
    "stray column": (lambda h, rows: h.replace("waist_x", "waist") + "\n" + "\n".join(rows),
                     r"bad column 22 'waist': expected '<name>_x'"),
    "header cut": (lambda h, rows: h.rsplit(",", 2)[0] + "\n" + "\n".join(r.rsplit(",", 2)[0] for r in rows),
                   r"missing column 'left_hand_link_qy'"),
    "duplicate": (lambda h, rows: h.replace("q_left_elbow", "q_right_elbow") + "\n" + "\n".join(rows),
                  r"column 21 'q_right_elbow' repeats column 11"),
    "truncated row": (lambda h, rows: h + "\n" + "\n".join(rows)[:-25], r"line 7: expected 177 values, got \d+"),
    "non-numeric": (lambda h, rows: "\n".join([h] + rows[:2] + [_replace_cell(rows[2], 5, "abc")] + rows[3:]),
                    r"line 4, column 'q_right_ankle_pitch': non-numeric value 'abc'"),
    "nan": (lambda h, rows: "\n".join([h] + rows[:1] + [_replace_cell(rows[1], 29, "nan")] + rows[2:]),
            r"line 3, column 'ankles_z': non-finite value 'nan'"),
    "time goes back": (lambda h, rows: "\n".join([h] + rows[:3] + [_replace_cell(rows[3], 0, "0.0")] + rows[4:]),
                       r"line 5, column 'time': 0.0 does not increase"),
    "blank line": (lambda h, rows: "\n".join([h] + rows[:2] + [""] + rows[2:]), r"line 4: empty row"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_read_motion_csv_errors(tmp_path, case):
    p, lines = _good_csv(tmp_path)
    make, pattern = CASES[case]
    p.write_text(make(lines[0], lines[1:]))
    with pytest.raises(ValueError) as e:
        read_motion_csv(p)
    msg = str(e.value)
    assert msg.startswith(str(p)), msg  # names the file
    assert re.search(pattern, msg), msg


def test_read_motion_csv_missing_and_binary(tmp_path):
    with pytest.raises(FileNotFoundError, match="motion file not found"):
        read_motion_csv(tmp_path / "motion.csv")
    (tmp_path / "motion.csv").write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    with pytest.raises(ValueError, match="not a text CSV file"):
        read_motion_csv(tmp_path / "motion.csv")


def test_motion_csv_without_links_or_points(tmp_path):
    p = tmp_path / "motion.csv"
    p.write_text("time,q_a,q_b\n0,0.1,0.2\n0.01,0.3,0.4\n")
    m = read_motion_csv(p)
    assert m.joint_names == ["a", "b"] and m.link_names == [] and m.points == {}
    assert m.q.shape == (2, 2) and m.link_poses.shape == (2, 0, 7)
