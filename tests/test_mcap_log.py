"""The sweep log: what is written reads back identically, through our reader and others'."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from robowing.experiments import log as mcap_log
from robowing.experiments.log import writer as log_writer
from robowing.experiments.log import LogError, read_run, read_sweep, write_sweep
from robowing.experiments.record import RunRecord
from robowing.kinematics.config import InputError

TORQUE = "pair/torque_stroke_measured_Nm"


def synthetic_record(run_id: str, seed: int, n: int = 1500) -> RunRecord:
    """A run with one channel of every kind the log must carry, filled with seeded noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 250.0
    measured = (t >= t[n // 3]) & (t < t[2 * n // 3])
    torque = 0.05 * np.sin(2 * np.pi * 0.4 * t)[:, None] * [1.0, -0.5, 0.2] + 1e-3 * rng.normal(size=(n, 3))
    channels = {
        "run/measured": measured,
        TORQUE: torque,
        "pair/torque_stroke_true_Nm": torque + 1e-4,
        "pair/force_stroke_measured_N": rng.normal(size=(n, 3)),
        "right/oil/gauge_V": rng.normal(size=(n, 6)).astype(np.float32),
        "right/oil/overload": rng.random((n, 6)) > 0.99,
        "right/true/wake/wrench_stroke": rng.normal(size=(n, 6)),
        "frames/R_wing_to_stroke": rng.normal(size=(n, 3, 3)),
        "daq/codes": rng.integers(-32768, 32767, size=n).astype(np.int16),
        "daq/status": rng.integers(0, 255, size=(n, 2)).astype(np.uint8),
        "daq/sample_index": np.arange(n, dtype=np.int64),
    }
    summary = {
        "torque_stroke_measured_mean_Nm": torque[measured].mean(axis=0).tolist(),
        "force_stroke_measured_mean_N": [0.1, -0.2, 0.3],
        "overload_count": int(channels["right/oil/overload"].sum()),
        "note": "synthetic",
    }
    condition = {"axis": "roll", "freq_hz": 0.4, "omega_deg_s": 8.0, "extras": {"seed": seed}}
    return RunRecord(run_id=run_id, condition=condition, t_s=t, channels=channels, summary=summary)


def _expected(arr: np.ndarray) -> np.ndarray:
    return arr.astype(np.float32) if arr.dtype == np.float64 else arr


METADATA = {"protocol": {"name": "synthetic", "runs": 3}, "seed": 7, "run_ids": ["a", "b", "c"], "protocol_toml": "# text\n"}


@pytest.fixture(scope="module")
def records():
    return [synthetic_record(rid, seed) for seed, rid in enumerate(["a", "b", "c"])]


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory, records):
    path = tmp_path_factory.mktemp("log") / "sweep.mcap"
    seeds = [{"sweep_seed": 7, "spawn_key": [i], "run_seed": 100 + i} for i in range(3)]
    write_sweep(path, records, METADATA, seeds=seeds)
    return path


@pytest.fixture(scope="module")
def rerun_cli():
    """rerun's command line, with its usage analytics off (never a viewer)."""
    exe = Path(sys.executable).with_name("rerun")
    exe = str(exe) if exe.exists() else shutil.which("rerun")
    if exe is None:
        pytest.skip("rerun-sdk's `rerun` command is not installed")
    subprocess.run([exe, "analytics", "disable"], check=True, capture_output=True, timeout=60)
    return exe


def test_round_trip_returns_every_array_as_stored(sweep_file, records):
    sweep = read_sweep(sweep_file)
    assert sweep.complete and sweep.damage is None
    assert sweep.run_ids == ["a", "b", "c"]
    for written, read in zip(records, sweep.runs):
        assert read.t_s.dtype == np.float64 and np.array_equal(read.t_s, written.t_s)
        assert list(read.channels) == list(written.channels)
        for name, arr in written.channels.items():
            got = read.channels[name]
            exp = _expected(arr)
            assert got.dtype == exp.dtype, name
            assert got.shape == exp.shape, name
            assert np.array_equal(got, exp), name
        assert read.condition == written.condition
        assert read.summary == written.summary
    assert sweep.run_info["b"]["seed"] == {"sweep_seed": 7, "spawn_key": [1], "run_seed": 101}
    assert sweep.run_info["c"]["index"] == 2


def test_metadata_holds_the_protocol_seed_and_software(sweep_file):
    meta = read_sweep(sweep_file, channels=()).metadata
    assert meta["protocol"] == METADATA["protocol"] and meta["seed"] == 7
    assert meta["protocol_toml"] == "# text\n"
    assert meta["format"] == mcap_log.FORMAT
    assert {"robowing", "numpy", "mcap", "protobuf"} <= set(meta["software"])


def test_small_batches_and_chunks_read_back_the_same(tmp_path, records, monkeypatch):
    monkeypatch.setattr(log_writer, "BATCH_BYTES", 999)
    monkeypatch.setattr(log_writer, "CHUNK_BYTES", 5000)
    path = write_sweep(tmp_path / "small.mcap", records[:1], METADATA)
    with open(path, "rb") as f:
        assert len(make_reader(f).get_summary().chunk_indexes) > 50
    got = read_run(path, "a")
    for name, arr in records[0].channels.items():
        assert np.array_equal(got.channels[name], _expected(arr)), name


def test_same_records_give_the_same_bytes(tmp_path, records):
    a = write_sweep(tmp_path / "a.mcap", records, METADATA).read_bytes()
    b = write_sweep(tmp_path / "b.mcap", records, METADATA).read_bytes()
    assert a == b


def test_selecting_runs_and_channels(sweep_file, records):
    run = read_run(sweep_file, "b", channels=[TORQUE])
    assert list(run.channels) == [TORQUE]
    assert np.array_equal(run.channels[TORQUE], records[1].channels[TORQUE].astype(np.float32))
    bare = read_sweep(sweep_file, channels=())
    assert all(r.channels == {} for r in bare.runs) and bare.runs[2].summary == records[2].summary
    with pytest.raises(LogError, match="no run 'zz'"):
        read_run(sweep_file, "zz")


def test_the_mcap_package_reads_a_valid_indexed_file_with_a_schema_on_every_channel(sweep_file):
    with open(sweep_file, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(1 for _ in reader.iter_messages())
        assert summary.statistics.channel_count == len(summary.channels)
    assert all(ch.schema_id in summary.schemas and ch.message_encoding == "protobuf" for ch in summary.channels.values())
    assert {s.encoding for s in summary.schemas.values()} == {"protobuf"}
    topics = {ch.topic for ch in summary.channels.values()}
    assert "/a/plot/pair/torque_stroke_measured_Nmm" in topics and "/c/t_s" in topics


def _message_classes(schema) -> dict:
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fdp in fds.file:
        pool.Add(fdp)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def _batch_values(m) -> np.ndarray:
    """An ArrayBatch's rows from the protobuf runtime's message, unpacked as the schema's
    comments describe ``filter`` (written here from that text, not with the writer's code)."""
    dtype = np.dtype(m.dtype).newbyteorder("<")
    shape = (m.n_rows, *m.row_shape)
    if not m.filter:
        return np.array(getattr(m, {"float32": "f32", "float64": "f64", "int32": "i32"}[m.dtype]), dtype=dtype).reshape(shape)
    n_values = int(np.prod(shape))
    planes = np.frombuffer(m.packed, dtype=np.uint8).reshape(dtype.itemsize, n_values)
    ints = planes.T.copy().view(f"<u{dtype.itemsize}").ravel()  # column after column
    columns = ints.reshape(-1, m.n_rows)
    if m.filter == "delta-shuffle":
        columns = np.cumsum(columns, axis=1, dtype=columns.dtype)
    else:
        assert m.filter == "shuffle"
    return columns.T.copy().view(dtype).reshape(shape)


def test_messages_decode_with_the_protobuf_runtime_from_the_stored_schema(sweep_file, records):
    rec = records[0]
    batches, samples = [], []
    with open(sweep_file, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        wanted = ["/a/right/oil/gauge_V", "/a/plot/pair/torque_stroke_measured_Nmm", "/a/plot/pair/torque_stroke_measured_mean_Nmm"]
        for schema, channel, message in reader.iter_messages(topics=wanted, log_time_order=False):
            msg = _message_classes(schema).FromString(message.data)
            (batches if channel.topic.endswith("gauge_V") else samples).append((channel.topic, message, msg))
    rows = np.concatenate([_batch_values(m) for _, _, m in batches])
    assert np.array_equal(rows, rec.channels["right/oil/gauge_V"])
    assert batches[0][2].dtype == "float32" and batches[0][2].first_row == 0
    inst = [(msg, m) for topic, msg, m in samples if topic.endswith("measured_Nmm")]
    torque = np.array([[m.roll, m.pitch, m.yaw] for _, m in inst])
    # The viewer copy holds the samples a plot needs (log.display): a subset, at the stored values.
    rows = np.searchsorted(rec.t_s, [m.t_s for _, m in inst])
    assert np.array_equal([m.t_s for _, m in inst], rec.t_s[rows]) and rows[0] == 0 and rows[-1] == len(rec.t_s) - 1
    assert np.array_equal(torque, rec.channels[TORQUE][rows].astype(np.float32).astype(np.float64) * 1e3)
    assert [msg.log_time for msg, _ in inst] == [round(t * 1e9) for t in rec.t_s[rows]]
    # The stroke mean is a level line over the measured samples: its two ends, at the summary's value.
    means = [m for topic, _, m in samples if topic.endswith("mean_Nmm")]
    measured_t = rec.t_s[rec.channels["run/measured"]]
    assert [m.t_s for m in means] == [measured_t[0], measured_t[-1]]
    expect = np.float32(rec.summary["torque_stroke_measured_mean_Nm"]).astype(np.float64) * 1e3
    for m in means:
        assert np.array_equal([m.roll, m.pitch, m.yaw], expect)


def test_rerun_decodes_the_pair_torque_to_numbers(sweep_file, records, rerun_cli):
    import rerun.chunk as rc

    topic = "/b/plot/pair/torque_stroke_measured_Nmm"
    reader = rc.McapReader(sweep_file, timeline_type="duration", include_topic_regex=[f"^{topic}$"])
    column = f"{mcap_log.AXIS_SAMPLE}:message"
    values, times = [], []
    for chunk in reader.stream():
        batch = chunk.to_record_batch()
        if batch.schema.metadata.get(b"rerun:entity_path") != topic.encode() or column not in batch.schema.names:
            continue  # the file's properties, and the channel's description
        col = batch.column(column).flatten()
        values.append(np.stack([col.field(a).to_numpy() for a in ("roll", "pitch", "yaw")], axis=1))
        times.append(batch.column("message_log_time").cast("int64").to_numpy())
    got, t_ns = np.concatenate(values), np.concatenate(times)
    rows = np.searchsorted(np.round(records[1].t_s * 1e9).astype(np.int64), t_ns)  # the samples the copy keeps (log.display)
    assert got.dtype == np.float64 and rows[0] == 0 and rows[-1] == len(records[1].t_s) - 1
    assert np.array_equal(got, records[1].channels[TORQUE][rows].astype(np.float32).astype(np.float64) * 1e3)
    assert np.array_equal(t_ns, np.round(records[1].t_s[rows] * 1e9).astype(np.int64))
    check = subprocess.run([rerun_cli, "mcap", "check", str(sweep_file)], capture_output=True, text=True, timeout=60)
    assert check.returncode == 0, check.stdout + check.stderr


def _run_ends(path: Path) -> list[int]:
    """File offsets where each run's closing record ends, from the mcap package's own index."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return [m.offset + m.length for m in summary.metadata_indexes if m.name.startswith(mcap_log.RUN_METADATA)]


@pytest.mark.parametrize("fraction", [0.02, 0.4, 0.75, 0.999])
def test_truncated_file_is_one_line_naming_the_file_and_the_recoverable_runs(tmp_path, sweep_file, records, fraction):
    data = sweep_file.read_bytes()
    cut = int(len(data) * fraction)
    broken = tmp_path / "cut.mcap"
    broken.write_bytes(data[:cut])
    k = sum(end <= cut for end in _run_ends(sweep_file))
    with pytest.raises(LogError) as info:
        read_sweep(broken)
    msg = str(info.value)
    assert isinstance(info.value, InputError) and "\n" not in msg
    assert str(broken) in msg and f"{k} of 3 runs recoverable" in msg
    salvaged = read_sweep(broken, recover=True)
    assert not salvaged.complete and salvaged.run_ids == ["a", "b", "c"][:k]
    for got, want in zip(salvaged.runs, records):
        assert np.array_equal(got.channels[TORQUE], want.channels[TORQUE].astype(np.float32))


def test_a_corrupted_chunk_loses_its_run_only(tmp_path, sweep_file, records):
    with open(sweep_file, "rb") as f:
        summary = make_reader(f).get_summary()
    topic = {cid: ch.topic for cid, ch in summary.channels.items()}
    chunk = next(c for c in summary.chunk_indexes if any(topic[cid] == "/b/right/oil/gauge_V" for cid in c.message_index_offsets))
    data = bytearray(sweep_file.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0xFF
    broken = tmp_path / "flipped.mcap"
    broken.write_bytes(bytes(data))
    with pytest.raises(LogError) as info:
        read_sweep(broken)
    assert "2 of 3 runs recoverable" in str(info.value) and "\n" not in str(info.value)
    salvaged = read_sweep(broken, recover=True)
    assert salvaged.run_ids == ["a", "c"] and not salvaged.complete
    assert np.array_equal(salvaged.run("c").channels[TORQUE], records[2].channels[TORQUE].astype(np.float32))


def test_a_damaged_summary_is_reported_though_every_run_survives(tmp_path, sweep_file):
    data = bytearray(sweep_file.read_bytes())
    data[-40] ^= 0x55  # inside the summary offsets, before the footer
    broken = tmp_path / "summary.mcap"
    broken.write_bytes(bytes(data))
    with pytest.raises(LogError, match="3 of 3 runs recoverable"):
        read_sweep(broken)


def test_files_that_are_not_sweeps_are_one_line_errors(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello, not an mcap file at all")
    with pytest.raises(LogError, match="not an MCAP file"):
        read_sweep(junk)
    with pytest.raises(LogError, match="no such sweep file"):
        read_sweep(tmp_path / "absent.mcap")


def test_writer_refuses_what_it_cannot_store(tmp_path, records):
    bad = RunRecord("x", {}, np.arange(3.0), {"names": np.array(["a", "b", "c"])}, {})
    with pytest.raises(InputError, match="cannot be logged"):
        write_sweep(tmp_path / "bad.mcap", [bad], METADATA)
    with pytest.raises(InputError, match="unique"):
        write_sweep(tmp_path / "dup.mcap", [records[0], records[0]], METADATA)
    assert not (tmp_path / "bad.mcap").exists() and not list(tmp_path.glob(".*tmp*"))


def test_a_changed_digit_in_a_runs_summary_is_found_and_that_run_not_recovered(tmp_path, sweep_file, records):
    """Still valid JSON, still a parseable record: only the run's CRC entry can tell."""
    data = sweep_file.read_bytes()
    key = b'"force_stroke_measured_mean_N":[0.1,'
    at = [m.start() for m in re.finditer(re.escape(key), data)]
    assert len(at) == 3  # one per run's closing record (the summary section holds no summaries)
    broken = tmp_path / "digit.mcap"
    broken.write_bytes(data[: at[1] + len(key) - 2] + b"7" + data[at[1] + len(key) - 1 :])
    with pytest.raises(LogError, match="2 of 3 runs recoverable"):
        read_sweep(broken)
    salvaged = read_sweep(broken, recover=True)
    assert salvaged.run_ids == ["a", "c"] and "fails its CRC" in salvaged.damage
    assert salvaged.run("c").summary == records[2].summary


FIXTURES = Path(__file__).parent / "data"


def test_a_format_1_file_still_reads():
    """``tests/data/sweep_format1.mcap``: two synthetic runs (``synthetic_record(run, seed,
    n=40)``) written by robowing 0.1 before format 2 (commit bbf9451's writer)."""
    sweep = read_sweep(FIXTURES / "sweep_format1.mcap")
    assert sweep.metadata["format"] == "robowing-sweep/1" and sweep.complete
    assert sweep.run_ids == ["a", "b"]
    for seed, read in enumerate(sweep.runs):
        written = synthetic_record(read.run_id, seed, n=40)
        assert np.array_equal(read.t_s, written.t_s) and read.summary == written.summary
        assert list(read.channels) == list(written.channels)
        for name, arr in written.channels.items():
            exp = _expected(arr)
            assert read.channels[name].dtype == exp.dtype and np.array_equal(read.channels[name], exp), name
    only = read_run(FIXTURES / "sweep_format1.mcap", "b", channels=["right/oil/gauge_V"])
    assert list(only.channels) == ["right/oil/gauge_V"]


@pytest.fixture(scope="module")
def measured_record():
    from robowing.experiments.condition import RunCondition
    from robowing.experiments.procedure import measure

    return measure(RunCondition(axis="roll", freq_hz=0.45, omega_deg_s=8.0, n_trailing=0), seed=3).to_record("roll-0.45Hz")


def _channel_metadata(path) -> dict[str, dict]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {c.metadata["channel"]: c.metadata for c in summary.channels.values() if c.metadata.get("role") == "array"}


def test_gauges_are_stored_as_adc_codes_and_the_sensor_wrench_recomputed_from_them(tmp_path, measured_record):
    path = write_sweep(tmp_path / "m.mcap", [measured_record], {"run_ids": [measured_record.run_id]})
    meta = _channel_metadata(path)
    assert meta["right/oil/gauge_V"]["stored_dtype"] == "int32" and float(meta["right/oil/gauge_V"]["quantum"]) > 0
    assert meta["left/air/wrench_sensor"]["calibrated_from"] == "left/air/gauge_V"
    with open(path, "rb") as f:  # a calibrated channel has no messages of its own
        assert not list(make_reader(f).iter_messages(topics=[f"/{measured_record.run_id}/left/air/wrench_sensor"]))
    read = read_sweep(path).runs[0]
    for name, arr in measured_record.channels.items():  # every value as format 1 stored it
        exp = _expected(np.asarray(arr))
        assert read.channels[name].dtype == exp.dtype and np.array_equal(read.channels[name], exp), name
    codes = np.asarray(measured_record.channels["right/oil/gauge_V"]) / float(meta["right/oil/gauge_V"]["quantum"])
    assert np.array_equal(codes, np.round(codes))  # the ADC's codes, exactly
    alone = read_run(path, measured_record.run_id, channels=["right/oil/wrench_sensor"])
    assert list(alone.channels) == ["right/oil/wrench_sensor"]
    assert np.array_equal(alone.channels["right/oil/wrench_sensor"], read.channels["right/oil/wrench_sensor"])


def test_a_run_read_back_and_written_again_gives_the_same_bytes(tmp_path, measured_record):
    first = write_sweep(tmp_path / "a.mcap", [measured_record], {"run_ids": [measured_record.run_id]})
    sweep = read_sweep(first)
    again = mcap_log.as_recorded(sweep.runs[0], sweep.run_info[measured_record.run_id])
    second = write_sweep(tmp_path / "b.mcap", [again], {"run_ids": [measured_record.run_id]})
    assert first.read_bytes() == second.read_bytes()


def test_an_encoding_that_does_not_give_the_values_back_is_not_used(tmp_path, measured_record):
    import dataclasses

    enc = dict(measured_record.encodings)
    enc["right/oil/gauge_V"] = {"quantum": 0.001}  # not the ADC's step
    bad = enc["left/oil/wrench_sensor"]
    enc["left/oil/wrench_sensor"] = dict(bad, bias=[b + 1e-3 for b in bad["bias"]])
    rec = dataclasses.replace(measured_record, encodings=enc)
    path = write_sweep(tmp_path / "c.mcap", [rec], {"run_ids": [rec.run_id]})
    meta = _channel_metadata(path)
    assert "quantum" not in meta["right/oil/gauge_V"] and "calibrated_from" not in meta["left/oil/wrench_sensor"]
    read = read_sweep(path).runs[0]
    for name in ("right/oil/gauge_V", "left/oil/wrench_sensor", "right/oil/wrench_sensor"):
        assert np.array_equal(read.channels[name], np.asarray(rec.channels[name]).astype(np.float32)), name


def _digest(arr: np.ndarray) -> list:
    import hashlib

    return [str(arr.dtype), list(arr.shape), hashlib.sha256(np.ascontiguousarray(arr).tobytes()).hexdigest()]


def test_a_format_2_file_still_reads_as_the_format_2_reader_read_it(tmp_path):
    """``tests/data/sweep_format2.mcap``: a synthetic run and a measured one (ADC codes, sensor
    wrenches recomputed on read) written by commit c9c2c0b's writer; ``sweep_format2.json`` holds
    the SHA-256 of every array that commit's reader returned (``tests/data/make_sweep_format2.py``)."""
    import hashlib
    import json

    expected = json.loads((FIXTURES / "sweep_format2.json").read_text())["runs"]
    sweep = read_sweep(FIXTURES / "sweep_format2.mcap")
    assert sweep.metadata["format"] == "robowing-sweep/2" and sweep.complete
    assert sweep.run_ids == list(expected) == ["a", "roll-2Hz-105Hz"]
    for run in sweep.runs:
        want = expected[run.run_id]
        assert hashlib.sha256(run.t_s.tobytes()).hexdigest() == want["t_s"]
        assert sorted(run.channels) == sorted(k for k in want if k not in ("t_s", "_summary", "_encodings"))
        for name, arr in run.channels.items():
            assert _digest(arr) == want[name], name
        assert hashlib.sha256(json.dumps(run.summary, sort_keys=True).encode()).hexdigest() == want["_summary"]
        assert sorted(run.encodings) == want["_encodings"]
    written = synthetic_record("a", 0, n=40)
    for name, arr in written.channels.items():
        assert np.array_equal(sweep.run("a").channels[name], _expected(arr)), name
    alone = read_run(FIXTURES / "sweep_format2.mcap", "roll-2Hz-105Hz", channels=["left/oil/wrench_sensor"])
    assert list(alone.channels) == ["left/oil/wrench_sensor"]
    assert _digest(alone.channels["left/oil/wrench_sensor"]) == expected["roll-2Hz-105Hz"]["left/oil/wrench_sensor"]
    # Written again (as robowing recover does), in format 3: the same arrays.
    again = write_sweep(tmp_path / "f3.mcap", [mcap_log.as_recorded(r, sweep.run_info[r.run_id]) for r in sweep.runs], sweep.metadata)
    reread = read_sweep(again)
    assert reread.metadata["format"] == mcap_log.FORMAT == "robowing-sweep/3"
    for run in reread.runs:
        for name, arr in run.channels.items():
            assert _digest(arr) == expected[run.run_id][name], name


def test_chunk_records_are_laid_out_as_the_mcap_package_writes_them():
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk

    rb = RecordBuilder()
    Chunk(message_start_time=5, message_end_time=2**40, uncompressed_size=1234, uncompressed_crc=0xDEADBEEF, compression="zstd", data=b"xyz" * 7).write(rb)
    assert log_writer._chunk_head(5, 2**40, 1234, 0xDEADBEEF, 21) + b"xyz" * 7 == rb.end()


def test_chunk_index_records_are_laid_out_as_the_mcap_package_writes_them():
    from mcap.data_stream import RecordBuilder
    from mcap.records import ChunkIndex

    offsets = {7: 1000, 3: 2**33, 65535: 5}
    rb = RecordBuilder()
    ChunkIndex(message_start_time=1, message_end_time=2**41, chunk_start_offset=99, chunk_length=12345, message_index_offsets=offsets,
               message_index_length=321, compression="zstd", compressed_size=777, uncompressed_size=8888).write(rb)  # fmt: skip
    assert log_writer._chunk_index_record(1, 2**41, 99, 12345, offsets, 321, 777, 8888) == rb.end()


def test_channel_records_are_laid_out_as_the_mcap_package_writes_them():
    from mcap.data_stream import RecordBuilder
    from mcap.records import Channel

    meta = {"run_id": "r", "channel": "pair/x_N", "unit": "N·m", "units": "roll:N·m,pitch:N·m", "empty": ""}
    rb = RecordBuilder()
    Channel(id=513, topic="/r/pair/x_N", message_encoding="protobuf", schema_id=2, metadata=dict(sorted(meta.items()))).write(rb)
    assert log_writer._channel_record(513, 2, "/r/pair/x_N", meta) == rb.end()


def test_pair_wrenches_are_stored_as_residuals_from_their_sums_and_read_back_exactly(tmp_path, measured_record):
    path = write_sweep(tmp_path / "s.mcap", [measured_record], {"run_ids": [measured_record.run_id]})
    meta = _channel_metadata(path)
    for name in ("pair/torque_stroke_measured_Nm", "pair/force_stroke_measured_N", "pair/torque_stroke_true_Nm", "pair/force_stroke_true_N"):
        assert meta[name]["stored_dtype"] == "int32" and "sum_of_json" in meta[name], name
    terms = json.loads(meta["pair/torque_stroke_measured_Nm"]["sum_of_json"])
    assert terms == [["right/measured/wrench_stroke", [3, 4, 5]], ["left/measured/wrench_stroke", [3, 4, 5]]]
    read = read_sweep(path).runs[0]
    for name in [n for n in meta if n.startswith("pair/")]:
        exp = _expected(np.asarray(measured_record.channels[name]))
        assert read.channels[name].dtype == exp.dtype and np.array_equal(read.channels[name].view(np.uint32), exp.view(np.uint32)), name
    # The pair is the sum of the wings: what the residual stores is the rounding of that sum.
    residual = mcap_log.layout.summed_residual(_expected(np.asarray(measured_record.channels["pair/torque_stroke_measured_Nm"])),
                                                 mcap_log.layout.summed_prediction(read.channels, terms))
    assert np.median(np.abs(residual)) <= 8 and np.percentile(np.abs(residual), 90) < 1e3  # a few units in the last place
    # Asked for alone, its terms are read with it and dropped.
    alone = read_run(path, measured_record.run_id, channels=["pair/torque_stroke_true_Nm"])
    assert list(alone.channels) == ["pair/torque_stroke_true_Nm"]
    assert np.array_equal(alone.channels["pair/torque_stroke_true_Nm"], read.channels["pair/torque_stroke_true_Nm"])


def test_a_sum_whose_terms_are_missing_is_stored_as_its_values(tmp_path, measured_record):
    import dataclasses

    enc = dict(measured_record.encodings)
    enc["pair/force_stroke_true_N"] = {"sum_of": [["right/true/nothing/wrench_stroke", [0, 1, 2]]]}
    enc["pair/force_stroke_measured_N"] = {"sum_of": [["right/measured/wrench_stroke", [0, 1]]]}  # two columns for three
    rec = dataclasses.replace(measured_record, encodings=enc)
    path = write_sweep(tmp_path / "t.mcap", [rec], {"run_ids": [rec.run_id]})
    meta = _channel_metadata(path)
    assert "sum_of_json" not in meta["pair/force_stroke_true_N"] and meta["pair/force_stroke_true_N"]["stored_dtype"] == "float32"
    assert "sum_of_json" not in meta["pair/force_stroke_measured_N"]
    read = read_sweep(path).runs[0]
    for name in ("pair/force_stroke_true_N", "pair/force_stroke_measured_N"):
        assert np.array_equal(read.channels[name], _expected(np.asarray(rec.channels[name]))), name
