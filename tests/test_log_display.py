"""The viewer copies at a display rate (``experiments.log.display``): a plot drawn through the
kept samples stays within half a percent of the channel's range of the full-rate trace."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader

from robowing.experiments.log import PLOT_CHANNELS, read_sweep, write_sweep
from robowing.experiments.log.display import SAMPLES_PER_STROKE, TOLERANCE, check_viewer_rate, display_rows, display_step
from robowing.kinematics.config import InputError

_SAMPLE = np.dtype([("k1", "u1"), ("t_s", "<f8"), ("k2", "u1"), ("a", "<f8"), ("k3", "u1"), ("b", "<f8"), ("k4", "u1"), ("c", "<f8")])


def _plot_copies(path) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    """(run id, channel) -> (t_s (m,), values (m, 3)) of every instantaneous viewer copy, decoded
    from the messages' fixed protobuf layout (four doubles, fields 1-4)."""
    out: dict = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        channels = {c.id: c for c in reader.get_summary().channels.values() if c.metadata.get("role") == "plot"}
        wanted = [c.topic for c in channels.values() if c.metadata["channel"] in PLOT_CHANNELS]
        for _, channel, message in reader.iter_messages(topics=wanted, log_time_order=False):
            out.setdefault((channel.metadata["run_id"], channel.metadata["channel"]), []).append(message.data)
    decoded = {}
    for key, msgs in out.items():
        rec = np.frombuffer(b"".join(msgs), dtype=_SAMPLE)
        assert set(rec["k1"]) == {0x09} and set(rec["k4"]) == {0x21}  # fields 1 and 4, doubles
        decoded[key] = (rec["t_s"].copy(), np.stack([rec["a"], rec["b"], rec["c"]], axis=1))
    return decoded


@pytest.fixture(scope="module")
def default_sweep(tmp_path_factory):
    """The paper's protocol (``cheng_deng_2010``: 42 runs, 250 Hz) measured in this process and
    written with the default viewer rate."""
    from robowing.experiments.protocol import load_protocol
    from robowing.experiments.sweep import measure_run, run_seeds

    protocol = load_protocol("cheng_deng_2010")
    seeds = run_seeds(protocol.seed, len(protocol.runs))
    records = [measure_run(r.condition, r.run_id, seeds[r.index]["run_seed"], protocol.settings_for(r)) for r in protocol.runs]
    path = write_sweep(tmp_path_factory.mktemp("display") / "default.mcap", records, {"run_ids": [r.run_id for r in records]})
    return path, records


def test_viewer_copies_draw_every_run_of_the_default_sweep_within_half_a_percent_of_its_range(default_sweep):
    path, records = default_sweep
    copies = _plot_copies(path)
    sweep = read_sweep(path, channels=[*PLOT_CHANNELS, "run/measured"])
    assert len(copies) == len(records) * len(PLOT_CHANNELS)
    kept = total = 0
    for run in sweep.runs:
        window = np.flatnonzero(run.channels["run/measured"])[[0, -1]]
        for name, (_, scale, _) in PLOT_CHANNELS.items():
            t, values = copies[(run.run_id, name)]
            full = run.channels[name].astype(np.float64) * scale  # what the reader returns, in the copy's unit
            rows = np.searchsorted(run.t_s, t)
            assert np.array_equal(run.t_s[rows], t) and np.all(np.diff(rows) > 0)
            assert {0, len(run.t_s) - 1, *window.tolist()} <= set(rows.tolist())  # the ends and the measured window's
            assert np.array_equal(values, full[rows])  # the stored values, exactly
            span = np.ptp(full, axis=0).max()
            for c in range(3):  # a line through the kept samples, as a plot draws it
                drawn = np.interp(run.t_s, t, values[:, c])
                assert np.max(np.abs(drawn - full[:, c])) <= TOLERANCE * span, (run.run_id, name, c)
            kept += len(rows)
            total += len(run.t_s)
    assert kept < 0.25 * total  # the point of it: the default sweep's copies hold 16 % of the samples


def test_the_array_channels_keep_every_sample(default_sweep):
    path, records = default_sweep
    run = read_sweep(path, runs=[records[0].run_id], channels=list(PLOT_CHANNELS)).runs[0]
    for name in PLOT_CHANNELS:
        assert np.array_equal(run.channels[name], np.asarray(records[0].channels[name]).astype(np.float32)), name


def test_a_one_sample_impulse_is_kept_whatever_the_step():
    t = np.arange(1000) / 250.0
    y = np.zeros((1000, 3))
    y[:, 0] = np.sin(2 * np.pi * 0.4 * t)
    y[501, 1] = 1.0  # an impulse between two samples of the regular step
    rows = display_rows(t, y, 10)
    assert 501 in rows and 0 in rows and 999 in rows
    for c in range(3):
        assert np.max(np.abs(np.interp(t, t[rows], y[rows, c]) - y[:, c])) <= TOLERANCE * 2.0


def test_white_noise_keeps_nearly_every_sample_and_a_line_keeps_its_step():
    rng = np.random.default_rng(0)
    t = np.arange(2000) / 250.0
    assert len(display_rows(t, rng.normal(size=(2000, 3)), 8)) > 1900
    line = np.stack([t, -t, 2 * t], axis=1)
    assert np.array_equal(display_rows(t, line, 8), np.append(np.arange(0, 2000, 8), 1999))


def test_the_step_rule():
    t = np.arange(5001) / 250.0
    assert display_step(t, "auto", 0.15) == int(250 / 0.15 / SAMPLES_PER_STROKE) == 16
    assert display_step(t, "auto", 0.45) == 5  # 555 samples a stroke: 111 a stroke kept
    assert display_step(t, "auto", None) == 1  # no stroke to count by
    assert display_step(t, "full", 0.45) == 1
    assert display_step(t, 25.0, 0.45) == 10 and display_step(t, 24.0, None) == 11 and display_step(t, 1000.0, None) == 1


@pytest.mark.parametrize("bad", ["fast", "0", "-3", "nan", "inf", True, None])
def test_a_viewer_rate_that_is_not_a_word_or_a_positive_rate_is_one_line(bad):
    with pytest.raises(InputError, match=r"^viewer_rate = .*: allowed are auto, full or a rate in Hz > 0$"):
        check_viewer_rate(bad)
    assert check_viewer_rate("FULL") == "full" and check_viewer_rate("12.5") == 12.5


def test_viewer_rate_full_keeps_every_sample_and_the_file_says_which(tmp_path, default_sweep):
    _, records = default_sweep
    path = write_sweep(tmp_path / "full.mcap", records[:2], {"viewer_rate": "full", "run_ids": [r.run_id for r in records[:2]]})
    assert read_sweep(path, channels=()).metadata["viewer_rate"] == "full"
    copies = _plot_copies(path)
    for r in records[:2]:
        for name in PLOT_CHANNELS:
            assert np.array_equal(copies[(r.run_id, name)][0], r.t_s)


def test_the_cli_refuses_a_bad_viewer_rate_in_one_line(tmp_path, capsys):
    from robowing.cli import main

    assert main(["sweep", "--protocol", "ci_reduced", "--out", str(tmp_path / "x.mcap"), "--viewer-rate", "fast", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--viewer-rate = 'fast': allowed are auto, full or a rate in Hz > 0" in err[0]
    assert not (tmp_path / "x.mcap").exists()
